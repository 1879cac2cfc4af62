//! FMI 3.0 modelDescription.xml.

use std::fmt::Write as _;

use super::{
    default_experiment, description_of, esc, generation, log_categories, rows, unit_definitions,
};
use crate::fmi::identity::{FmiVersion, token};
use crate::fmi::instance::{Model, ModelKind};
use crate::fmi::variables::{Causality, Start};

pub fn description<M: Model>() -> String {
    let kind = M::KIND;
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = write!(
        out,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{}\" instantiationToken=\"{}\" description=\"{}\" version=\"{}\"",
        kind.name(),
        token(kind, FmiVersion::Fmi3),
        esc(description_of(kind)),
        env!("CARGO_PKG_VERSION"),
    );
    generation(&mut out);
    out.push_str(" variableNamingConvention=\"flat\">\n");
    let _ = writeln!(
        out,
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" \
         canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\" \
         providesAdjointDerivatives=\"false\" hasEventMode=\"false\" \
         providesIntermediateUpdate=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\"/>",
        kind.name()
    );
    unit_definitions(&mut out);
    log_categories(&mut out);
    default_experiment::<M>(&mut out);
    out.push_str("  <ModelVariables>\n");
    out.push_str(
        "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\" unit=\"s\" description=\"simulation time\"/>\n",
    );
    let rows = rows::<M>();
    for (v, start) in &rows {
        let head = |tag: &str| {
            let mut s = format!(
                "    <{tag} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
                esc(v.name),
                v.vr,
                esc(v.description),
                v.causality.name(),
                v.variability.name()
            );
            if v.causality != Causality::Input {
                let _ = write!(s, " initial=\"{}\"", v.initial().name());
            }
            s
        };
        match start {
            Some(Start::Real(_)) | None => {
                out.push_str(&head("Float64"));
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
                out.push_str(&head("Int32"));
                if let Some((lo, hi)) = v.range {
                    let _ = write!(out, " min=\"{lo}\" max=\"{hi}\"");
                }
                let _ = writeln!(out, " start=\"{i}\"/>");
            }
            Some(Start::Boolean(b)) => {
                out.push_str(&head("Boolean"));
                let _ = writeln!(out, " start=\"{b}\"/>");
            }
            Some(Start::String(s)) => {
                out.push_str(&head("String"));
                let _ = writeln!(out, ">\n      <Start value=\"{}\"/>\n    </String>", esc(s));
            }
        }
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let inputs: Vec<String> = rows
        .iter()
        .filter(|(v, _)| v.causality == Causality::Input)
        .map(|(v, _)| v.vr.to_string())
        .collect();
    let deps = if kind == ModelKind::Controller {
        inputs.join(" ")
    } else {
        String::new()
    };
    let outputs: Vec<u32> = rows
        .iter()
        .filter(|(v, _)| v.causality == Causality::Output)
        .map(|(v, _)| v.vr)
        .collect();
    for vr in &outputs {
        let _ = writeln!(
            out,
            "    <Output valueReference=\"{vr}\" dependencies=\"{deps}\"/>"
        );
    }
    for vr in &outputs {
        let _ = writeln!(
            out,
            "    <InitialUnknown valueReference=\"{vr}\" dependencies=\"{deps}\"/>"
        );
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
