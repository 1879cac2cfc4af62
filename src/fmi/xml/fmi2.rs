//! FMI 2.0 modelDescription.xml.

use std::fmt::Write as _;

use super::{
    Generated, esc, head, integer_attributes, list, real_attributes, rows, unknowns, variable_head,
};
use crate::fmi::identity::FmiVersion;
use crate::fmi::instance::Model;
use crate::fmi::variables::Start;

pub fn description<M: Model>(generated: &Generated) -> String {
    let mut out = head::<M>(
        FmiVersion::Fmi2,
        generated,
        "guid",
        " numberOfEventIndicators=\"0\"",
        "needsExecutionTool=\"false\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"",
    );
    out.push_str("  <ModelVariables>\n");
    let rows = rows::<M>(generated);
    for (index, (v, start)) in rows.iter().enumerate() {
        let _ = writeln!(out, "    <!-- {} -->", index + 1);
        variable_head(&mut out, "ScalarVariable", v);
        out.push_str(">\n      ");
        match start {
            Some(Start::Real(_)) | None => {
                out.push_str("<Real");
                real_attributes(&mut out, v, start);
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
    let unknowns = unknowns::<M>(&rows, FmiVersion::Fmi2, |index, _| index as u32 + 1);
    for u in &unknowns {
        let _ = writeln!(
            out,
            "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
            u.key,
            list(&u.outputs)
        );
    }
    out.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for u in &unknowns {
        let _ = writeln!(
            out,
            "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
            u.key,
            list(&u.initial)
        );
    }
    out.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
