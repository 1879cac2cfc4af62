//! Scenario files: one TOML format (serde) holding the robot, its environment, the target,
//! the laws' gains and the metric windows. A file may name a `base` scenario whose tables it
//! overrides key by key, so the variants of the circle restate only what they change.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::control::Controller;
use crate::estimation::{EstimatorConfig, EstimatorError};
use crate::laws::{AnyLaw, LawContext, LawError, LawKind, LawsConfig, MotionScale};
use crate::model::{
    Disturbance, FileSpec, FileTarget, ModelError, Payload, Plant, PlantState, RobotParams,
    SlipProfile, TargetFileError, Trajectory, WheelDemand, WheelLimits,
};
use crate::rule::{BadValue, Fields, Rule};
use crate::sensors::{SensorError, Sensors, SensorsConfig};

/// A scenario that cannot be run, with the field or file at fault.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read `{path}`: {source}")]
    Read {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Not TOML, or not a scenario's fields and types.
    #[error("`{path}`: {message}")]
    Parse {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// What the parser says.
        message: String,
        /// The field a type error is at (`laws.ch4.rho`); none for a syntax error.
        field: Option<String>,
    },
    /// The robot, the target or a profile cannot work.
    #[error("`{path}`: {source}")]
    Model {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The cause.
        #[source]
        source: ModelError,
    },
    /// A law's gains cannot work.
    #[error("`{path}`: {source}")]
    Law {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The cause.
        #[source]
        source: LawError,
    },
    /// A number outside its rule.
    #[error("`{path}`: {source}")]
    Value {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The cause.
        #[source]
        source: BadValue,
    },
    /// A sensor declaration cannot work.
    #[error("`{path}`: {source}")]
    Sensor {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The cause.
        #[source]
        source: SensorError,
    },
    /// The estimator's configuration cannot work.
    #[error("`{path}`: {source}")]
    Estimator {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The cause.
        #[source]
        source: EstimatorError,
    },
    /// The target file is unreadable or asks the impossible.
    #[error("`{path}`: {source}")]
    Target {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The cause.
        #[source]
        source: TargetFileError,
    },
    /// A combination of fields that cannot work.
    #[error("`{path}`: `{field}` {reason}")]
    Invalid {
        /// The scenario file (the one at fault in a `base` chain).
        path: PathBuf,
        /// The field's dotted name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

impl ScenarioError {
    /// The field at fault, as the message names it (`laws.ch4.rho`, `duration_s`); none for
    /// an unreadable file or a syntax error.
    pub fn field(&self) -> Option<String> {
        match self {
            ScenarioError::Read { .. } => None,
            ScenarioError::Parse { field, .. } => field.clone(),
            ScenarioError::Invalid { field, .. } => Some((*field).to_owned()),
            ScenarioError::Value { source, .. } => Some(source.field.clone()),
            ScenarioError::Model { source, .. } => match source {
                ModelError::Value(b) => Some(b.field.clone()),
                ModelError::Invalid { field, .. } => Some((*field).to_owned()),
            },
            ScenarioError::Target { source, .. } => Some(source.field().to_owned()),
            ScenarioError::Law { source, .. } => quoted(&source.to_string()),
            ScenarioError::Sensor { source, .. } => quoted(&source.to_string()),
            ScenarioError::Estimator { source, .. } => quoted(&source.to_string()),
        }
    }
}

/// The first `quoted` name of a message: the field the rules' messages name first.
fn quoted(message: &str) -> Option<String> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(message[start..start + len].to_owned())
}

/// How far the laws' nominal model is off: they assume m̂ = mass_factor·m, Î = inertia_factor·I_G.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Uncertainty {
    /// m̂/m, the nominal mass over the true one \[-\].
    pub mass_factor: f64,
    /// Î/I_G, the nominal yaw inertia over the true one \[-\].
    pub inertia_factor: f64,
}

/// The actuators' torque limit [N·m] per wheel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// The largest |τ| a wheel's actuator delivers [N·m].
    pub torque_limit_nm: f64,
}

/// When the simulator stops a run as diverged (besides a value that is not finite).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DivergenceLimits {
    /// In the steady-state window, ‖e‖ above this means the target is lost \[m\].
    pub lost_target_m: f64,
    /// A command above this is not a torque any wheel drive gives: the law has blown up [N·m].
    pub max_torque_nm: f64,
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        DivergenceLimits {
            lost_target_m: 2.0,
            max_torque_nm: 1.0e4,
        }
    }
}

/// Time windows of the figures of merit \[s\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricWindows {
    /// Steady state: max |e|, RMS ‖e‖, max |s| and the total variation of τ over [from, to].
    pub steady_from_s: f64,
    /// The steady-state window's end \[s\].
    pub steady_to_s: f64,
    /// Initial torques: peak |τ| over [0, initial_to_s].
    pub initial_to_s: f64,
}

/// One experiment: the plant, its environment, the target and the laws' gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The scenario's name (output files are named after it).
    pub name: String,
    /// One line on what it is.
    pub description: String,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Control period; the command is held in between (zero-order hold) \[s\].
    pub control_period_s: f64,
    /// RK4 steps of the plant per control period.
    pub plant_substeps: u32,
    /// The true robot.
    pub robot: RobotParams,
    /// How far the laws' nominal model is off the true robot.
    pub uncertainty: Uncertainty,
    /// The plant's state at t = 0.
    pub initial: PlantState,
    /// The trajectory the reference point M tracks.
    pub target: Trajectory,
    /// The wheels' slip over time.
    pub slip: SlipProfile,
    /// The disturbance torques over time.
    pub disturbance: Disturbance,
    /// A payload put on during the run; none: no payload.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<Payload>,
    /// The actuators' torque limit; none: unlimited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<Actuator>,
    /// What the wheels can do; a file target asking more is re-timed at load, an analytic
    /// one refused ([`Scenario::retimed`] says what was done).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_limits: Option<WheelLimits>,
    /// Set by the loader when it slowed a file target's timing for `wheel_limits`.
    #[serde(skip)]
    pub retimed: Option<Retiming>,
    /// The time windows of the figures of merit.
    pub metrics: MetricWindows,
    /// When a run counts as diverged; the defaults when absent.
    #[serde(default)]
    pub divergence: DivergenceLimits,
    /// The sensors' models; absent, the laws read the plant exactly at every instant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorsConfig>,
    /// The estimator between sensors and laws (only with `[sensors]`); the defaults when
    /// absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorConfig>,
    /// The law `wmr simulate` runs when none is named.
    pub default_law: LawKind,
    /// The laws' gains.
    pub laws: LawsConfig,
}

/// What the loader did (`config::retime`) to a file target for the wheel limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Retiming {
    /// The file's time scale as declared (1 when absent).
    pub declared_scale: f64,
    /// The time scale it runs at.
    pub scale: f64,
    /// The demand at the declared timing, the one beyond the limits.
    pub declared_demand: WheelDemand,
}

/// Whether a loaded scenario's own target is the one followed (and so fitted to its
/// `[wheel_limits]`: `config::retime`) or unused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TargetFit {
    Followed,
    Unused,
}

impl Scenario {
    /// Reads and validates a scenario file, resolving its `base` chain.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let table = load_table(path, 0)?;
        Self::from_table(table, path)
    }

    /// Reads and validates a scenario file for a face that follows a target from elsewhere (a
    /// CAN gateway following the planner's stream): the scenario's own target is left as
    /// declared, not fitted to (nor refused by) `[wheel_limits]`, which then watch the
    /// followed target instead.
    pub fn load_following_another_target(path: &Path) -> Result<Scenario, ScenarioError> {
        let table = load_table(path, 0)?;
        Self::from_table_as(table, path, TargetFit::Unused)
    }

    /// The circle of examples 2.1, 3.1 and 4.1 on the reference robot, built into the binary
    /// (`scenarios/circle.toml`), so the main job runs from any folder.
    pub fn builtin_circle() -> Scenario {
        const CIRCLE: &str = include_str!("../../scenarios/circle.toml");
        Self::from_toml_str(CIRCLE, Path::new("scenarios/circle.toml"))
            .expect("the built-in circle is valid")
    }

    /// Parses and validates scenario text; `base` paths resolve against `origin`'s folder.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Scenario, ScenarioError> {
        let table = parse_table(text, origin, 0)?;
        Self::from_table(table, origin)
    }

    /// A scenario file's table with its `base` chain resolved (no `base` key left): what a
    /// face that edits scenarios as data (the Python package) starts from.
    pub fn resolved_table(path: &Path) -> Result<toml::Table, ScenarioError> {
        load_table(path, 0)
    }

    /// Validates a scenario given as a table; a `base` key in it resolves against `origin`'s
    /// folder, as in a file at `origin`.
    pub fn from_table_at(table: toml::Table, origin: &Path) -> Result<Scenario, ScenarioError> {
        let table = resolve_base(table, origin, 0)?;
        Self::from_table(table, origin)
    }

    fn from_table(table: toml::Table, path: &Path) -> Result<Scenario, ScenarioError> {
        Self::from_table_as(table, path, TargetFit::Followed)
    }

    fn from_table_as(
        table: toml::Table,
        path: &Path,
        fit: TargetFit,
    ) -> Result<Scenario, ScenarioError> {
        check_target_file(&table, path)?;
        // serde_path_to_error names the field of a type error (`laws.ch4.rho: invalid type …`).
        let scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| ScenarioError::Parse {
                path: path.to_path_buf(),
                message: format!("`{}`: {}", e.path(), e.inner().message()),
                field: Some(e.path().to_string()),
            })?;
        scenario.validate(path)?;
        match fit {
            TargetFit::Followed => scenario.fit_target_to_wheels(path),
            TargetFit::Unused => Ok(scenario),
        }
    }

    /// Checks what a scenario file is checked for (after parsing); errors name `path`.
    pub fn validate(&self, path: &Path) -> Result<(), ScenarioError> {
        let invalid = |field: &'static str, reason: String| ScenarioError::Invalid {
            path: path.to_path_buf(),
            field,
            reason,
        };
        let model = |source| ScenarioError::Model {
            path: path.to_path_buf(),
            source,
        };
        let value = |e: BadValue| ScenarioError::Value {
            path: path.to_path_buf(),
            source: e,
        };
        Rule::Positive
            .check("duration_s", self.duration_s)
            .map_err(value)?;
        Rule::Positive
            .check("control_period_s", self.control_period_s)
            .map_err(value)?;
        if self.control_period_s > self.duration_s {
            return Err(invalid(
                "control_period_s",
                "must not exceed duration_s".into(),
            ));
        }
        if self.plant_substeps == 0 {
            return Err(invalid("plant_substeps", "must be ≥ 1".into()));
        }
        let u = Fields {
            prefix: "uncertainty",
        };
        u.check("mass_factor", self.uncertainty.mass_factor, Rule::Positive)
            .map_err(value)?;
        u.check(
            "inertia_factor",
            self.uncertainty.inertia_factor,
            Rule::Positive,
        )
        .map_err(value)?;
        let w = &self.metrics;
        let ordered = w.steady_from_s.is_finite()
            && w.steady_to_s.is_finite()
            && w.initial_to_s.is_finite()
            && 0.0 <= w.steady_from_s
            && w.steady_from_s < w.steady_to_s
            && w.initial_to_s > 0.0;
        if !ordered {
            return Err(invalid(
                "metrics",
                "windows must be finite with 0 ≤ steady_from_s < steady_to_s and initial_to_s > 0"
                    .into(),
            ));
        }
        let d = Fields {
            prefix: "divergence",
        };
        d.check(
            "lost_target_m",
            self.divergence.lost_target_m,
            Rule::Positive,
        )
        .map_err(value)?;
        d.check(
            "max_torque_nm",
            self.divergence.max_torque_nm,
            Rule::Positive,
        )
        .map_err(value)?;
        self.robot.validate().map_err(model)?;
        self.target.validate().map_err(model)?;
        self.slip.validate().map_err(model)?;
        self.disturbance.validate().map_err(model)?;
        self.initial.validate().map_err(model)?;
        if let Some(p) = &self.payload {
            p.validate().map_err(model)?;
        }
        if let Some(a) = &self.actuator {
            Rule::Positive
                .check("actuator.torque_limit_nm", a.torque_limit_nm)
                .map_err(value)?;
        }
        if let Some(w) = &self.wheel_limits {
            let f = Fields {
                prefix: "wheel_limits",
            };
            f.check("max_speed_rad_s", w.max_speed_rad_s, Rule::Positive)
                .map_err(value)?;
            f.check("max_accel_rad_s2", w.max_accel_rad_s2, Rule::Positive)
                .map_err(value)?;
        }
        if let Some(sensors) = &self.sensors {
            sensors
                .validate(self.control_period_s)
                .map_err(|source| ScenarioError::Sensor {
                    path: path.to_path_buf(),
                    source,
                })?;
            self.estimator_config()
                .validate(sensors, self.control_period_s)
                .map_err(|source| ScenarioError::Estimator {
                    path: path.to_path_buf(),
                    source,
                })?;
        } else if self.estimator.is_some() {
            return Err(invalid(
                "estimator",
                "needs `[sensors]`: with exact sensing there is nothing to estimate".into(),
            ));
        }
        // Building every law once checks what only construction can (network sizes).
        for kind in LawKind::ALL {
            self.build_law(kind).map_err(|source| ScenarioError::Law {
                path: path.to_path_buf(),
                source,
            })?;
        }
        Ok(())
    }

    /// The estimator's table, its defaults where the scenario has none.
    pub fn estimator_config(&self) -> EstimatorConfig {
        self.estimator.unwrap_or_default()
    }

    /// Law `kind` with gains `gains`, fed as the scenario's sensing says: by the estimator when
    /// it declares `[sensors]`, else by the plant's state exactly.
    pub fn controller(&self, kind: LawKind, gains: &LawsConfig) -> Result<Controller, LawError> {
        let law = AnyLaw::new(kind, gains, &self.law_context())?;
        Ok(match &self.sensors {
            Some(sensors) => Controller::estimated(
                law,
                &self.estimator_config(),
                sensors,
                &self.nominal_robot(),
                self.control_period_s,
            ),
            None => Controller::direct(law),
        })
    }

    /// The sensors at t = 0 (exact ones without `[sensors]`).
    pub fn sensors(&self) -> Sensors {
        match &self.sensors {
            Some(s) => Sensors::new(s, self.initial.wheel_angle_rad, self.control_period_s),
            None => Sensors::exact(),
        }
    }

    /// The robot the laws believe in.
    pub fn nominal_robot(&self) -> RobotParams {
        self.robot.scaled(
            self.uncertainty.mass_factor,
            self.uncertainty.inertia_factor,
        )
    }

    /// What the laws are told about their loop: the nominal robot, the control period, the
    /// actuators' limit and the scale of the target's motion.
    pub fn law_context(&self) -> LawContext {
        LawContext {
            nominal: self.nominal_robot(),
            dt_s: self.control_period_s,
            torque_limit_nm: self.actuator.map(|a| a.torque_limit_nm),
            motion: MotionScale::of(&self.target, self.duration_s),
        }
    }

    /// Law `kind` with this scenario's gains, in this scenario's loop.
    pub fn build_law(&self, kind: LawKind) -> Result<AnyLaw, LawError> {
        AnyLaw::new(kind, &self.laws, &self.law_context())
    }

    /// The plant's RK4 step \[s\]: the control period split into `plant_substeps`.
    pub fn plant_step_s(&self) -> f64 {
        self.control_period_s / f64::from(self.plant_substeps)
    }

    /// Number of control periods in the run.
    pub fn steps(&self) -> usize {
        (self.duration_s / self.control_period_s).round() as usize
    }

    /// The plant at t = 0.
    pub fn plant(&self) -> Plant {
        Plant::new(
            self.robot,
            self.slip,
            self.disturbance,
            self.payload,
            self.actuator.map(|a| a.torque_limit_nm),
            self.initial,
        )
        .expect("validated scenario")
    }
}

/// A `base` chain longer than this is taken for a cycle.
const MAX_BASE_DEPTH: usize = 8;

fn load_table(path: &Path, depth: usize) -> Result<toml::Table, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_table(&text, path, depth)
}

fn parse_table(text: &str, path: &Path, depth: usize) -> Result<toml::Table, ScenarioError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ScenarioError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
            field: None,
        })?;
    resolve_base(table, path, depth)
}

/// A file target's `path` made absolute against the folder of the scenario file `path` that
/// names it (a base's target file is relative to the base), so that the resolved table (the
/// Python package's dict, an FMU's state) finds it from anywhere.
fn resolve_target_path(table: &mut toml::Table, path: &Path) {
    // Only a file target has a `path` (the analytic shapes refuse unknown keys).
    let Some(toml::Value::Table(target)) = table.get_mut("target") else {
        return;
    };
    let Some(toml::Value::String(file)) = target.get_mut("path") else {
        return;
    };
    let joined = path.parent().unwrap_or(Path::new(".")).join(&*file);
    let absolute = std::path::absolute(&joined).unwrap_or(joined);
    *file = absolute.to_string_lossy().into_owned();
}

/// Reads a file target's declaration and file before the whole scenario is deserialized, so
/// that what is wrong with the file comes back typed, with its line ([`TargetFileError`]).
/// (Deserializing the scenario reads the file once more, through `FileTarget`'s `TryFrom`: a
/// target file is a few kB, and a scenario is loaded once per run.)
fn check_target_file(table: &toml::Table, path: &Path) -> Result<(), ScenarioError> {
    let Some(toml::Value::Table(target)) = table.get("target") else {
        return Ok(());
    };
    if target.get("shape").and_then(toml::Value::as_str) != Some("file") {
        return Ok(());
    }
    let mut spec = target.clone();
    spec.remove("shape");
    let spec: FileSpec =
        serde_path_to_error::deserialize(toml::Value::Table(spec)).map_err(|e| {
            ScenarioError::Parse {
                path: path.to_path_buf(),
                message: format!("`target.{}`: {}", e.path(), e.inner().message()),
                field: Some(format!("target.{}", e.path())),
            }
        })?;
    FileTarget::load(spec).map_err(|source| ScenarioError::Target {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(())
}

/// Replaces a table's `base` key by the base file's table, merged under it.
fn resolve_base(
    mut table: toml::Table,
    path: &Path,
    depth: usize,
) -> Result<toml::Table, ScenarioError> {
    resolve_target_path(&mut table, path);
    let Some(base) = table.remove("base") else {
        return Ok(table);
    };
    let Some(base) = base.as_str() else {
        return Err(ScenarioError::Invalid {
            path: path.to_path_buf(),
            field: "base",
            reason: "must be a path to another scenario file".into(),
        });
    };
    if depth >= MAX_BASE_DEPTH {
        return Err(ScenarioError::Invalid {
            path: path.to_path_buf(),
            field: "base",
            reason: format!("chain deeper than {MAX_BASE_DEPTH} (a cycle?)"),
        });
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    let mut merged = load_table(&base_path, depth + 1)?;
    merge(&mut merged, table);
    Ok(merged)
}

/// The keys that name which kind of table a table is (a target's `shape`, a drive speed
/// estimate's `method`): tables of two kinds have different keys.
const KIND_KEYS: [&str; 2] = ["shape", "method"];

/// Whether `over` is a table of the same kind as `base` (it names no other kind).
fn same_kind(base: &toml::Table, over: &toml::Table) -> bool {
    KIND_KEYS
        .iter()
        .all(|k| over.get(*k).is_none_or(|kind| base.get(*k) == Some(kind)))
}

/// Overrides `base` with `over`, table by table; any other value replaces the base's. A table
/// that names another kind than its base's (a figure-eight target over a circle's `shape`, a
/// window speed estimate over a PLL's `method`) replaces the base's table whole: the two kinds
/// have different keys.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) if same_kind(b, &o) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}
