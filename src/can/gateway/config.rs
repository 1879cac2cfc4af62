//! The gateway's config file (TOML): which scenario's target, nominal robot and gains the law
//! uses, which law, which DBC, the real-time priority, which drive profile and, per wheel, its
//! drive (node id, gear ratio, direction, torque scale, encoder resolution). Paths are relative
//! to the file. Every way it can be wrong is a [`ConfigError`] naming the file and the field.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::core::GatewayCore;
use super::stops::DEFAULT_RESTART_AFTER_STOP_MS;
use crate::can::drives::{Drives, ProfileKind};
use crate::can::profile::{DriveSetup, ProfileError, SyncProducer, Wheels};
use crate::can::protocol::{Plan, PlanError};
use crate::can::sensing::{SensingError, check_counts, check_timing};
use crate::config::{Scenario, ScenarioError};
use crate::control::Controller;
use crate::laws::{AnyLaw, LawContext, LawError, LawKind};

/// The gateway's config file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GatewayConfig {
    /// The scenario whose target, nominal robot and gains the law uses.
    pub scenario: PathBuf,
    /// Where the target comes from: the scenario's (`scenario`, the default) or a planner on
    /// the bus (`bus`: `WMR_Target` and `WMR_TargetMotion`).
    #[serde(default)]
    pub target: TargetFrom,
    /// Law (default: the scenario's).
    pub law: Option<LawKind>,
    /// Another DBC than the built-in `can-dbc/wmr.dbc`.
    pub dbc: Option<PathBuf>,
    /// SCHED_FIFO priority (default 50; 0 = neither SCHED_FIFO nor mlockall).
    pub rt_priority: Option<i32>,
    /// The motor drivers' protocol (default `wmr`).
    #[serde(default)]
    pub profile: ProfileKind,
    /// Each wheel's drive.
    #[serde(default)]
    pub wheels: Wheels,
    /// CANopen: who produces SYNC (`gateway`, the default, or `external`).
    #[serde(default)]
    pub sync: SyncProducer,
    /// The drives run only while a commander's heartbeat (`WMR_Commander`) is fresh (the
    /// default, the safe one); `false`: a bus without a commander runs (an e-stop frame that
    /// does come still stops the drives).
    #[serde(default = "yes")]
    pub require_commander: bool,
    /// After an e-stop, the commander's heartbeat lost, a drive fault, or any other stop of
    /// the drives (safe stop, zero torque, a bus fault) that lasted `restart_after_stop_ms`,
    /// the law restarts from its initial state (the default); `true`: it keeps what it learned
    /// (adapted gains, integrators) across every stop.
    #[serde(default)]
    pub keep_learned_state: bool,
    /// From how long a stop [ms of bus time] the law restarts after it (default 100; 0: after
    /// every stop). A shorter one (stale feedback for a few periods) keeps what the law learned.
    #[serde(default = "default_restart_after_stop_ms")]
    pub restart_after_stop_ms: u32,
}

/// Where a gateway's target comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetFrom {
    /// The scenario's `[target]`, on the control clock.
    #[default]
    Scenario,
    /// A planner streaming it on the bus.
    Bus,
}

fn yes() -> bool {
    true
}

fn default_restart_after_stop_ms() -> u32 {
    DEFAULT_RESTART_AFTER_STOP_MS
}

/// A config that cannot run a gateway.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The config cannot be read.
    #[error("cannot read `{path}`: {source}")]
    Read {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Not TOML, or not a config's fields.
    #[error("`{path}`: {message}")]
    Parse {
        /// The config file.
        path: PathBuf,
        /// What the parser says.
        message: String,
    },
    /// The scenario it names cannot be used.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The DBC it names cannot be used.
    #[error("`{path}`: DBC: {source}")]
    Dbc {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: PlanError,
    },
    /// The drive profile cannot work with this config.
    #[error("`{path}`: profile `{profile}`: {source}")]
    Profile {
        /// The file at fault.
        path: PathBuf,
        /// The profile's name.
        profile: &'static str,
        // Boxed: the largest variant by far, it would make every `Result<_, ConfigError>` 128 bytes.
        /// The cause.
        #[source]
        source: Box<ProfileError>,
    },
    /// The law cannot be built.
    #[error("`{path}`: law: {source}")]
    Law {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: LawError,
    },
    /// The scenario's sensors cannot be carried by the bus.
    #[error("`{path}`: scenario `{scenario}`: {source}")]
    Sensing {
        /// The file at fault.
        path: PathBuf,
        /// The scenario file.
        scenario: PathBuf,
        /// The cause.
        #[source]
        source: Box<SensingError>,
    },
    /// A combination of fields that cannot work.
    #[error("`{path}`: `{field}` {reason}")]
    Invalid {
        /// The file at fault.
        path: PathBuf,
        /// The field's dotted name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

/// A loaded config: the file's content, the scenario and the protocol plan it names.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The config file.
    pub path: PathBuf,
    /// Its content.
    pub config: GatewayConfig,
    /// The scenario it names.
    pub scenario: Scenario,
    /// The protocol plan of the DBC it names.
    pub plan: Plan,
}

impl GatewayConfig {
    /// Parses config text; `path` names it in errors and anchors its relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Loaded, ConfigError> {
        let mut config: GatewayConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        if config.rt_priority.is_some_and(|p| !(0..=99).contains(&p)) {
            return Err(ConfigError::Invalid {
                path: path.to_path_buf(),
                field: "rt_priority",
                reason: "must be in 0..=99".into(),
            });
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        config.scenario = dir.join(&config.scenario);
        // Following the bus's target, the scenario's own is unused: not refused by its
        // `[wheel_limits]`, which watch the stream instead (`GatewayCore::watch_wheel_limits`).
        let scenario = match config.target {
            TargetFrom::Bus => Scenario::load_following_another_target(&config.scenario)?,
            TargetFrom::Scenario => Scenario::load(&config.scenario)?,
        };
        let plan =
            Plan::load(config.dbc.as_ref().map(|p| dir.join(p)).as_deref()).map_err(|source| {
                ConfigError::Dbc {
                    path: path.to_path_buf(),
                    source,
                }
            })?;
        let loaded = Loaded {
            path: path.to_path_buf(),
            config,
            scenario,
            plan,
        };
        loaded.check_sensing(1)?;
        Ok(loaded)
    }

    /// Reads and checks a config file, its scenario and its DBC.
    pub fn load(path: &Path) -> Result<Loaded, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }
}

impl Loaded {
    /// The law this config runs.
    pub fn law_kind(&self) -> LawKind {
        self.config.law.unwrap_or(self.scenario.default_law)
    }

    fn profile_error(&self, source: ProfileError) -> ConfigError {
        ConfigError::Profile {
            path: self.path.clone(),
            profile: self.config.profile.name(),
            source: Box::new(source),
        }
    }

    /// The scenario's sensor models against the bus (the DBC's timing, a pose's age at bus
    /// time ×`time_scale`, the drives' position resolution).
    fn check_sensing(&self, time_scale: u32) -> Result<(), ConfigError> {
        let Some(s) = &self.scenario.sensors else {
            return Ok(());
        };
        let err = |source| ConfigError::Sensing {
            path: self.path.clone(),
            scenario: self.config.scenario.clone(),
            source: Box::new(source),
        };
        check_timing(s, self.scenario.control_period_s, &self.plan, time_scale).map_err(err)?;
        if let Some(e) = &s.encoders {
            check_counts(e, self.config.profile, &self.plan, &self.config.wheels).map_err(err)?;
        }
        Ok(())
    }

    /// The state estimator runs on the gateway: the scenario declares `[sensors]` and does
    /// not disable it.
    pub fn estimating(&self) -> bool {
        self.scenario.sensors.is_some() && self.scenario.estimator_config().enabled
    }

    /// The gateway's side of the configured drives.
    pub fn drives(&self, time_scale: u32) -> Result<Drives, ConfigError> {
        let setup = DriveSetup {
            counts_every_cycle: self.estimating(),
            ..DriveSetup::new(&self.plan, &self.config.wheels)
                .scaled(time_scale)
                .with_sync(self.config.sync)
        };
        Drives::new(self.config.profile, &setup).map_err(|e| self.profile_error(e))
    }

    /// The controller this config runs: its law on the DBC's control period, fed by the
    /// estimator when the scenario declares `[sensors]` (as [`Scenario::controller`]).
    pub fn controller(&self) -> Result<Controller, ConfigError> {
        let dt_s = self.plan.control_period_s();
        let ctx = LawContext {
            dt_s,
            ..self.scenario.law_context()
        };
        let law = AnyLaw::new(self.law_kind(), &self.scenario.laws, &ctx).map_err(|source| {
            ConfigError::Law {
                path: self.path.clone(),
                source,
            }
        })?;
        Ok(match &self.scenario.sensors {
            Some(sensors) => Controller::estimated(
                law,
                &self.scenario.estimator_config(),
                sensors,
                &self.scenario.nominal_robot(),
                dt_s,
            ),
            None => Controller::direct(law),
        })
    }

    /// The state machine this config describes, with room for `capacity` step records.
    pub fn core(&self, capacity: usize, time_scale: u32) -> Result<GatewayCore, ConfigError> {
        self.check_sensing(time_scale)?;
        let mut core = GatewayCore::with_time_scale(
            self.plan.clone(),
            self.drives(time_scale)?,
            self.controller()?,
            self.scenario.sensors.and_then(|s| s.encoders),
            self.scenario.target.clone(),
            capacity,
            time_scale,
        )
        .map_err(|e| self.profile_error(e))?;
        if self.config.target == TargetFrom::Bus {
            core.stream_target().map_err(|source| ConfigError::Dbc {
                path: self.path.clone(),
                source,
            })?;
            if let Some(limits) = self.scenario.wheel_limits {
                core.watch_wheel_limits(self.scenario.tracking_geometry(), limits);
            }
        }
        core.set_require_commander(self.config.require_commander);
        core.set_keep_learned_state(self.config.keep_learned_state);
        core.set_restart_after_stop_ms(self.config.restart_after_stop_ms);
        Ok(core)
    }
}
