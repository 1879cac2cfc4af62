//! FMI 3.0 modelDescription.xml.

use std::fmt::Write as _;

use super::{
    Generated, Phase, esc, head, integer_attributes, real_attributes, rows, state_keys,
    unknown_lines, unknowns, variable_head,
};
use crate::fmi::identity::FmiVersion;
use crate::fmi::instance::Model;
use crate::fmi::variables::{Causality, Start, Var};

/// The capabilities both interfaces share.
const COMMON: &str = "needsExecutionTool=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
     canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" \
     providesDirectionalDerivatives=\"false\" providesAdjointDerivatives=\"false\" \
     providesPerElementDependencies=\"false\"";

/// The co-simulation capabilities as they are. `fixedInternalStepSize` is the internal step
/// of the default configuration (the built-in circle's, or the baked scenario's): a parameter
/// that changes the control period or plant_substeps changes it too.
pub(super) fn description<M: Model>(generated: &Generated) -> String {
    let step = M::internal_step_of(&generated.config::<M>());
    let capabilities = format!(
        "fixedInternalStepSize=\"{step:?}\" {COMMON} \
         maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\" \
         mightReturnEarlyFromDoStep=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" \
         hasEventMode=\"false\" providesEvaluateDiscreteStates=\"false\""
    );
    let exchange = format!(
        "{COMMON} needsCompletedIntegratorStep=\"false\" providesEvaluateDiscreteStates=\"false\""
    );
    let mut out = head::<M>(
        FmiVersion::Fmi3,
        generated,
        "instantiationToken",
        "",
        (&exchange, &capabilities),
    );
    out.push_str("  <ModelVariables>\n");
    out.push_str(
        "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\" unit=\"s\" description=\"simulation time\"/>\n",
    );
    let rows = rows::<M>(generated);
    let vr_key = |_: usize, v: &Var<M::Config>| v.vr;
    let state_of = state_keys::<M>(&rows, vr_key);
    for (v, start) in &rows {
        match start {
            Some(Start::Real(_)) | None => {
                variable_head(&mut out, "Float64", v);
                real_attributes(&mut out, v, start, state_of(v));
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
    let outputs = unknowns::<M>(&rows, FmiVersion::Fmi3, Causality::Output, vr_key);
    let derivatives = unknowns::<M>(&rows, FmiVersion::Fmi3, Causality::Local, vr_key);
    let line = |element| ("    ", element, "valueReference");
    unknown_lines(&mut out, line("Output"), &outputs, Phase::Running);
    // Their order is the order of the continuous states.
    let derivative = line("ContinuousStateDerivative");
    unknown_lines(&mut out, derivative, &derivatives, Phase::Running);
    let initial = outputs.iter().chain(&derivatives);
    unknown_lines(&mut out, line("InitialUnknown"), initial, Phase::Initial);
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
