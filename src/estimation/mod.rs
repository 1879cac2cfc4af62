//! The state estimator between the sensors and the laws: what the robot's pose, wheel speeds
//! and slip are, from quantized encoders, a biased gyro and a slow, late, noisy pose.
//!
//! Two filters in cascade, both Kalman filters whose measurement noise comes from the sensors'
//! declared models:
//! - the wheel filter (`wheel.rs`): each wheel's angle, speed and unmodelled acceleration from
//!   its count, with the commanded torque through the nominal dynamics as known input;
//! - the pose filter (`pose.rs`): an EKF on the pose of M, the slip velocities γ̇_R, γ̇_L, η̇ and
//!   the gyro's bias, predicted at the control rate from the wheel filter's odometry, corrected
//!   by every gyro reading and by each pose at the instant it was measured (its time stamp):
//!   late poses are handled by state history and re-filtering (`history.rs`).
//!
//! It does not assume pure rolling: slip is three of its states, estimated from what the
//! sensors see of it. The laws are not told the slip estimate (they keep what the
//! dissertation gives them) unless the scenario's `estimator.slip_to_laws` says so.
//! Deterministic, and no allocation after construction.
//!
//! Where it differs from ROS `robot_localization` (Moore & Stouch 2014): that package runs an
//! EKF or UKF over a generic 15-state 3-D model (pose, velocities, accelerations) fed by
//! odometry velocities as measurements, with no slip states, so wheel slip shows as odometry
//! error that the pose corrections pull back; here the robot's own slip kinematics (1.8) is the
//! model and slip is estimated. Both handle lagged measurements the same way: a history of
//! filter states and inputs, re-filtered from the late measurement's time stamp.

mod history;
mod pose;
mod wheel;

use nalgebra::{Matrix2, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use history::{Entry, History};
use pose::{Covariance, PoseModel, State, ix};
use wheel::{WheelEstimate, WheelFilter};

use crate::model::{Measurement, Pose, RobotParams};
use crate::rule::{BadValue, Fields, Rule};
use crate::sensors::{SensorFrame, SensorsConfig};

/// The `[estimator]` table: how the estimator models what no sensor declares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorConfig {
    /// The laws see the estimate (true) or the sensors' latest raw readings (false).
    pub enabled: bool,
    /// Density of each slip velocity's random walk [m/s²/√Hz]: how fast slip may change.
    pub slip_walk_m_s2_sqrt_hz: f64,
    /// Standard deviation of the slip velocities before any pose [m/s].
    pub slip_prior_m_s: f64,
    /// Density of the random walk of what the nominal dynamics miss, per wheel
    /// [rad/s³/√Hz]: it sets the wheel filter's bandwidth against the count's noise.
    pub wheel_acceleration_walk_rad_s3_sqrt_hz: f64,
    /// How late a pose may arrive and still be used \[s\] (at least the pose's latency).
    pub history_s: f64,
    /// Tell the laws the slip estimate (off: they know nothing of slip, as in the
    /// dissertation).
    pub slip_to_laws: bool,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            enabled: true,
            slip_walk_m_s2_sqrt_hz: 1e-4,
            slip_prior_m_s: 0.5,
            wheel_acceleration_walk_rad_s3_sqrt_hz: 0.3,
            history_s: 0.1,
            slip_to_laws: false,
        }
    }
}

/// An estimator configuration that cannot work, with the field at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimatorError {
    /// A number outside its rule.
    #[error(transparent)]
    Value(#[from] BadValue),
    /// A combination of fields that cannot work.
    #[error("`{field}` {reason}")]
    Invalid {
        /// The field's dotted name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

impl EstimatorConfig {
    /// Checks the table against the sensors it will read and the control period.
    pub fn validate(
        &self,
        sensors: &SensorsConfig,
        control_period_s: f64,
    ) -> Result<(), EstimatorError> {
        let f = Fields {
            prefix: "estimator",
        };
        f.check(
            "slip_walk_m_s2_sqrt_hz",
            self.slip_walk_m_s2_sqrt_hz,
            Rule::NonNegative,
        )?;
        f.check("slip_prior_m_s", self.slip_prior_m_s, Rule::Positive)?;
        f.check(
            "wheel_acceleration_walk_rad_s3_sqrt_hz",
            self.wheel_acceleration_walk_rad_s3_sqrt_hz,
            Rule::Positive,
        )?;
        f.check("history_s", self.history_s, Rule::Positive)?;
        let latency_s = sensors.pose.map_or(0.0, |p| p.latency_s);
        if self.history_s < latency_s + control_period_s {
            return Err(EstimatorError::Invalid {
                field: "estimator.history_s",
                reason: format!(
                    "({} s) must cover the pose's latency plus one control period ({} s)",
                    self.history_s,
                    latency_s + control_period_s
                ),
            });
        }
        if self.history_s / control_period_s > MAX_HISTORY as f64 {
            return Err(EstimatorError::Invalid {
                field: "estimator.history_s",
                reason: format!("spans more than {MAX_HISTORY} control periods"),
            });
        }
        Ok(())
    }
}

/// The longest history, in control periods.
const MAX_HISTORY: usize = 10_000;

/// A variance no reading is trusted beyond (an undeclared, exact sensor) [unit²].
const EXACT_VAR: f64 = 1e-14;

/// Standard deviations the estimator reports beside its estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EstimateStd {
    /// x \[m\], y \[m\], θ \[rad\].
    pub pose: Vector3<f64>,
    /// γ̇_R, γ̇_L, η̇ [m/s].
    pub slip_m_s: Vector3<f64>,
    /// The gyro's bias \[rad/s\].
    pub gyro_bias_rad_s: f64,
    /// φ̇_R, φ̇_L [rad/s].
    pub wheel_speed_rad_s: Vector2<f64>,
}

/// What the estimator says at one control instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// The control instant \[s\].
    pub t_s: f64,
    /// Whether a pose has arrived yet (before it, nothing below the wheels is known).
    pub ready: bool,
    /// The pose of M, θ continuous (unwrapped) from the first pose's.
    pub pose: Pose,
    /// φ_R, φ_L \[rad\].
    pub wheel_angle_rad: Vector2<f64>,
    /// φ̇_R, φ̇_L [rad/s].
    pub wheel_speed_rad_s: Vector2<f64>,
    /// θ̇, slip included [rad/s].
    pub yaw_rate_rad_s: f64,
    /// ṗ_M in the world frame, slip included [m/s].
    pub velocity_m_s: Vector2<f64>,
    /// γ̇_R, γ̇_L, η̇ [m/s].
    pub slip_m_s: Vector3<f64>,
    /// The gyro's bias \[rad/s\].
    pub gyro_bias_rad_s: f64,
    /// The standard deviations of the above.
    pub std: EstimateStd,
}

impl Estimate {
    /// The estimate as the sensors' layout: what a law reads.
    pub fn measurement(&self) -> Measurement {
        Measurement {
            t_s: self.t_s,
            wheel_angle_rad: self.wheel_angle_rad,
            wheel_speed_rad_s: self.wheel_speed_rad_s,
            yaw_rate_rad_s: self.yaw_rate_rad_s,
            pose: self.pose,
        }
    }
}

/// What the estimator is scored against: the plant's true state at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueState {
    /// The true pose of M.
    pub pose: Pose,
    /// γ̇_R, γ̇_L, η̇ [m/s].
    pub slip_m_s: Vector3<f64>,
    /// The gyro's true bias \[rad/s\].
    pub gyro_bias_rad_s: f64,
}

/// What happened to the poses that arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoseCounters {
    /// Applied at their time stamp.
    pub applied: u64,
    /// Stamped before the history reaches (or before the filter started): dropped.
    pub too_old: u64,
    /// Stamped after the instant they arrived at: dropped.
    pub from_the_future: u64,
}

/// The estimator; see the module's documentation.
#[derive(Debug, PartialEq)]
pub struct Estimator {
    model: PoseModel,
    /// M̂⁻¹: the nominal dynamics the wheel filter predicts with [1/(kg·m²)].
    mass_matrix_inv: Matrix2<f64>,
    /// The encoders' filter; None for exact encoders, whose readings are used as they are.
    wheels: Option<WheelFilter>,
    gyro_var: f64,
    pose_var: Vector3<f64>,
    slip_prior_var: f64,
    bias_prior_var: f64,
    history: History,
    /// The filter has started (a pose arrived), at this instant.
    started_at_s: Option<f64>,
    /// The wheels as last estimated (odometry is their difference).
    last_wheels: Option<(f64, WheelEstimate)>,
    counters: PoseCounters,
    /// Normalized innovation squared of the last pose applied (NaN before any).
    last_pose_nis: f64,
    /// The time stamp of the last pose applied \[s\].
    last_pose_stamp_s: f64,
    slip_adaptation: SlipAdaptation,
}

/// How fast slip may change, matched to what the poses show (innovation-based adaptive
/// estimation: Mehra, "Approaches to adaptive filtering", IEEE TAC 17(5), 1972; Mohamed &
/// Schwarz, J. Geodesy 73, 1999, in its simplest, one-factor form). The configured slip walk
/// is the rate for a floor whose slip changes slowly; when slip changes faster (the rise at
/// the start, a wet patch) the filter lags and its pose innovations grow beyond what its
/// covariance predicts: their normalized square (NIS, mean 3 for a consistent filter),
/// averaged over about a second of poses, scales the walk's variance by (NIS̄/3)², never
/// below 1. A filter that keeps up sees NIS̄ ≈ 3 and keeps the configured walk.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SlipAdaptation {
    /// Exponential average of the pose NIS.
    mean_nis: f64,
}

impl SlipAdaptation {
    /// Degrees of freedom of a pose innovation: the NIS's mean for a consistent filter.
    const DOF: f64 = 3.0;
    /// Time constant of the average \[s\].
    const AVERAGE_S: f64 = 0.3;
    /// The largest factor on the walk's variance.
    const MAX_SCALE: f64 = 1e6;

    fn new() -> SlipAdaptation {
        SlipAdaptation {
            mean_nis: Self::DOF,
        }
    }

    /// Takes the NIS of a pose `dt_s` after the previous one; returns the walk's factor.
    fn update(&mut self, nis: f64, dt_s: f64) -> f64 {
        if nis.is_finite() {
            let a = 1.0 - (-dt_s.max(0.0) / Self::AVERAGE_S).exp();
            self.mean_nis += a * (nis - self.mean_nis);
        }
        self.scale()
    }

    fn scale(&self) -> f64 {
        (self.mean_nis / Self::DOF)
            .powi(3)
            .clamp(1.0, Self::MAX_SCALE)
    }
}

impl Clone for Estimator {
    fn clone(&self) -> Estimator {
        Estimator {
            model: self.model,
            mass_matrix_inv: self.mass_matrix_inv,
            wheels: self.wheels,
            gyro_var: self.gyro_var,
            pose_var: self.pose_var,
            slip_prior_var: self.slip_prior_var,
            bias_prior_var: self.bias_prior_var,
            history: self.history.clone(),
            started_at_s: self.started_at_s,
            last_wheels: self.last_wheels,
            counters: self.counters,
            last_pose_nis: self.last_pose_nis,
            last_pose_stamp_s: self.last_pose_stamp_s,
            slip_adaptation: self.slip_adaptation,
        }
    }

    /// Copies `source` into this estimator's own storage: no allocation when both have the
    /// same history capacity (copies of one estimator), so a face can keep a pending copy
    /// next to the committed one at every control instant (the FMU's feedthrough).
    fn clone_from(&mut self, source: &Estimator) {
        // Every field named: a new one does not compile until it is copied here.
        let Estimator {
            model,
            mass_matrix_inv,
            wheels,
            gyro_var,
            pose_var,
            slip_prior_var,
            bias_prior_var,
            history,
            started_at_s,
            last_wheels,
            counters,
            last_pose_nis,
            last_pose_stamp_s,
            slip_adaptation,
        } = source;
        self.model = *model;
        self.mass_matrix_inv = *mass_matrix_inv;
        self.wheels = *wheels;
        self.gyro_var = *gyro_var;
        self.pose_var = *pose_var;
        self.slip_prior_var = *slip_prior_var;
        self.bias_prior_var = *bias_prior_var;
        self.history.clone_from(history);
        self.started_at_s = *started_at_s;
        self.last_wheels = *last_wheels;
        self.counters = *counters;
        self.last_pose_nis = *last_pose_nis;
        self.last_pose_stamp_s = *last_pose_stamp_s;
        self.slip_adaptation = *slip_adaptation;
    }
}

impl Estimator {
    /// The estimator for the robot `nominal` (the one the laws believe in) read by `sensors`
    /// on a control period of `control_period_s`; both configurations must have been
    /// validated.
    pub fn new(
        config: &EstimatorConfig,
        sensors: &SensorsConfig,
        nominal: &RobotParams,
        control_period_s: f64,
    ) -> Estimator {
        let wheels = sensors.encoders.map(|e| {
            WheelFilter::new(
                e.count_rad(),
                config.wheel_acceleration_walk_rad_s3_sqrt_hz,
                1.0,
                10.0,
            )
        });
        let gyro_var = sensors.gyro.map_or(EXACT_VAR, |g| {
            g.noise_density_rad_s_sqrt_hz.powi(2) * g.rate_hz + EXACT_VAR
        });
        let pose_var = sensors.pose.map_or(Vector3::repeat(EXACT_VAR), |p| {
            Vector3::new(
                p.noise_xy_m.powi(2),
                p.noise_xy_m.powi(2),
                p.noise_theta_rad.powi(2),
            ) + Vector3::repeat(EXACT_VAR)
        });
        let bias_prior_var = sensors
            .gyro
            .map_or(EXACT_VAR, |g| g.bias_rad_s.powi(2) + 1e-8);
        let bias_walk_var = sensors
            .gyro
            .map_or(0.0, |g| g.bias_walk_rad_s2_sqrt_hz.powi(2));
        let history_len = (config.history_s / control_period_s).ceil() as usize + 1;
        Estimator {
            model: PoseModel {
                wheel_radius_m: nominal.wheel_radius_m,
                half_track_m: nominal.half_track_m,
                slip_walk_var: config.slip_walk_m_s2_sqrt_hz.powi(2),
                slip_walk_scale: 1.0,
                bias_walk_var,
            },
            mass_matrix_inv: nominal
                .mass_matrix()
                .try_inverse()
                .expect("M̂ is positive definite for validated parameters"),
            wheels,
            gyro_var,
            pose_var,
            slip_prior_var: config.slip_prior_m_s.powi(2),
            bias_prior_var,
            history: History::new(history_len),
            started_at_s: None,
            last_wheels: None,
            counters: PoseCounters::default(),
            last_pose_nis: f64::NAN,
            last_pose_stamp_s: 0.0,
            slip_adaptation: SlipAdaptation::new(),
        }
    }

    /// One control instant: `applied_torque_nm` is the command the drives held over the
    /// period that ends now, `frame` what the sensors deliver now.
    pub fn step(&mut self, applied_torque_nm: &Vector2<f64>, frame: &SensorFrame) -> Estimate {
        let t_s = frame.t_s;
        let dt_s = self.last_wheels.map(|(t0, _)| t_s - t0);
        let wheels = self.wheels_at(applied_torque_nm, frame, dt_s);
        let (odometry, odometry_var) = match (dt_s, self.last_wheels) {
            (Some(dt), Some((_, prev))) if dt > 0.0 => (
                (wheels.angle_rad - prev.angle_rad) / dt,
                (wheels.speed_var + prev.speed_var) * 0.5,
            ),
            _ => (wheels.speed_rad_s, wheels.speed_var),
        };
        self.last_wheels = Some((t_s, wheels));
        let mut entry = Entry {
            t_s,
            odometry_rad_s: odometry,
            odometry_var,
            speed_rad_s: wheels.speed_rad_s,
            speed_var: wheels.speed_var,
            gyro: frame.gyro.map(|g| (g.yaw_rate_rad_s, self.gyro_var)),
            pose: None,
            ..Entry::empty()
        };
        if self.started_at_s.is_some() {
            let prev = self.history.back(0);
            (entry.x, entry.p) = (prev.x, prev.p);
            self.filter(&mut entry, t_s - prev.t_s);
        }
        self.history.push(entry);
        if let Some(pose) = frame.pose {
            self.take_pose(t_s, pose.measured_at_s, &pose.pose);
        }
        self.estimate(t_s, &wheels)
    }

    /// The wheels now: filtered from the count, or the exact encoders' readings.
    fn wheels_at(
        &mut self,
        torque_nm: &Vector2<f64>,
        frame: &SensorFrame,
        dt_s: Option<f64>,
    ) -> WheelEstimate {
        let Some(filter) = &mut self.wheels else {
            return match frame.encoders {
                Some(e) => WheelEstimate {
                    angle_rad: e.angle_rad,
                    speed_rad_s: e.speed_rad_s,
                    speed_var: Vector2::repeat(EXACT_VAR),
                },
                None => self.last_wheels.map_or(
                    WheelEstimate {
                        angle_rad: Vector2::zeros(),
                        speed_rad_s: Vector2::zeros(),
                        speed_var: Vector2::repeat(EXACT_VAR),
                    },
                    |(_, w)| w,
                ),
            };
        };
        if filter.started() {
            if let Some(dt) = dt_s.filter(|dt| *dt > 0.0) {
                filter.predict(&(self.mass_matrix_inv * torque_nm), dt);
            }
            if let Some(e) = frame.encoders {
                filter.update(&e.angle_rad);
            }
        } else if let Some(e) = frame.encoders {
            filter.start(&e.angle_rad, &e.speed_rad_s);
        }
        filter.estimate()
    }

    /// Predicts `entry`'s state over `dt_s` from the posterior it holds, then corrects it by
    /// the readings it holds.
    fn filter(&self, entry: &mut Entry, dt_s: f64) {
        let m = &self.model;
        if dt_s > 0.0 {
            m.predict(
                &mut entry.x,
                &mut entry.p,
                &entry.odometry_rad_s,
                &entry.odometry_var,
                dt_s,
            );
        }
        if let Some((z, z_var)) = entry.gyro {
            m.update_gyro(
                &mut entry.x,
                &mut entry.p,
                z,
                z_var,
                &entry.speed_rad_s,
                &entry.speed_var,
            );
        }
        if let Some((z, r_var)) = entry.pose {
            pose::update_pose(&mut entry.x, &mut entry.p, &z, &r_var);
        }
        pose::symmetrize(&mut entry.p);
    }

    /// A pose measured at `stamp_s` arrives at `now_s`: applied at its instant, and the
    /// instants since filtered again.
    fn take_pose(&mut self, now_s: f64, stamp_s: f64, z: &Pose) {
        if stamp_s > now_s + 1e-9 {
            self.counters.from_the_future += 1;
            return;
        }
        let oldest_s = self.started_at_s.unwrap_or(f64::NEG_INFINITY);
        let Some(age) = self
            .history
            .age_of(stamp_s)
            .filter(|&a| self.history.back(a).t_s >= oldest_s - 1e-9)
        else {
            self.counters.too_old += 1;
            return;
        };
        self.counters.applied += 1;
        let entry = self.history.back_mut(age);
        if self.started_at_s.is_none() {
            // The first pose starts the filter: it is the prior, not a correction of one.
            entry.x = State::zeros();
            entry.x[ix::X] = z.x_m;
            entry.x[ix::Y] = z.y_m;
            entry.x[ix::THETA] = z.theta_rad;
            entry.p = Covariance::zeros();
            let p = &mut entry.p;
            (p[(ix::X, ix::X)], p[(ix::Y, ix::Y)]) = (self.pose_var[0], self.pose_var[1]);
            p[(ix::THETA, ix::THETA)] = self.pose_var[2];
            for i in [ix::SLIP_R, ix::SLIP_L, ix::SLIP_LATERAL] {
                p[(i, i)] = self.slip_prior_var;
            }
            p[(ix::BIAS, ix::BIAS)] = self.bias_prior_var;
            self.started_at_s = Some(entry.t_s);
        } else {
            entry.pose = Some((*z, self.pose_var));
            let nis = pose::update_pose(&mut entry.x, &mut entry.p, z, &self.pose_var);
            pose::symmetrize(&mut entry.p);
            let since_s = stamp_s - self.last_pose_stamp_s;
            self.model.slip_walk_scale = self.slip_adaptation.update(nis, since_s);
            self.last_pose_nis = nis;
        }
        self.last_pose_stamp_s = stamp_s;
        for a in (0..age).rev() {
            let prev = *self.history.back(a + 1);
            let mut e = *self.history.back(a);
            (e.x, e.p) = (prev.x, prev.p);
            let dt_s = e.t_s - prev.t_s;
            self.filter(&mut e, dt_s);
            *self.history.back_mut(a) = e;
        }
    }

    fn estimate(&self, t_s: f64, wheels: &WheelEstimate) -> Estimate {
        let mut out = Estimate {
            t_s,
            wheel_angle_rad: wheels.angle_rad,
            wheel_speed_rad_s: wheels.speed_rad_s,
            std: EstimateStd {
                wheel_speed_rad_s: wheels.speed_var.map(f64::sqrt),
                ..EstimateStd::default()
            },
            ..Estimate::default()
        };
        if self.started_at_s.is_none() {
            return out;
        }
        let e = self.history.back(0);
        let (x, p) = (&e.x, &e.p);
        let v = &wheels.speed_rad_s;
        out.ready = true;
        out.pose = Pose {
            x_m: x[ix::X],
            y_m: x[ix::Y],
            theta_rad: x[ix::THETA],
        };
        out.yaw_rate_rad_s = self.model.yaw_rate(x, v);
        out.velocity_m_s = self.model.velocity(x, v);
        out.slip_m_s = Vector3::new(x[ix::SLIP_R], x[ix::SLIP_L], x[ix::SLIP_LATERAL]);
        out.gyro_bias_rad_s = x[ix::BIAS];
        let sd = |i: usize| p[(i, i)].max(0.0).sqrt();
        out.std.pose = Vector3::new(sd(ix::X), sd(ix::Y), sd(ix::THETA));
        out.std.slip_m_s = Vector3::new(sd(ix::SLIP_R), sd(ix::SLIP_L), sd(ix::SLIP_LATERAL));
        out.std.gyro_bias_rad_s = sd(ix::BIAS);
        out
    }

    /// The normalized estimation error squared of the pose filter's state now against
    /// `truth` (7 degrees of freedom: pose, slip velocities, bias); NaN before it started.
    pub fn nees(&self, truth: &TrueState) -> f64 {
        if self.started_at_s.is_none() {
            return f64::NAN;
        }
        let e = self.history.back(0);
        let mut t = State::zeros();
        t[ix::X] = truth.pose.x_m;
        t[ix::Y] = truth.pose.y_m;
        t[ix::THETA] = truth.pose.theta_rad;
        t[ix::SLIP_R] = truth.slip_m_s[0];
        t[ix::SLIP_L] = truth.slip_m_s[1];
        t[ix::SLIP_LATERAL] = truth.slip_m_s[2];
        t[ix::BIAS] = truth.gyro_bias_rad_s;
        pose::nees(&e.x, &e.p, &t)
    }

    /// Degrees of freedom of [`Estimator::nees`].
    pub const NEES_DOF: usize = pose::N;

    /// What happened to the poses so far (applied, too old, from the future).
    pub fn pose_counters(&self) -> PoseCounters {
        self.counters
    }

    /// Normalized innovation squared of the last pose applied (3 degrees of freedom).
    pub fn last_pose_nis(&self) -> f64 {
        self.last_pose_nis
    }

    /// Back to before the first reading.
    pub fn reset(&mut self) {
        if let Some(w) = &mut self.wheels {
            w.reset();
        }
        self.history.clear();
        self.started_at_s = None;
        self.last_wheels = None;
        self.counters = PoseCounters::default();
        self.last_pose_nis = f64::NAN;
        self.last_pose_stamp_s = 0.0;
        self.slip_adaptation = SlipAdaptation::new();
        self.model.slip_walk_scale = 1.0;
    }

    /// Visits every number of the estimator's evolving state in a fixed order.
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        if let Some(w) = &mut self.wheels {
            w.visit_state(f);
        }
        self.history.visit_state(f);
        let mut started = f64::from(u8::from(self.started_at_s.is_some()));
        let mut started_at = self.started_at_s.unwrap_or(0.0);
        f(&mut started);
        f(&mut started_at);
        self.started_at_s = (started != 0.0).then_some(started_at);
        let mut has_last = f64::from(u8::from(self.last_wheels.is_some()));
        let (mut t, mut w) = self.last_wheels.unwrap_or((
            0.0,
            WheelEstimate {
                angle_rad: Vector2::zeros(),
                speed_rad_s: Vector2::zeros(),
                speed_var: Vector2::zeros(),
            },
        ));
        f(&mut has_last);
        f(&mut t);
        w.angle_rad.iter_mut().for_each(&mut *f);
        w.speed_rad_s.iter_mut().for_each(&mut *f);
        w.speed_var.iter_mut().for_each(&mut *f);
        self.last_wheels = (has_last != 0.0).then_some((t, w));
        for c in [
            &mut self.counters.applied,
            &mut self.counters.too_old,
            &mut self.counters.from_the_future,
        ] {
            let mut v = *c as f64;
            f(&mut v);
            *c = v as u64;
        }
        f(&mut self.last_pose_stamp_s);
        f(&mut self.slip_adaptation.mean_nis);
        self.model.slip_walk_scale = self.slip_adaptation.scale();
    }
}
