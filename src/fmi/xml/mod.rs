//! modelDescription.xml for FMI 2.0 and 3.0, and documentation/index.html, generated from
//! the variable tables.

mod docs;
mod fmi2;
mod fmi3;

pub use docs::documentation;

use std::fmt::Write as _;

use super::identity::FmiVersion;
use super::instance::Model;
use super::instance::log::CATEGORIES;
use super::variables::{Start, UNITS, Var, start_value};

/// Escapes text for an XML attribute.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// The modelDescription.xml of model `M` for FMI `version`.
pub fn model_description<M: Model>(version: FmiVersion) -> String {
    match version {
        FmiVersion::Fmi2 => fmi2::description::<M>(),
        FmiVersion::Fmi3 => fmi3::description::<M>(),
    }
}

/// What every generated file says about itself.
pub fn description_of(kind: super::instance::ModelKind) -> &'static str {
    match kind {
        super::instance::ModelKind::Controller => {
            "Slip-compensating motion controller of a differential-drive robot (laws of Nguyen Van Tinh 2018: baseline, ch2, ch3, ch3-bl, ch4): measurements in, wheel torques out"
        }
        super::instance::ModelKind::Robot => {
            "Differential-drive robot with wheel slip and disturbance torque (RK4 plant of the wmr project): wheel torques in, sensor readings out"
        }
    }
}

fn unit_definitions(out: &mut String) {
    out.push_str("  <UnitDefinitions>\n");
    for u in UNITS {
        let _ = write!(out, "    <Unit name=\"{}\">\n      <BaseUnit", esc(u.name));
        for (attr, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                let _ = write!(out, " {attr}=\"{e}\"");
            }
        }
        out.push_str("/>\n");
        for (name, factor) in u.display {
            let _ = writeln!(
                out,
                "      <DisplayUnit name=\"{}\" factor=\"{factor:?}\"/>",
                esc(name)
            );
        }
        out.push_str("    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

fn log_categories(out: &mut String) {
    out.push_str("  <LogCategories>\n");
    for (name, desc) in CATEGORIES {
        let _ = writeln!(
            out,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            esc(desc)
        );
    }
    out.push_str("  </LogCategories>\n");
}

/// DefaultExperiment: the scenario's duration, stepped at its control period.
fn default_experiment<M: Model>(out: &mut String) {
    let config = M::default_config();
    let sc = M::scenario(&config);
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\" stepSize=\"{:?}\"/>",
        sc.duration_s, sc.control_period_s
    );
}

/// The table's rows with their start values from the default configuration.
fn rows<M: Model>() -> Vec<(&'static Var<M::Config>, Option<Start>)> {
    let config = M::default_config();
    let inputs = M::start_inputs(&config);
    M::table()
        .iter()
        .map(|v| {
            (
                v,
                start_value(v, &config, M::scenario_path(&config), &inputs),
            )
        })
        .collect()
}

fn generation(out: &mut String) {
    let _ = write!(
        out,
        " generationTool=\"wmr {} (Rust, src/fmi)\"",
        env!("CARGO_PKG_VERSION")
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::instance::{Controller, Robot};

    #[test]
    fn value_references_are_unique_and_names_too() {
        fn check<C>(table: &[Var<C>]) {
            let mut vrs: Vec<u32> = table.iter().map(|v| v.vr).collect();
            assert!(vrs.is_sorted(), "tables are looked up by binary search");
            vrs.dedup();
            assert_eq!(vrs.len(), table.len());
            assert!(!vrs.contains(&0), "VR 0 is FMI 3.0's time");
            let mut names: Vec<&str> = table.iter().map(|v| v.name).collect();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), table.len());
        }
        check(crate::fmi::variables::CONTROLLER);
        check(crate::fmi::variables::ROBOT);
    }

    #[test]
    fn descriptions_name_every_variable() {
        for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
            let xml = model_description::<Controller>(v);
            for var in crate::fmi::variables::CONTROLLER {
                assert!(
                    xml.contains(&format!("name=\"{}\"", var.name)),
                    "{}",
                    var.name
                );
            }
            let xml = model_description::<Robot>(v);
            for var in crate::fmi::variables::ROBOT {
                assert!(
                    xml.contains(&format!("name=\"{}\"", var.name)),
                    "{}",
                    var.name
                );
            }
        }
    }
}
