//! documentation/index.html: the rules of `fmu/semantics.html` and the variable table.

use std::fmt::Write as _;

use super::{Generated, description_of, esc, rows};
use crate::fmi::identity::FmiVersion;
use crate::fmi::instance::Model;
use crate::fmi::variables::Start;

/// How the FMUs step, feed through, save state and fail (hand-written, shared by all four).
const SEMANTICS: &str = include_str!("../../../fmu/semantics.html");

pub(crate) fn documentation<M: Model>(version: FmiVersion, generated: &Generated) -> String {
    let kind = M::KIND;
    let mut out = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{0} (FMI {1})</title>\
         <style>body{{font-family:sans-serif;max-width:60em;margin:auto}}td,th{{border:1px solid #ccc;padding:2px 6px}}table{{border-collapse:collapse}}</style></head><body>\n\
         <h1>{0} — FMI {1} {3}</h1>\n<p>{2}</p>\n",
        kind.name(),
        version.name(),
        esc(description_of(kind)),
        if M::states().is_empty() {
            "co-simulation"
        } else {
            "co-simulation and model exchange"
        }
    );
    out.push_str(SEMANTICS);
    out.push_str("<h2>Variables</h2>\n<table><tr><th>name</th><th>VR</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for (v, start) in rows::<M>(generated) {
        let start = match start {
            None => String::new(),
            Some(Start::Real(x)) => format!("{x:?}"),
            Some(Start::Integer(i)) => i.to_string(),
            Some(Start::Boolean(b)) => b.to_string(),
            Some(Start::String(s)) => format!("\"{s}\""),
        };
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(v.name),
            v.vr,
            v.causality.name(),
            v.variability.name(),
            esc(v.unit.unwrap_or("")),
            esc(&start),
            esc(v.description)
        );
    }
    out.push_str("</table>\n</body></html>\n");
    out
}
