//! The control laws: one trait (measurement in, torque out) and the four laws.
//!
//! - [`Baseline`]: Fierro–Lewis NN controller \[8\] without slip compensation (spec §3.4);
//! - [`Ch2`]: adaptive computed torque with a three-layer NN (2.10–2.25);
//! - [`Ch3`]: robust adaptive backstepping with a Gaussian wavelet network (3.9–3.25),
//!   plain or with the anti-chattering boundary layer (`ch3-bl`);
//! - [`Ch4`]: backstepping with finite-time convergence at the dynamic level (4.6–4.17).
//!
//! A law sees only what sensors measure (encoders, gyro, localization) and the target's known
//! motion; it never reads slip. A step allocates nothing and is deterministic.

mod backstepping;
mod baseline;
mod ch2;
mod ch3;
mod ch4;
mod command_filter;
mod config;
mod context;
mod shaping;
mod tracking;

use std::fmt;
use std::str::FromStr;

use nalgebra::{Vector2, Vector3};

// The laws' building blocks (the kinematic law, the command filter, the shaping functions)
// are the crate's: a user runs a law, not its parts.
pub(crate) use backstepping::KinematicLaw;
pub use baseline::Baseline;
pub use ch2::Ch2;
pub use ch3::Ch3;
pub use ch4::Ch4;
pub(crate) use command_filter::CommandFilter;
pub use config::{
    BacksteppingGains, BaselineGains, Ch2Gains, Ch3Gains, Ch4Gains, CommonGains, LawsConfig,
};
pub use context::{LawContext, MotionScale};
pub(crate) use shaping::{
    Differentiator, KINEMATIC_GAIN_RATIO, NOISE_ZONE, SAMPLED_GAIN_RATIO, implicit_sig_pow_layered,
    in_net_domain, limit, sampled_layer, unit_vector,
};
pub(crate) use tracking::Tracking;
pub use tracking::tracking_error;

use crate::rule::BadValue;
use crate::state::StateVisit;

use crate::model::{Measurement, Reading, TargetComponent, TargetState};
use crate::nets::NetError;

/// One control instant's input: the sensors and the target's known motion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlInput {
    /// What the sensors (or the estimator) say of the robot.
    pub measurement: Measurement,
    /// The target's position and its derivatives at this instant.
    pub target: TargetState,
    /// The rate of the pose of M as a state estimator gives it (slip included); None when
    /// the law is fed the sensors directly. ch. 2 takes ζ̇ from it instead of differentiating
    /// the pose (a backward difference turns pose noise into ζ̇ noise of noise/dt).
    pub pose_rate: Option<PoseRate>,
    /// How noisy the measurement is, as the state estimator reports it; None for exact
    /// inputs. The laws size their boundary layers and dead zones by it.
    pub noise: Option<InputNoise>,
    /// The estimator's slip velocities [γ̇_R, γ̇_L, η̇] [m/s], only where the scenario tells
    /// the laws (`estimator.slip_to_laws`); the dissertation's laws know nothing of slip, and
    /// with None they do not. The kinematic commands of the backstepping laws and the
    /// baseline then cancel the estimated χ̂ (2.7) ahead of their feedback.
    pub slip_m_s: Option<Vector3<f64>>,
}

/// Standard deviations of what a law reads, from the estimator's covariance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputNoise {
    /// Of the tracking error e, as a vector: √(σ_x² + σ_y² + ‖ζ‖²σ_θ²) \[m\].
    pub tracking_error_m: f64,
    /// Of each wheel's speed (the larger of the two) [rad/s].
    pub wheel_speed_rad_s: f64,
}

/// The motion of M in the world frame, slip included, as an estimator measures it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseRate {
    /// ṗ_M [m/s].
    pub velocity_m_s: Vector2<f64>,
    /// θ̇ [rad/s].
    pub yaw_rate_rad_s: f64,
}

impl ControlInput {
    /// Inputs in the flat layout: the measurement's readings ([`Reading`] order), then the
    /// target's components ([`TargetComponent`] order).
    pub const COUNT: usize = Reading::COUNT + TargetComponent::COUNT;

    /// Position of a target component in the flat layout.
    pub const fn target_index(c: TargetComponent) -> usize {
        Reading::COUNT + c.index()
    }

    /// The input as one flat array: the measurement's readings, then the target's components.
    pub fn to_array(&self) -> [f64; Self::COUNT] {
        let mut a = [0.0; Self::COUNT];
        let (readings, target) = a.split_at_mut(Reading::COUNT);
        readings.copy_from_slice(&self.measurement.to_array());
        target.copy_from_slice(&self.target.to_array());
        a
    }

    /// The input at `t_s` whose values are `values`, in the flat layout.
    pub fn from_array(t_s: f64, values: &[f64; Self::COUNT]) -> ControlInput {
        let (readings, target) = values.split_at(Reading::COUNT);
        let mut m = [0.0; Reading::COUNT];
        m.copy_from_slice(readings);
        let mut d = [0.0; TargetComponent::COUNT];
        d.copy_from_slice(target);
        ControlInput {
            measurement: Measurement::from_array(t_s, &m),
            target: TargetState::from_array(&d),
            pose_rate: None,
            noise: None,
            slip_m_s: None,
        }
    }

    /// Names the first input that is not a finite number: adapters (FMU, CAN) reject such an
    /// input before it reaches a law, whose state it would poison.
    pub fn check_finite(&self) -> Result<(), InputError> {
        let not_finite = |field, value: f64| {
            (!value.is_finite()).then_some(InputError::NotFinite { field, value })
        };
        let m = &self.measurement;
        let first = not_finite("t_s", m.t_s)
            .or_else(|| {
                Reading::ALL
                    .iter()
                    .find_map(|r| not_finite(r.name(), m.get(*r)))
            })
            .or_else(|| {
                TargetComponent::ALL
                    .iter()
                    .find_map(|c| not_finite(c.name(), self.target.get(*c)))
            })
            .or_else(|| {
                let r = self.pose_rate?;
                not_finite("pose_rate.vx_m_s", r.velocity_m_s[0])
                    .or_else(|| not_finite("pose_rate.vy_m_s", r.velocity_m_s[1]))
                    .or_else(|| not_finite("pose_rate.yaw_rate_rad_s", r.yaw_rate_rad_s))
            })
            .or_else(|| {
                let slip = self.slip_m_s?;
                ["slip_r_m_s", "slip_l_m_s", "slip_lateral_m_s"]
                    .into_iter()
                    .zip(slip.iter())
                    .find_map(|(name, v)| not_finite(name, *v))
            });
        first.map_or(Ok(()), Err)
    }
}

/// An input a law must not be given.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InputError {
    /// A reading or target component that is NaN or infinite.
    #[error("input `{field}` is not finite ({value:?})")]
    NotFinite {
        /// The input's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

/// Why a checked step gave no torque.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The input was refused before the law stepped.
    #[error(transparent)]
    Input(InputError),
    /// The law stepped, but its torque is not finite (small by value: a law whose state is
    /// poisoned fails every period, and the real-time loop that reports it must not allocate).
    #[error("the law's torque is not finite ({:?}, {:?}) at t = {t_s:?} s", torque_nm[0], torque_nm[1])]
    Torque {
        /// The control instant \[s\].
        t_s: f64,
        /// The torque the law gave [N·m].
        torque_nm: Vector2<f64>,
    },
}

/// One control instant's output.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Wheel torque command τ = [τ_R, τ_L] [N·m], within the actuators' limit.
    pub torque_nm: Vector2<f64>,
    /// What the law asked before the actuators' limit [N·m] (= `torque_nm` when unsaturated).
    pub demand_nm: Vector2<f64>,
    /// Tracking error e = ζ − ζ_d \[m\] (2.9).
    pub e_m: Vector2<f64>,
    /// Velocity tracking error s = v − v_c [rad/s] (3.13), for the laws that have one.
    pub s_rad_s: Option<Vector2<f64>>,
    /// The command reached the actuators' limit: the law froze its integrators and adaptive
    /// laws over this period.
    pub saturated: bool,
    /// The network's part of this step.
    pub learning: Option<Learning>,
}

impl ControlOutput {
    /// A step whose torque `torque_nm` is not finite, as far as it is known: the torque; the
    /// error is unknown (NaN), and nothing else is claimed.
    pub fn failed(torque_nm: Vector2<f64>) -> ControlOutput {
        ControlOutput {
            torque_nm,
            demand_nm: torque_nm,
            e_m: Vector2::repeat(f64::NAN),
            ..ControlOutput::default()
        }
    }
}

/// What a law's network gave at one step and the error its tuning law used.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Learning {
    /// f̂: the network's estimate of the function its law lumps into f (N·m for the torque-level
    /// laws baseline, ch3, ch4; m/s² for ch2, whose f lives at the level of φ̇).
    pub f_hat: Vector2<f64>,
    /// The error that drives the network's tuning: s for ch3/ch4, e_c for the baseline, φ
    /// for ch2.
    pub error: Vector2<f64>,
    /// Whether the tuning law ran this step (not while saturated, outside the compact set
    /// `NET_DOMAIN`, or on a rate that was not measured).
    pub learned: bool,
}

/// A law's adaptive robust gains and whether an adapted quantity sits on a projection bound.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Adaptation {
    /// Γ̂ of (4.7) [m/s], ch. 4.
    pub gamma_hat_m_s: Option<f64>,
    /// ϒ̂ of (4.16) [N·m], ch. 4.
    pub upsilon_hat_nm: Option<f64>,
    /// An adapted quantity is held at a bound now (the GWN's dilation floor).
    pub at_bound: bool,
    /// The norm of the network's tuned weights (output layer, Frobenius) [-].
    pub weight_norm: Option<f64>,
}

/// A control law run at a fixed period with zero-order hold.
pub trait Law {
    /// Computes the torque for this instant and advances the law's own states (integrals,
    /// adaptive gains, network weights) by one control period.
    fn step(&mut self, input: &ControlInput) -> ControlOutput;
    /// [`Law::step`] for adapters fed from outside (FMU, CAN): a non-finite input is refused
    /// before it reaches the law (whose state it would poison), and a non-finite torque is
    /// reported instead of returned.
    fn step_checked(&mut self, input: &ControlInput) -> Result<ControlOutput, StepError> {
        input.check_finite().map_err(StepError::Input)?;
        let out = self.step(input);
        if out.torque_nm.iter().all(|t| t.is_finite()) {
            Ok(out)
        } else {
            Err(StepError::Torque {
                t_s: input.measurement.t_s,
                torque_nm: out.torque_nm,
            })
        }
    }
    /// Back to the initial state.
    fn reset(&mut self);
    /// The next step does not follow the last one by one period (the law was not stepped for
    /// a while: a hold, an overrun). Rates the law measures by backward difference restart
    /// from their first-sample seed instead of spanning the gap with one period's dt (which
    /// turns the motion over the gap into a one-period spike); everything learned is kept.
    fn resume(&mut self);
    /// The adaptive robust gains now (after the last step).
    fn adaptation(&self) -> Adaptation {
        Adaptation::default()
    }
    /// Visits every number of the law's evolving state (integrals, adaptive gains, network
    /// weights, previous samples) in a fixed order: what saving and restoring it needs.
    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64));
}

/// The laws by name, as the CLI and the scenario files spell them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum LawKind {
    /// `baseline`: Fierro–Lewis, without slip compensation.
    #[serde(rename = "baseline")]
    Baseline,
    /// `ch2`: adaptive computed torque with a three-layer network.
    #[serde(rename = "ch2")]
    Ch2,
    /// `ch3`: robust adaptive backstepping with a Gaussian wavelet network.
    #[serde(rename = "ch3")]
    Ch3,
    /// `ch3-bl`: ch3 with a boundary layer on its robust term (no chattering).
    #[serde(rename = "ch3-bl")]
    Ch3Bl,
    /// `ch4`: finite-time backstepping with an RBF network.
    #[serde(rename = "ch4")]
    Ch4,
}

impl LawKind {
    /// The five laws, in the order of the tables.
    pub const ALL: [LawKind; 5] = [
        LawKind::Baseline,
        LawKind::Ch2,
        LawKind::Ch3,
        LawKind::Ch3Bl,
        LawKind::Ch4,
    ];

    /// The law's name as the CLI and the scenario files spell it (`ch3-bl`).
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Baseline => "baseline",
            LawKind::Ch2 => "ch2",
            LawKind::Ch3 => "ch3",
            LawKind::Ch3Bl => "ch3-bl",
            LawKind::Ch4 => "ch4",
        }
    }

    /// Whether the law has a velocity error s = v − v_c (the backstepping laws and \[8\]).
    pub fn has_velocity_error(self) -> bool {
        !matches!(self, LawKind::Ch2)
    }
}

impl fmt::Display for LawKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for LawKind {
    type Err = LawError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        LawKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| LawError::UnknownLaw(s.to_string()))
    }
}

/// A law's configuration that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawError {
    /// A gain outside its rule.
    #[error(transparent)]
    Gain(#[from] BadValue),
    /// A law's network configuration cannot work.
    #[error("`laws.{law}.net`: {source}")]
    Net {
        /// The law's name.
        law: &'static str,
        /// The network's error.
        #[source]
        source: NetError,
    },
    /// A law's name that is none of the five.
    #[error("unknown law `{0}` (expected one of baseline, ch2, ch3, ch3-bl, ch4)")]
    UnknownLaw(String),
    /// A control period that is not finite and positive \[s\].
    #[error("control period must be finite and > 0 s, got {0:?}")]
    Period(f64),
    /// The nominal robot (the true one scaled by the uncertainty) cannot work.
    #[error("nominal robot: {0}")]
    Nominal(crate::model::ModelError),
}

/// Any of the laws, dispatched statically (no allocation, no vtable).
// The variants differ in size by their networks' fixed capacity; boxing them would put the
// laws on the heap for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyLaw {
    /// The Fierro–Lewis baseline.
    Baseline(Baseline),
    /// Chapter 2.
    Ch2(Ch2),
    /// Chapter 3, with or without its boundary layer.
    Ch3(Ch3),
    /// Chapter 4.
    Ch4(Ch4),
}

impl AnyLaw {
    /// Builds law `kind` with gains `config` for the loop `ctx`.
    pub fn new(kind: LawKind, config: &LawsConfig, ctx: &LawContext) -> Result<AnyLaw, LawError> {
        config.validate()?;
        ctx.validate()?;
        Ok(match kind {
            LawKind::Baseline => AnyLaw::Baseline(Baseline::new(config, ctx)?),
            LawKind::Ch2 => AnyLaw::Ch2(Ch2::new(config, ctx)?),
            LawKind::Ch3 => AnyLaw::Ch3(Ch3::new(config, ctx, false)?),
            LawKind::Ch3Bl => AnyLaw::Ch3(Ch3::new(config, ctx, true)?),
            LawKind::Ch4 => AnyLaw::Ch4(Ch4::new(config, ctx)?),
        })
    }
}

impl Law for AnyLaw {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        match self {
            AnyLaw::Baseline(l) => l.step(input),
            AnyLaw::Ch2(l) => l.step(input),
            AnyLaw::Ch3(l) => l.step(input),
            AnyLaw::Ch4(l) => l.step(input),
        }
    }

    fn reset(&mut self) {
        match self {
            AnyLaw::Baseline(l) => l.reset(),
            AnyLaw::Ch2(l) => l.reset(),
            AnyLaw::Ch3(l) => l.reset(),
            AnyLaw::Ch4(l) => l.reset(),
        }
    }

    fn resume(&mut self) {
        match self {
            AnyLaw::Baseline(l) => l.resume(),
            AnyLaw::Ch2(l) => l.resume(),
            AnyLaw::Ch3(l) => l.resume(),
            AnyLaw::Ch4(l) => l.resume(),
        }
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        match self {
            AnyLaw::Baseline(l) => l.visit_state(f),
            AnyLaw::Ch2(l) => l.visit_state(f),
            AnyLaw::Ch3(l) => l.visit_state(f),
            AnyLaw::Ch4(l) => l.visit_state(f),
        }
    }

    fn adaptation(&self) -> Adaptation {
        match self {
            AnyLaw::Baseline(l) => l.adaptation(),
            AnyLaw::Ch2(l) => l.adaptation(),
            AnyLaw::Ch3(l) => l.adaptation(),
            AnyLaw::Ch4(l) => l.adaptation(),
        }
    }
}

impl<L: Law + Clone> StateVisit for L {
    fn visit(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.visit_state(f);
    }
}
