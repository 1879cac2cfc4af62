//! FMI 2.0 modelDescription.xml.

use std::fmt::Write as _;

use super::{
    default_experiment, description_of, esc, generation, log_categories, rows, unit_definitions,
};
use crate::fmi::identity::{FmiVersion, token};
use crate::fmi::instance::Model;
use crate::fmi::variables::{Causality, Start};

pub fn description<M: Model>() -> String {
    let kind = M::KIND;
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = write!(
        out,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" version=\"{}\"",
        kind.name(),
        token(kind, FmiVersion::Fmi2),
        esc(description_of(kind)),
        env!("CARGO_PKG_VERSION"),
    );
    generation(&mut out);
    out.push_str(" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n");
    let _ = writeln!(
        out,
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
         canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"/>",
        kind.name()
    );
    unit_definitions(&mut out);
    log_categories(&mut out);
    default_experiment::<M>(&mut out);
    out.push_str("  <ModelVariables>\n");
    let rows = rows::<M>();
    for (index, (v, start)) in rows.iter().enumerate() {
        let _ = write!(
            out,
            "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
            index + 1,
            esc(v.name),
            v.vr,
            esc(v.description),
            v.causality.name(),
            v.variability.name()
        );
        if v.causality != Causality::Input {
            let _ = write!(out, " initial=\"{}\"", v.initial().name());
        }
        out.push_str(">\n      ");
        match start {
            Some(Start::Real(_)) | None => {
                out.push_str("<Real");
                if let Some(u) = v.unit {
                    let _ = write!(out, " unit=\"{}\"", esc(u));
                }
                if let Some(d) = v.display_unit {
                    let _ = write!(out, " displayUnit=\"{}\"", esc(d));
                }
                if let Some(Start::Real(x)) = start {
                    let _ = write!(out, " start=\"{x:?}\"");
                }
                out.push_str("/>\n");
            }
            Some(Start::Integer(i)) => {
                out.push_str("<Integer");
                if let Some((lo, hi)) = v.range {
                    let _ = write!(out, " min=\"{lo}\" max=\"{hi}\"");
                }
                let _ = writeln!(out, " start=\"{i}\"/>");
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
    let inputs: Vec<String> = rows
        .iter()
        .enumerate()
        .filter(|(_, (v, _))| v.causality == Causality::Input)
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    // The controller's outputs are computed from its inputs (direct feedthrough); the robot's
    // depend on its state only.
    let deps = if M::KIND == crate::fmi::instance::ModelKind::Controller {
        inputs.join(" ")
    } else {
        String::new()
    };
    let outputs: Vec<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, (v, _))| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    for i in &outputs {
        let _ = writeln!(
            out,
            "      <Unknown index=\"{i}\" dependencies=\"{deps}\"/>"
        );
    }
    out.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        let _ = writeln!(
            out,
            "      <Unknown index=\"{i}\" dependencies=\"{deps}\"/>"
        );
    }
    out.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
