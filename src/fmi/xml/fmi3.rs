//! FMI 3.0 modelDescription.xml.

use std::fmt::Write as _;

use super::{
    Generated, esc, head, integer_attributes, list, real_attributes, rows, unknowns, variable_head,
};
use crate::fmi::identity::FmiVersion;
use crate::fmi::instance::Model;
use crate::fmi::variables::Start;

/// The co-simulation capabilities as they are. `fixedInternalStepSize` is the internal step
/// of the default configuration (the built-in circle's, or the baked scenario's): a parameter
/// that changes the control period or plant_substeps changes it too.
pub fn description<M: Model>(generated: &Generated) -> String {
    let step = M::internal_step_of(&generated.config::<M>());
    let capabilities = format!(
        "fixedInternalStepSize=\"{step:?}\" needsExecutionTool=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" \
         canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\" \
         providesAdjointDerivatives=\"false\" providesPerElementDependencies=\"false\" \
         maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\" \
         mightReturnEarlyFromDoStep=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" \
         hasEventMode=\"false\" providesEvaluateDiscreteStates=\"false\""
    );
    let mut out = head::<M>(
        FmiVersion::Fmi3,
        generated,
        "instantiationToken",
        "",
        &capabilities,
    );
    out.push_str("  <ModelVariables>\n");
    out.push_str(
        "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\" unit=\"s\" description=\"simulation time\"/>\n",
    );
    let rows = rows::<M>(generated);
    for (v, start) in &rows {
        match start {
            Some(Start::Real(_)) | None => {
                variable_head(&mut out, "Float64", v);
                real_attributes(&mut out, v, start);
            }
            Some(Start::Integer(i)) => {
                let tag = if v.enumeration().is_some() {
                    "Enumeration"
                } else {
                    "Int32"
                };
                variable_head(&mut out, tag, v);
                integer_attributes(&mut out, v, *i);
            }
            Some(Start::Boolean(b)) => {
                variable_head(&mut out, "Boolean", v);
                let _ = writeln!(out, " start=\"{b}\"/>");
            }
            Some(Start::String(s)) => {
                variable_head(&mut out, "String", v);
                let _ = writeln!(out, ">\n      <Start value=\"{}\"/>\n    </String>", esc(s));
            }
        }
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let unknowns = unknowns::<M>(&rows, FmiVersion::Fmi3, |_, v| v.vr);
    for u in &unknowns {
        let _ = writeln!(
            out,
            "    <Output valueReference=\"{}\" dependencies=\"{}\"/>",
            u.key,
            list(&u.outputs)
        );
    }
    for u in &unknowns {
        let _ = writeln!(
            out,
            "    <InitialUnknown valueReference=\"{}\" dependencies=\"{}\"/>",
            u.key,
            list(&u.initial)
        );
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
