//! modelDescription.xml for FMI 2.0 and 3.0, and documentation/index.html, generated from
//! the variable tables.

mod docs;
mod fmi2;
mod fmi3;
mod terminals;

pub(crate) use docs::documentation;
pub(crate) use terminals::terminals_and_icons;

use std::fmt::Write as _;

use super::error::FmuError;
use super::identity::ModelKind;
use super::identity::{FmiVersion, token};
use super::instance::Model;
use super::instance::log::CATEGORIES;
use super::variables::{Causality, EnumType, ScenarioConfig, Start, UNITS, Var, start_value};
use crate::config::Scenario;

/// Escapes text for an XML attribute.
pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// The modelDescription.xml of model `M` for FMI `version`, generated at `generated`.
pub(crate) fn model_description<M: Model>(version: FmiVersion, generated: &Generated) -> String {
    match version {
        FmiVersion::Fmi2 => fmi2::description::<M>(generated),
        FmiVersion::Fmi3 => fmi3::description::<M>(generated),
    }
}

/// Who made the FMUs and when, and from which default scenario: what the generated files
/// say beyond the tables.
pub(crate) struct Generated {
    /// Seconds since 1970-01-01 UTC: `SOURCE_DATE_EPOCH` when set (reproducible builds).
    pub epoch_s: u64,
    /// A scenario baked in (`wmr fmu --scenario F`): the start values are its values.
    pub baked: Option<Scenario>,
}

pub(crate) const AUTHOR: &str = "the wmr project";
pub(crate) const COPYRIGHT: &str = "Copyright (c) 2026 the wmr project contributors";
/// The crate's license (Cargo.toml), also in documentation/licenses/.
pub(crate) const LICENSE: &str = env!("CARGO_PKG_LICENSE");

impl Generated {
    /// `SOURCE_DATE_EPOCH` if set (an error if it is not a number of seconds), else now.
    pub(crate) fn from_env() -> Result<Generated, FmuError> {
        match std::env::var("SOURCE_DATE_EPOCH") {
            Ok(v) => v
                .trim()
                .parse()
                .map(|epoch_s| Generated {
                    epoch_s,
                    baked: None,
                })
                .map_err(|_| FmuError::SourceDateEpoch(v.clone())),
            Err(_) => Ok(Generated {
                epoch_s: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs()),
                baked: None,
            }),
        }
    }

    /// The configuration the start values come from.
    pub(crate) fn config<M: Model>(&self) -> M::Config {
        M::Config::default_of(self.baked.as_ref())
    }

    /// xs:dateTime in UTC, `2026-12-15T16:14:03Z`.
    pub(crate) fn date_time(&self) -> String {
        let days = (self.epoch_s / 86_400) as i64;
        let secs = self.epoch_s % 86_400;
        let (y, m, d) = civil_from_days(days);
        format!(
            "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
            secs / 3600,
            secs / 60 % 60,
            secs % 60
        )
    }
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// What every generated file says about itself.
pub(crate) fn description_of(kind: super::instance::ModelKind) -> &'static str {
    match kind {
        super::instance::ModelKind::Controller => {
            "Slip-compensating motion controller of a differential-drive robot (laws of Nguyen Van Tinh 2018: baseline, ch2, ch3, ch3-bl, ch4): measurements in, wheel torques out"
        }
        super::instance::ModelKind::Robot => {
            "Differential-drive robot with wheel slip and disturbance torque (the wmr project's plant: RK4 in co-simulation, the importer's integrator in model exchange): wheel torques in, sensor readings out"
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

/// TypeDefinitions: the enumeration types the table's rows use (FMI 2.0 `SimpleType`, FMI 3.0
/// `EnumerationType`).
fn type_definitions<M: Model>(out: &mut String, version: FmiVersion) {
    let mut types: Vec<&EnumType> = Vec::new();
    for t in M::table().iter().filter_map(|v| v.enumeration()) {
        if !types.iter().any(|u| u.name == t.name) {
            types.push(t);
        }
    }
    if types.is_empty() {
        return;
    }
    out.push_str("  <TypeDefinitions>\n");
    for t in types {
        let (open, close) = match version {
            FmiVersion::Fmi2 => (
                format!(
                    "    <SimpleType name=\"{}\" description=\"{}\">\n      <Enumeration>\n",
                    esc(t.name),
                    esc(t.description)
                ),
                "      </Enumeration>\n    </SimpleType>\n",
            ),
            FmiVersion::Fmi3 => (
                format!(
                    "    <EnumerationType name=\"{}\" description=\"{}\">\n",
                    esc(t.name),
                    esc(t.description)
                ),
                "    </EnumerationType>\n",
            ),
        };
        out.push_str(&open);
        for (name, value, description) in t.items {
            let _ = writeln!(
                out,
                "        <Item name=\"{}\" value=\"{value}\" description=\"{}\"/>",
                esc(name),
                esc(description)
            );
        }
        out.push_str(close);
    }
    out.push_str("  </TypeDefinitions>\n");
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
fn default_experiment<M: Model>(out: &mut String, generated: &Generated) {
    let config = generated.config::<M>();
    let sc = config.scenario();
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\" stepSize=\"{:?}\"/>",
        sc.duration_s, sc.control_period_s
    );
}

/// The table's rows with their start values from the default configuration.
pub(crate) fn rows<M: Model>(
    generated: &Generated,
) -> Vec<(&'static Var<M::Config>, Option<Start>)> {
    let config = generated.config::<M>();
    let inputs = M::start_inputs(&config);
    M::table()
        .iter()
        .map(|v| (v, start_value(v, &config, config.scenario_path(), &inputs)))
        .collect()
}

/// What both versions' descriptions open with: the XML declaration, `<fmiModelDescription`
/// with `fmiVersion`, `modelName`, the token (`token_attr`: `guid` or `instantiationToken`),
/// `description`, `version`, `generationTool` and `variableNamingConvention` (then `attrs`),
/// for a model with continuous states `<ModelExchange modelIdentifier=…` (then
/// `exchange`), `<CoSimulation modelIdentifier=… canHandleVariableCommunicationStepSize="true"`
/// (then `capabilities`), the units, the log categories and the default experiment. Both
/// interfaces share the model identifier: one binary answers both.
fn head<M: Model>(
    version: FmiVersion,
    generated: &Generated,
    token_attr: &str,
    attrs: &str,
    (exchange, capabilities): (&str, &str),
) -> String {
    let kind = M::KIND;
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = write!(
        out,
        "<fmiModelDescription fmiVersion=\"{}\" modelName=\"{}\" {token_attr}=\"{}\" description=\"{}\" version=\"{}\"",
        version.name(),
        kind.name(),
        token(kind, version),
        esc(description_of(kind)),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = write!(
        out,
        " author=\"{}\" copyright=\"{}\" license=\"{}\"",
        esc(AUTHOR),
        esc(COPYRIGHT),
        esc(LICENSE)
    );
    generation(&mut out);
    let _ = write!(out, " generationDateAndTime=\"{}\"", generated.date_time());
    let _ = writeln!(out, " variableNamingConvention=\"flat\"{attrs}>");
    if !M::states().is_empty() {
        let _ = writeln!(
            out,
            "  <ModelExchange modelIdentifier=\"{}\" {exchange}/>",
            kind.name()
        );
    }
    let _ = writeln!(
        out,
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" {capabilities}/>",
        kind.name()
    );
    unit_definitions(&mut out);
    type_definitions::<M>(&mut out, version);
    log_categories(&mut out);
    default_experiment::<M>(&mut out, generated);
    out
}

/// A variable's element opened: `    <{tag} name=… valueReference=… description=…
/// causality=… variability=…` and, but for inputs, ` initial=…`.
fn variable_head<C: 'static>(out: &mut String, tag: &str, v: &Var<C>) {
    let _ = write!(
        out,
        "    <{tag} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        esc(v.name),
        v.vr,
        esc(v.description),
        v.causality.name(),
        v.variability.name()
    );
    if v.causality != Causality::Input {
        let _ = write!(out, " initial=\"{}\"", v.initial().name());
    }
}

/// A real variable's `derivative` (the key of the state it is the derivative of: 2.0 its
/// 1-based index, 3.0 its value reference), `unit`, `displayUnit`, `min`, `max` and `start`
/// attributes, and the element's end.
fn real_attributes<C: 'static>(
    out: &mut String,
    v: &Var<C>,
    start: &Option<Start>,
    derivative_of: Option<u32>,
) {
    if let Some(k) = derivative_of {
        let _ = write!(out, " derivative=\"{k}\"");
    }
    if let Some(u) = v.unit {
        let _ = write!(out, " unit=\"{}\"", esc(u));
    }
    if let Some(d) = v.display_unit {
        let _ = write!(out, " displayUnit=\"{}\"", esc(d));
    }
    if let Some((lo, hi)) = v.range {
        let _ = write!(out, " min=\"{lo:?}\" max=\"{hi:?}\"");
    }
    if let Some(Start::Real(x)) = start {
        let _ = write!(out, " start=\"{x:?}\"");
    }
    out.push_str("/>\n");
}

/// An integer or enumeration variable's `declaredType`, `min`, `max` and `start` attributes,
/// and the element's end.
fn integer_attributes<C: 'static>(out: &mut String, v: &Var<C>, start: i32) {
    if let Some(t) = v.enumeration() {
        let _ = write!(out, " declaredType=\"{}\"", esc(t.name));
    }
    if let Some((lo, hi)) = v.range {
        let _ = write!(out, " min=\"{}\" max=\"{}\"", lo as i64, hi as i64);
    }
    let _ = writeln!(out, " start=\"{start}\"/>");
}

/// One unknown's ModelStructure entries: its key and its dependencies in continuous time
/// (Outputs, Derivatives) and in InitialUnknowns.
pub(crate) struct Unknown {
    pub key: u32,
    pub outputs: Vec<u32>,
    pub initial: Vec<u32>,
}

/// ModelStructure's unknowns of `causality` (the outputs, or the state derivatives, which
/// are local) and their dependencies, each variable named by `key` (2.0: the 1-based index
/// in ModelVariables, 3.0: the value reference); derivatives in the order of the model's
/// states, which that order defines. An unknown depends on the knowns its row names
/// ([`Depends::knowns`](crate::fmi::variables::Depends)), else on the model's default: the
/// controller's outputs on every input (direct feedthrough), the robot's on nothing (its pose
/// and wheel outputs are its states). In FMI 3.0 an unknown that changes with time at fixed
/// knowns also depends on `time` (VR 0). Initial values depend on those knowns and on the
/// parameters the row names (all of them if it names none).
fn unknowns<M: Model>(
    rows: &[(&Var<M::Config>, Option<Start>)],
    version: FmiVersion,
    causality: Causality,
    key: impl Fn(usize, &Var<M::Config>) -> u32,
) -> Vec<Unknown> {
    let keys = |keep: &dyn Fn(&Var<M::Config>) -> bool| -> Vec<u32> {
        rows.iter()
            .enumerate()
            .filter(|(_, (v, _))| keep(v))
            .map(|(i, (v, _))| key(i, v))
            .collect()
    };
    let mut unknowns: Vec<(usize, &Var<M::Config>)> = rows
        .iter()
        .enumerate()
        .filter(|(_, (v, _))| v.causality == causality)
        .map(|(i, (v, _))| (i, *v))
        .collect();
    if causality == Causality::Local {
        let position = |v: &Var<M::Config>| M::states().iter().position(|(_, d)| *d == v.name);
        unknowns.retain(|(_, v)| position(v).is_some());
        unknowns.sort_by_key(|(_, v)| position(v));
    }
    unknowns
        .into_iter()
        .map(|(i, v)| {
            let time: &[u32] = if version == FmiVersion::Fmi3 && v.depends.time {
                &[0]
            } else {
                &[]
            };
            let is_known = |k: &Var<M::Config>| match v.depends.knowns {
                Some(names) => names.contains(&k.name),
                None => M::KIND == ModelKind::Controller && k.causality == Causality::Input,
            };
            let outputs = [time, &keys(&is_known)].concat();
            // At initialization the states are unknowns themselves: the initial values
            // depend on the inputs among the knowns and on parameters.
            let inputs = keys(&|k| is_known(k) && k.causality == Causality::Input);
            let parameters = keys(&|p| {
                p.causality == Causality::Parameter
                    && v.depends
                        .parameters
                        .is_none_or(|names| names.contains(&p.name))
            });
            let mut initial = [time, &inputs, &parameters].concat();
            initial.sort_unstable();
            Unknown {
                key: key(i, v),
                outputs,
                initial,
            }
        })
        .collect()
}

/// The key of the state each derivative row is the derivative of, by the row's name.
fn state_keys<M: Model>(
    rows: &[(&Var<M::Config>, Option<Start>)],
    key: impl Fn(usize, &Var<M::Config>) -> u32,
) -> impl Fn(&Var<M::Config>) -> Option<u32> {
    let pairs: Vec<(&'static str, u32)> = M::states()
        .iter()
        .map(|(state, der)| {
            let (i, (v, _)) = rows
                .iter()
                .enumerate()
                .find(|(_, (v, _))| v.name == *state)
                .expect("every state is a variable of the table (unit-tested)");
            (*der, key(i, v))
        })
        .collect();
    move |v| pairs.iter().find(|(d, _)| *d == v.name).map(|(_, k)| *k)
}

/// `dependencies="k1 k2 …"`.
fn list(keys: &[u32]) -> String {
    keys.iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

/// Which dependencies of an [`Unknown`] a ModelStructure element lists.
#[derive(Clone, Copy)]
enum Phase {
    /// Continuous time and events (Outputs, Derivatives).
    Running,
    /// InitialUnknowns.
    Initial,
}

/// One ModelStructure line per unknown: `{indent}<{element} {key_attr}="k" dependencies="…"/>`.
fn unknown_lines<'a>(
    out: &mut String,
    (indent, element, key_attr): (&str, &str, &str),
    unknowns: impl IntoIterator<Item = &'a Unknown>,
    phase: Phase,
) {
    for u in unknowns {
        let deps = match phase {
            Phase::Running => &u.outputs,
            Phase::Initial => &u.initial,
        };
        let _ = writeln!(
            out,
            "{indent}<{element} {key_attr}=\"{}\" dependencies=\"{}\"/>",
            u.key,
            list(deps)
        );
    }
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
    fn the_law_enumeration_names_every_law_in_order() {
        let items = crate::fmi::variables::controller::LAW.items;
        assert_eq!(items[0].1, -1);
        for (k, law) in crate::laws::LawKind::ALL.iter().enumerate() {
            assert_eq!((items[k + 1].0, items[k + 1].1), (law.name(), k as i32));
        }
        assert_eq!(items.len(), crate::laws::LawKind::ALL.len() + 1);
    }

    #[test]
    fn generation_dates_are_utc_date_times() {
        let at = |epoch_s| {
            Generated {
                epoch_s,
                baked: None,
            }
            .date_time()
        };
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_797_351_243), "2026-12-15T16:14:03Z");
    }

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
    fn dependencies_name_parameters_of_the_table() {
        fn check<C>(table: &[Var<C>]) {
            for v in table {
                for name in v.depends.parameters.unwrap_or(&[]) {
                    assert!(
                        table
                            .iter()
                            .any(|p| p.name == *name && p.causality == Causality::Parameter),
                        "{}: {name}",
                        v.name
                    );
                }
            }
        }
        check(crate::fmi::variables::CONTROLLER);
        check(crate::fmi::variables::ROBOT);
    }

    #[test]
    fn knowns_are_inputs_or_states_and_states_have_derivative_rows() {
        use crate::fmi::variables::{Access, ROBOT, robot::ROBOT_STATES};
        let states: Vec<&str> = ROBOT_STATES.iter().map(|(s, _)| *s).collect();
        for v in ROBOT {
            for name in v.depends.knowns.unwrap_or(&[]) {
                let k = ROBOT.iter().find(|k| k.name == *name).expect(name);
                assert!(
                    k.causality == Causality::Input || states.contains(name),
                    "{}: {name}",
                    v.name
                );
            }
        }
        for (k, (state, der)) in ROBOT_STATES.iter().enumerate() {
            let s = ROBOT.iter().find(|v| v.name == *state).unwrap();
            assert_eq!(s.causality, Causality::Output);
            let d = ROBOT.iter().find(|v| v.name == *der).unwrap();
            assert_eq!(d.causality, Causality::Local);
            assert!(matches!(d.access, Access::Derivative(i) if i == k));
        }
        let g = Generated {
            epoch_s: 0,
            baked: None,
        };
        for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
            let robot = model_description::<Robot>(v, &g);
            assert!(robot.contains("<ModelExchange modelIdentifier=\"WmrRobot\""));
            assert_eq!(robot.matches(" derivative=\"").count(), ROBOT_STATES.len());
            let controller = model_description::<Controller>(v, &g);
            assert!(!controller.contains("<ModelExchange"));
        }
        let fmi3 = model_description::<Robot>(FmiVersion::Fmi3, &g);
        assert!(fmi3.contains(
            "<ContinuousStateDerivative valueReference=\"306\" dependencies=\"0 1 2 106 107\"/>"
        ));
    }

    #[test]
    fn descriptions_name_every_variable() {
        for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
            let xml = model_description::<Controller>(
                v,
                &Generated {
                    epoch_s: 0,
                    baked: None,
                },
            );
            for var in crate::fmi::variables::CONTROLLER {
                assert!(
                    xml.contains(&format!("name=\"{}\"", var.name)),
                    "{}",
                    var.name
                );
            }
            let xml = model_description::<Robot>(
                v,
                &Generated {
                    epoch_s: 0,
                    baked: None,
                },
            );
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
