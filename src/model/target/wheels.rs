//! What a target asks of the wheels, and a file target re-timed to stay within the wheels'
//! declared limits (beyond the dissertation, which assumes any target can be followed).
//!
//! The demand is that of a robot tracking the target exactly (e = 0 in (2.9), no slip): the
//! target D sits C ahead of the axle midpoint M, D = M + C [cos θ, sin θ]ᵀ, so with
//! u = R(θ)ᵀ ṗ_D the body moves at v = u₁ and turns at ω = θ̇ = u₂ / C (the heading follows the
//! target like a trailer its hitch: stable whichever way D moves). Differentiating,
//! v̇ = a₁ + C ω² and ω̇ = (a₂ − ω v) / C with a = R(θ)ᵀ p̈_D, and the wheels turn at
//! φ̇_R,L = (v ± b ω) / r, φ̈_R,L = (v̇ ± b ω̇) / r.
//!
//! Slowing the target's timing by a factor k keeps its path and the heading along it (the
//! heading's equation in the path's own parameter does not depend on the timing) and divides
//! every wheel speed by k and every wheel acceleration by k²: the smallest
//! k = max(1, φ̇/φ̇_max, √(φ̈/φ̈_max)) brings the demand within the limits, as a drive's speed
//! limiter would, but planned ahead instead of clipping the commands.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::Trajectory;
use crate::model::rotate_to_body;

/// The wheels' declared limits (a scenario's `[wheel_limits]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelLimits {
    /// |φ̇| of either wheel [rad/s].
    pub max_speed_rad_s: f64,
    /// |φ̈| of either wheel [rad/s²].
    pub max_accel_rad_s2: f64,
}

/// What the demand is computed on: the robot's geometry and where D sits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingGeometry {
    /// r \[m\].
    pub wheel_radius_m: f64,
    /// b \[m\].
    pub half_track_m: f64,
    /// C: the target's place ahead of the axle, ζ_d = [C, 0]ᵀ (2.9) \[m\].
    pub distance_m: f64,
}

/// The wheels' motion at one instant of exact tracking.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelMotion {
    /// The instant \[s\].
    pub t_s: f64,
    /// φ̇_R, φ̇_L [rad/s].
    pub speed_rad_s: Vector2<f64>,
    /// φ̈_R, φ̈_L [rad/s²].
    pub accel_rad_s2: Vector2<f64>,
}

/// The largest wheel speed and acceleration over a run, and when.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelDemand {
    /// The largest |φ̇| of either wheel [rad/s].
    pub max_speed_rad_s: f64,
    /// When \[s\].
    pub speed_at_s: f64,
    /// The largest |φ̈| of either wheel [rad/s²].
    pub max_accel_rad_s2: f64,
    /// When \[s\].
    pub accel_at_s: f64,
}

impl WheelDemand {
    /// The smallest factor ≥ 1 by which slowing the timing brings this demand within `limits`.
    pub fn time_factor(&self, limits: &WheelLimits) -> f64 {
        let speed = self.max_speed_rad_s / limits.max_speed_rad_s;
        let accel = (self.max_accel_rad_s2 / limits.max_accel_rad_s2).sqrt();
        speed.max(accel).max(1.0)
    }
}

/// A streamed target against the wheels' declared limits, step by step. Its follower cannot
/// re-time a stream (what comes next is the planner's; slowing the timing would put the target
/// behind the planner's clock): the planner must keep within the limits, and the face reports
/// the steps at which it did not and by how much the timing would have had to slow.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StreamDemand {
    /// Steps whose target asked more than a limit of a wheel (exact tracking at the robot's
    /// heading of the step).
    pub beyond_limits: u64,
    /// The largest time factor a step's demand asked for (1: within the limits).
    pub max_time_factor: f64,
}

impl StreamDemand {
    /// The step at heading `theta_rad` following `target` (its velocity and acceleration).
    pub fn observe(
        &mut self,
        geometry: &TrackingGeometry,
        limits: &WheelLimits,
        theta_rad: f64,
        target: &super::TargetState,
    ) {
        let m = geometry.wheels(0.0, theta_rad, &target.vel_m_s, &target.acc_m_s2);
        let demand = WheelDemand {
            max_speed_rad_s: m.speed_rad_s.amax(),
            max_accel_rad_s2: m.accel_rad_s2.amax(),
            ..WheelDemand::default()
        };
        let factor = demand.time_factor(limits);
        // NaN (a target or heading not finite) counts as beyond: never a silent pass.
        if factor.is_nan() || factor > 1.0 {
            self.beyond_limits += 1;
        }
        self.max_time_factor = self.max_time_factor.max(factor).max(1.0);
    }
}

/// Below this speed [m/s] the target is at rest and gives the heading no direction.
const AT_REST_M_S: f64 = 1e-9;

/// The wheels' motion every `step_s` from 0 to `duration_s` (RK2 midpoint on the heading).
/// The heading starts along the target's first motion: the robot is taken as settled on the
/// path, so the demand is the path's, not the law's start-up transient (which the torque
/// limit bounds). While the target has not moved yet the wheels rest.
pub fn wheel_motion<'a>(
    trajectory: &'a Trajectory,
    geometry: &TrackingGeometry,
    duration_s: f64,
    step_s: f64,
) -> impl Iterator<Item = WheelMotion> + use<'a> {
    let g = *geometry;
    let steps = (duration_s / step_s).floor() as u64;
    let mut heading: Option<f64> = None;
    (0..=steps).map(move |i| {
        let t_s = i as f64 * step_s;
        let d = trajectory.at(t_s);
        let theta = match heading {
            Some(theta) => theta,
            None if d.vel_m_s.norm() > AT_REST_M_S => d.vel_m_s.y.atan2(d.vel_m_s.x),
            None => {
                return WheelMotion {
                    t_s,
                    ..WheelMotion::default()
                };
            }
        };
        let motion = g.wheels(t_s, theta, &d.vel_m_s, &d.acc_m_s2);
        // θ̇ = u₂ / C, one midpoint step to the next instant.
        let rate = |t: f64, th: f64| rotate_to_body(th, &trajectory.at(t).vel_m_s).y / g.distance_m;
        let half = theta + 0.5 * step_s * rate(t_s, theta);
        heading = Some(theta + step_s * rate(t_s + 0.5 * step_s, half));
        motion
    })
}

/// The largest wheel speed and acceleration of [`wheel_motion`].
pub fn wheel_demand(
    trajectory: &Trajectory,
    geometry: &TrackingGeometry,
    duration_s: f64,
    step_s: f64,
) -> WheelDemand {
    let mut demand = WheelDemand::default();
    for m in wheel_motion(trajectory, geometry, duration_s, step_s) {
        let speed = m.speed_rad_s.amax();
        if speed > demand.max_speed_rad_s {
            demand.max_speed_rad_s = speed;
            demand.speed_at_s = m.t_s;
        }
        let accel = m.accel_rad_s2.amax();
        if accel > demand.max_accel_rad_s2 {
            demand.max_accel_rad_s2 = accel;
            demand.accel_at_s = m.t_s;
        }
    }
    demand
}

impl TrackingGeometry {
    /// The wheels of a robot at heading `theta` tracking D exactly as it moves at `vel`, `acc`.
    fn wheels(&self, t_s: f64, theta: f64, vel: &Vector2<f64>, acc: &Vector2<f64>) -> WheelMotion {
        let (r, b, c) = (self.wheel_radius_m, self.half_track_m, self.distance_m);
        let u = rotate_to_body(theta, vel);
        let a = rotate_to_body(theta, acc);
        let (v, omega) = (u.x, u.y / c);
        let v_dot = a.x + c * omega * omega;
        let omega_dot = (a.y - omega * v) / c;
        WheelMotion {
            t_s,
            speed_rad_s: Vector2::new(v + b * omega, v - b * omega) / r,
            accel_rad_s2: Vector2::new(v_dot + b * omega_dot, v_dot - b * omega_dot) / r,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GEOMETRY: TrackingGeometry = TrackingGeometry {
        wheel_radius_m: 0.1,
        half_track_m: 0.2,
        distance_m: 1.0,
    };

    #[test]
    fn on_the_circle_the_wheels_turn_as_a_unicycle_on_a_circle_of_the_same_rate() {
        // D on a circle of radius R at rate υ; once settled, M runs the concentric circle of
        // radius √(R² − C²) at the same rate: v = υ√(R² − C²), |ω| = υ, no acceleration.
        let (radius, rate) = (3.0_f64, 0.2);
        let v = rate * (radius * radius - 1.0).sqrt();
        let (outer, inner) = ((v + 0.2 * rate) / 0.1, (v - 0.2 * rate) / 0.1);
        let last = wheel_motion(&Trajectory::CIRCLE, &GEOMETRY, 60.0, 1e-3)
            .last()
            .unwrap();
        // Clockwise: the left wheel is the outer one.
        assert!(
            (last.speed_rad_s.y - outer).abs() < 1e-6,
            "{last:?} vs {outer}"
        );
        assert!(
            (last.speed_rad_s.x - inner).abs() < 1e-6,
            "{last:?} vs {inner}"
        );
        assert!(last.accel_rad_s2.amax() < 1e-6, "{last:?}");
    }

    #[test]
    fn slowing_the_timing_by_the_factor_brings_the_demand_to_the_limit() {
        let demand = wheel_demand(&Trajectory::CIRCLE, &GEOMETRY, 60.0, 1e-3);
        let limits = WheelLimits {
            max_speed_rad_s: 0.5 * demand.max_speed_rad_s,
            max_accel_rad_s2: 1e3,
        };
        assert_eq!(demand.time_factor(&limits), 2.0);
    }
}
