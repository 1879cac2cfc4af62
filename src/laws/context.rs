//! What a law is told about the loop it runs in, besides its gains: the robot it believes in,
//! the control period, the actuators' limit and the scale of the motion it will be asked for.
//! Every face (simulator, FMU, CAN gateway) builds it from the scenario the same way
//! ([`crate::config::Scenario::law_context`]).

use super::LawError;
use crate::model::{RobotParams, Trajectory};
use crate::rule::Rule;

/// The loop a law runs in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawContext {
    /// The robot the law believes in (the true one scaled by the model uncertainty).
    pub nominal: RobotParams,
    /// Control period; the command is held in between (zero-order hold) \[s\].
    pub dt_s: f64,
    /// The actuators' torque limit per wheel [N·m]: the law saturates its command there and,
    /// while saturated, stops its integrators and adaptive laws winding up. None: no limit.
    pub torque_limit_nm: Option<f64>,
    /// The size of the target's motion: the laws scale their networks' inputs by it.
    pub motion: MotionScale,
}

/// The peak speed and acceleration of the target over a run: what the networks' input
/// scaling derives from, so a scenario with another trajectory needs no retuning of spans.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionScale {
    /// Peak target speed ‖ṗ_D‖, at least [`MotionScale::MIN_SPEED_M_S`] [m/s].
    pub speed_m_s: f64,
    /// Peak target acceleration ‖p̈_D‖, at least [`MotionScale::MIN_ACCELERATION_M_S2`] [m/s²].
    pub acceleration_m_s2: f64,
}

impl MotionScale {
    /// Floors, so that a target at rest or on a straight line still gives a finite scaling.
    pub const MIN_SPEED_M_S: f64 = 0.1;
    /// The floor of the peak acceleration [m/s²].
    pub const MIN_ACCELERATION_M_S2: f64 = 0.1;
    /// Samples over the run the peaks are taken on.
    const SAMPLES: u32 = 4096;

    /// The peaks of `trajectory` over [0, `duration_s`].
    pub fn of(trajectory: &Trajectory, duration_s: f64) -> MotionScale {
        let mut speed: f64 = 0.0;
        let mut acc: f64 = 0.0;
        for i in 0..=Self::SAMPLES {
            let t = duration_s * f64::from(i) / f64::from(Self::SAMPLES);
            let d = trajectory.at(t);
            speed = speed.max(d.vel_m_s.norm());
            acc = acc.max(d.acc_m_s2.norm());
        }
        MotionScale {
            speed_m_s: speed.max(Self::MIN_SPEED_M_S),
            acceleration_m_s2: acc.max(Self::MIN_ACCELERATION_M_S2),
        }
    }

    /// The wheel speed that moves the robot at the peak speed [rad/s].
    pub fn wheel_speed_rad_s(&self, robot: &RobotParams) -> f64 {
        self.speed_m_s / robot.wheel_radius_m
    }

    /// The wheel acceleration that moves the robot at the peak acceleration [rad/s²].
    pub fn wheel_acceleration_rad_s2(&self, robot: &RobotParams) -> f64 {
        self.acceleration_m_s2 / robot.wheel_radius_m
    }

    /// A bound on the wheel accelerations a robot tracking the target exactly (e = 0, no slip)
    /// needs, with the target C ahead of its axle [rad/s²]: its body turns at θ̇ ≤ ‖ṗ_D‖/C,
    /// so the target's acceleration seen from the body is at most ‖p̈_D‖ + ‖ṗ_D‖²/C, and
    /// h(ζ_d)⁻¹ turns that into wheel accelerations of at most (1 + b/C)/r times it.
    pub fn wheel_acceleration_bound_rad_s2(&self, robot: &RobotParams, c_m: f64) -> f64 {
        let body = self.acceleration_m_s2 + self.speed_m_s * self.speed_m_s / c_m;
        (1.0 + robot.half_track_m / c_m) * body / robot.wheel_radius_m
    }
}

impl LawContext {
    /// Checks the period, the nominal robot and the motion scale: what every law's `new` assumes.
    pub fn validate(&self) -> Result<(), LawError> {
        if !Rule::Positive.holds(self.dt_s) {
            return Err(LawError::Period(self.dt_s));
        }
        self.nominal.validate().map_err(LawError::Nominal)?;
        if let Some(l) = self.torque_limit_nm {
            Rule::Positive.check("torque_limit_nm", l)?;
        }
        Rule::Positive.check("motion.speed_m_s", self.motion.speed_m_s)?;
        Rule::Positive.check("motion.acceleration_m_s2", self.motion.acceleration_m_s2)?;
        Ok(())
    }

    /// λ_min(M̂): the smallest wheel-space inertia the law believes in [kg·m²]. The sampled
    /// (zero-order hold) loop with a gain G on s is stable for G·dt/λ_min(M) < 2.
    pub fn min_inertia_kg_m2(&self) -> f64 {
        let m = self.nominal.mass_matrix();
        // M = [d o; o d]: eigenvalues d ± |o|.
        m[(0, 0)] - m[(0, 1)].abs()
    }
}
