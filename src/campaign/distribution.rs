//! The campaign file: a base scenario and the ranges its parameters are drawn from (TOML,
//! unknown keys rejected, every range checked with an error naming its field).

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

use super::CampaignError;
use crate::config::Scenario;
use crate::model::Trajectory;
use crate::rule::{Fields, Rule};

/// A campaign as declared: what to vary around which scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distribution {
    /// The campaign's name (its lines and summary carry it).
    pub name: String,
    /// One line on what it varies.
    pub description: String,
    /// The base scenario file, relative to the campaign file.
    pub base: PathBuf,
    /// Samples when the command line names none.
    pub samples: u64,
    /// Seed when the command line names none.
    pub seed: u64,
    /// The slip's scale (`[slip]`).
    #[serde(default)]
    pub slip: SlipRanges,
    /// The disturbance's scale (`[disturbance]`).
    #[serde(default)]
    pub disturbance: DisturbanceRanges,
    /// The initial pose's offsets (`[start]`).
    #[serde(default)]
    pub start: StartRanges,
    /// The laws' nominal model (`[model]`).
    #[serde(default)]
    pub model: ModelRanges,
    /// The control period (`[control]`).
    #[serde(default)]
    pub control: ControlRanges,
    /// The torque limit (`[actuator]`).
    #[serde(default)]
    pub actuator: ActuatorChoices,
    /// The target's parameters (`[target]`).
    #[serde(default)]
    pub target: TargetRanges,
    /// The sensors' rate and latency (`[sensors]`).
    #[serde(default)]
    pub sensors: SensorRanges,
}

/// The sensors of a base that declares `[sensors]`: a factor on their noise, the pose's rate
/// and latency. Every sample also draws its own noise seed, so the samples see independent
/// noise.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorRanges {
    /// Factor on the pose's σ (x, y, θ) and the gyro's noise density, bias and bias walk.
    pub noise_scale: Option<Range>,
    /// The localization's rate \[Hz\].
    pub pose_rate_hz: Option<Range>,
    /// The localization's latency \[s\].
    pub pose_latency_s: Option<Range>,
}

impl SensorRanges {
    fn any(&self) -> bool {
        self.noise_scale.is_some() || self.pose_rate_hz.is_some() || self.pose_latency_s.is_some()
    }
}

/// A number drawn uniformly from [min, max] (min = max fixes it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// The least value (the field's unit).
    pub min: f64,
    /// The largest value.
    pub max: f64,
}

impl Range {
    /// The value at `u` in [0, 1).
    pub fn at(&self, u: f64) -> f64 {
        self.min + (self.max - self.min) * u
    }

    fn check(&self, field: &str, rule: Rule) -> Result<(), CampaignError> {
        let fields = Fields { prefix: field };
        fields.check("min", self.min, rule)?;
        fields.check("max", self.max, rule)?;
        if self.min > self.max {
            return Err(CampaignError::Invalid {
                field: field.to_owned(),
                reason: format!("min {} exceeds max {}", self.min, self.max),
            });
        }
        Ok(())
    }
}

/// Slip: the base profile's amplitudes (γ̇_R, γ̇_L, η̇) times one factor, so its shape stays.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipRanges {
    /// The factor on the amplitudes \[-\].
    pub scale: Option<Range>,
}

/// Disturbance: both amplitudes of the base's τ_d times one factor.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceRanges {
    /// The factor on the amplitudes \[-\].
    pub scale: Option<Range>,
}

/// Offsets added to the base's initial pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRanges {
    /// Added to x \[m\].
    pub x_offset_m: Option<Range>,
    /// Added to y \[m\].
    pub y_offset_m: Option<Range>,
    /// Added to θ \[rad\].
    pub heading_offset_rad: Option<Range>,
}

/// The laws' belief about the robot: m̂ = mass_factor·m, Î = inertia_factor·I_G (drawn
/// independently; they replace the base's `uncertainty`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelRanges {
    /// m̂/m \[-\].
    pub mass_factor: Option<Range>,
    /// Î/I_G \[-\].
    pub inertia_factor: Option<Range>,
}

/// The control period. The plant's RK4 step stays at most `plant_step_max_s` (default: the
/// base's plant step), so a longer period changes the controller, not the plant's accuracy.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlRanges {
    /// The control period \[s\].
    pub period_s: Option<Range>,
    /// The plant's largest RK4 step \[s\].
    pub plant_step_max_s: Option<f64>,
}

/// The actuators' torque limit, one of `torque_limit_nm` with equal odds.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorChoices {
    /// The limits to choose from.
    pub torque_limit_nm: Option<Vec<TorqueLimit>>,
}

/// The target trajectory (2.1): its parameters, replacing the base's. Only for a base whose
/// target is of that family: over a figure-eight or a file target they would not apply, and
/// the campaign is refused.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetRanges {
    /// The circle's radius \[m\].
    pub radius_m: Option<Range>,
    /// Its angular rate [rad/s].
    pub rate_rad_s: Option<Range>,
    /// The drift's speed [m/s].
    pub drift_m_s: Option<Range>,
    /// The drift's slope \[-\].
    pub drift_slope: Option<Range>,
}

impl TargetRanges {
    fn any(&self) -> bool {
        self.radius_m.is_some()
            || self.rate_rad_s.is_some()
            || self.drift_m_s.is_some()
            || self.drift_slope.is_some()
    }
}

/// A torque limit: `"none"` or a limit per wheel [N·m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TorqueLimit {
    /// `"none"`: no limit.
    Unlimited,
    /// A limit per wheel [N·m].
    Nm(f64),
}

impl Serialize for TorqueLimit {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            TorqueLimit::Unlimited => s.serialize_str("none"),
            TorqueLimit::Nm(x) => s.serialize_f64(x),
        }
    }
}

impl<'de> Deserialize<'de> for TorqueLimit {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<TorqueLimit, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = TorqueLimit;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"none\" or a torque limit in N·m")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<TorqueLimit, E> {
                match v {
                    "none" => Ok(TorqueLimit::Unlimited),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<TorqueLimit, E> {
                Ok(TorqueLimit::Nm(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<TorqueLimit, E> {
                Ok(TorqueLimit::Nm(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<TorqueLimit, E> {
                Ok(TorqueLimit::Nm(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

impl Distribution {
    /// Reads and checks a campaign file and its base scenario.
    pub fn load(path: &Path) -> Result<(Distribution, Scenario), CampaignError> {
        let text = std::fs::read_to_string(path).map_err(|source| CampaignError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and checks campaign text; `base` resolves against `origin`'s folder.
    pub fn from_toml_str(
        text: &str,
        origin: &Path,
    ) -> Result<(Distribution, Scenario), CampaignError> {
        let table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| CampaignError::Parse {
                    message: e.to_string(),
                })?;
        // serde_path_to_error names the field of a type error (`slip.scale.min: invalid type …`).
        let dist: Distribution = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| CampaignError::Parse {
                message: format!("`{}`: {}", e.path(), e.inner().message()),
            })?;
        let base_path = origin.parent().unwrap_or(Path::new(".")).join(&dist.base);
        let base = Scenario::load(&base_path)?;
        dist.validate(&base)?;
        Ok((dist, base))
    }

    /// Checks every range against what its parameter allows.
    pub fn validate(&self, base: &Scenario) -> Result<(), CampaignError> {
        if self.samples == 0 {
            return Err(CampaignError::Invalid {
                field: "samples".into(),
                reason: "must be ≥ 1".into(),
            });
        }
        let ranges: [(&str, Option<Range>, Rule); 15] = [
            ("slip.scale", self.slip.scale, Rule::NonNegative),
            (
                "disturbance.scale",
                self.disturbance.scale,
                Rule::NonNegative,
            ),
            ("start.x_offset_m", self.start.x_offset_m, Rule::Finite),
            ("start.y_offset_m", self.start.y_offset_m, Rule::Finite),
            (
                "start.heading_offset_rad",
                self.start.heading_offset_rad,
                Rule::Finite,
            ),
            ("model.mass_factor", self.model.mass_factor, Rule::Positive),
            (
                "model.inertia_factor",
                self.model.inertia_factor,
                Rule::Positive,
            ),
            ("control.period_s", self.control.period_s, Rule::Positive),
            ("target.radius_m", self.target.radius_m, Rule::Finite),
            ("target.rate_rad_s", self.target.rate_rad_s, Rule::Finite),
            ("target.drift_m_s", self.target.drift_m_s, Rule::Finite),
            ("target.drift_slope", self.target.drift_slope, Rule::Finite),
            (
                "sensors.noise_scale",
                self.sensors.noise_scale,
                Rule::NonNegative,
            ),
            (
                "sensors.pose_rate_hz",
                self.sensors.pose_rate_hz,
                Rule::Positive,
            ),
            (
                "sensors.pose_latency_s",
                self.sensors.pose_latency_s,
                Rule::NonNegative,
            ),
        ];
        for (field, range, rule) in ranges {
            if let Some(r) = range {
                r.check(field, rule)?;
            }
        }
        if let Some(period) = self.control.period_s
            && period.max > base.duration_s
        {
            return Err(CampaignError::Invalid {
                field: "control.period_s.max".into(),
                reason: format!(
                    "{} s exceeds the base scenario's duration_s {} s",
                    period.max, base.duration_s
                ),
            });
        }
        if self.target.any() && !matches!(base.target, Trajectory::DriftCircle(_)) {
            return Err(CampaignError::Invalid {
                field: "target".into(),
                reason: "draws the parameters of the family (2.1) (drift-circle), but the base \
                         scenario's target is another shape (a figure-eight or a file)"
                    .into(),
            });
        }
        if self.sensors.any() && base.sensors.is_none() {
            return Err(CampaignError::Invalid {
                field: "sensors".into(),
                reason: "needs a base scenario that declares `[sensors]`".into(),
            });
        }
        if (self.sensors.pose_rate_hz.is_some() || self.sensors.pose_latency_s.is_some())
            && base.sensors.is_some_and(|s| s.pose.is_none())
        {
            return Err(CampaignError::Invalid {
                field: "sensors".into(),
                reason: "draws the pose's rate or latency, but the base declares no \
                         `[sensors.pose]`"
                    .into(),
            });
        }
        if let Some(h) = self.control.plant_step_max_s {
            Rule::Positive.check("control.plant_step_max_s", h)?;
        }
        if let Some(choices) = &self.actuator.torque_limit_nm {
            if choices.is_empty() {
                return Err(CampaignError::Invalid {
                    field: "actuator.torque_limit_nm".into(),
                    reason: "must name at least one choice".into(),
                });
            }
            for (i, c) in choices.iter().enumerate() {
                if let TorqueLimit::Nm(x) = c {
                    Rule::Positive.check(&format!("actuator.torque_limit_nm[{i}]"), *x)?;
                }
            }
        }
        Ok(())
    }
}
