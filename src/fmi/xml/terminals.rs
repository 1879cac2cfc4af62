//! FMI 3.0 `terminalsAndIcons/terminalsAndIcons.xml`: the icon's placement and the model's
//! terminals, from the table's [`Terminal`](crate::fmi::variables::Terminal) rows.

use std::fmt::Write as _;

use super::esc;
use crate::fmi::instance::Model;

pub(crate) fn terminals_and_icons<M: Model>() -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiTerminalsAndIcons fmiVersion=\"3.0\">\n\
         \x20 <GraphicalRepresentation>\n\
         \x20   <CoordinateSystem x1=\"-100\" y1=\"-100\" x2=\"100\" y2=\"100\" suggestedScalingFactorTo_mm=\"0.1\"/>\n\
         \x20   <Icon x1=\"-100\" y1=\"-100\" x2=\"100\" y2=\"100\"/>\n\
         \x20 </GraphicalRepresentation>\n  <Terminals>\n",
    );
    for t in M::terminals() {
        let _ = writeln!(
            out,
            "    <Terminal name=\"{}\" matchingRule=\"plug\" description=\"{}\">",
            esc(t.name),
            esc(t.description)
        );
        for m in t.members {
            let _ = writeln!(
                out,
                "      <TerminalMemberVariable variableName=\"{0}\" memberName=\"{0}\" variableKind=\"signal\"/>",
                esc(m)
            );
        }
        out.push_str("    </Terminal>\n");
    }
    out.push_str("  </Terminals>\n</fmiTerminalsAndIcons>\n");
    out
}

#[cfg(test)]
mod tests {
    use crate::fmi::instance::{Controller, Model, Robot};

    #[test]
    fn terminal_members_are_variables_of_the_table() {
        fn check<M: Model>() {
            for t in M::terminals() {
                for m in t.members {
                    assert!(M::table().iter().any(|v| v.name == *m), "{}: {m}", t.name);
                }
            }
        }
        check::<Controller>();
        check::<Robot>();
    }
}
