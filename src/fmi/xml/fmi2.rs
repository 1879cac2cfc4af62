//! FMI 2.0 modelDescription.xml.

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
     canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" \
     canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"";

pub(super) fn description<M: Model>(generated: &Generated) -> String {
    let exchange = format!("completedIntegratorStepNotNeeded=\"true\" {COMMON}");
    let co_simulation = format!(
        "canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" {COMMON}"
    );
    let mut out = head::<M>(
        FmiVersion::Fmi2,
        generated,
        "guid",
        " numberOfEventIndicators=\"0\"",
        (&exchange, &co_simulation),
    );
    out.push_str("  <ModelVariables>\n");
    let rows = rows::<M>(generated);
    let index_key = |index: usize, _: &Var<M::Config>| index as u32 + 1;
    let state_of = state_keys::<M>(&rows, index_key);
    for (index, (v, start)) in rows.iter().enumerate() {
        let _ = writeln!(out, "    <!-- {} -->", index + 1);
        variable_head(&mut out, "ScalarVariable", v);
        out.push_str(">\n      ");
        match start {
            Some(Start::Real(_)) | None => {
                out.push_str("<Real");
                real_attributes(&mut out, v, start, state_of(v));
            }
            Some(Start::Integer(i)) => {
                out.push_str(if v.enumeration().is_some() {
                    "<Enumeration"
                } else {
                    "<Integer"
                });
                integer_attributes(&mut out, v, *i);
            }
            Some(Start::Boolean(b)) => {
                let _ = writeln!(out, "<Boolean start=\"{b}\"/>");
            }
            Some(Start::String(s)) => {
                let _ = writeln!(out, "<String start=\"{}\"/>", esc(s));
            }
        }
        out.push_str("    </ScalarVariable>\n");
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs = unknowns::<M>(&rows, FmiVersion::Fmi2, Causality::Output, index_key);
    let derivatives = unknowns::<M>(&rows, FmiVersion::Fmi2, Causality::Local, index_key);
    const UNKNOWN: (&str, &str, &str) = ("      ", "Unknown", "index");
    unknown_lines(&mut out, UNKNOWN, &outputs, Phase::Running);
    out.push_str("    </Outputs>\n");
    if !derivatives.is_empty() {
        // Their order is the order of the continuous states.
        out.push_str("    <Derivatives>\n");
        unknown_lines(&mut out, UNKNOWN, &derivatives, Phase::Running);
        out.push_str("    </Derivatives>\n");
    }
    out.push_str("    <InitialUnknowns>\n");
    // Ordered by index (FMI 2.0.4 §2.2.8).
    let mut initial: Vec<_> = outputs.iter().chain(&derivatives).collect();
    initial.sort_by_key(|u| u.key);
    unknown_lines(&mut out, UNKNOWN, initial, Phase::Initial);
    out.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
