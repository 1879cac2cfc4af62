//! FMI 3.0 modelDescription.xml.

use std::fmt::Write as _;

use super::{esc, head, integer_attributes, list, real_attributes, rows, unknowns, variable_head};
use crate::fmi::identity::FmiVersion;
use crate::fmi::instance::Model;
use crate::fmi::variables::Start;

pub fn description<M: Model>() -> String {
    let mut out = head::<M>(
        FmiVersion::Fmi3,
        "instantiationToken",
        "",
        "canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" \
         canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\" \
         providesAdjointDerivatives=\"false\" hasEventMode=\"false\" \
         providesIntermediateUpdate=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\"",
    );
    out.push_str("  <ModelVariables>\n");
    out.push_str(
        "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\" unit=\"s\" description=\"simulation time\"/>\n",
    );
    let rows = rows::<M>();
    for (v, start) in &rows {
        match start {
            Some(Start::Real(_)) | None => {
                variable_head(&mut out, "Float64", v);
                real_attributes(&mut out, v, start);
            }
            Some(Start::Integer(i)) => {
                variable_head(&mut out, "Int32", v);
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
