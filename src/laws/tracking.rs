//! What every law computes first from the measurement: the target in the body frame ζ (2.6),
//! the error e = ζ − ζ_d (2.9), and h, h⁻¹ (2.7) at the current ζ.

use nalgebra::{Matrix2, Vector2};

use super::{CommonGains, ControlInput};
use crate::model::{Pose, RobotParams, chi, h_inverse, h_matrix, rotate_to_body, zeta};

/// e = ζ − [C, 0]ᵀ (2.9) of a robot at `pose` with the target at `target_pos_m` \[m\]: what the
/// laws compute from what they measure, and the simulator from the true pose.
pub fn tracking_error(
    common: &CommonGains,
    pose: &Pose,
    target_pos_m: &Vector2<f64>,
) -> Vector2<f64> {
    zeta(pose, target_pos_m) - Vector2::new(common.desired_distance_m, 0.0)
}

/// The geometry of the tracking task at one control instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tracking {
    /// ζ \[m\] (2.6).
    pub zeta_m: Vector2<f64>,
    /// e = ζ − [C, 0]ᵀ \[m\] (2.9).
    pub e_m: Vector2<f64>,
    /// R(θ)ᵀ ṗ_D: the target's velocity in the body frame [m/s].
    pub target_vel_body_m_s: Vector2<f64>,
    /// h(ζ) [m/rad] (2.7).
    pub h: Matrix2<f64>,
    /// h⁻¹(ζ), guarded near ζ1 = 0 [rad/m] (2.7).
    pub h_inv: Matrix2<f64>,
    /// χ̂ (2.7) of the slip estimate the law was handed ([`ControlInput::slip_m_s`]), zero
    /// when it was not (the dissertation's laws, which assume nothing of slip) [m/s].
    pub slip_chi_m_s: Vector2<f64>,
}

impl Tracking {
    /// `nominal` holds the wheel radius and track the law assumes; `common` C and the guard.
    pub(crate) fn new(nominal: &RobotParams, common: &CommonGains, input: &ControlInput) -> Self {
        let (desired_distance_m, zeta1_min_m) = (common.desired_distance_m, common.zeta1_min_m);
        let pose = &input.measurement.pose;
        let zeta_m = zeta(pose, &input.target.pos_m);
        Tracking {
            zeta_m,
            e_m: zeta_m - Vector2::new(desired_distance_m, 0.0),
            target_vel_body_m_s: rotate_to_body(pose.theta_rad, &input.target.vel_m_s),
            h: h_matrix(nominal, &zeta_m),
            h_inv: h_inverse(nominal, &zeta_m, zeta1_min_m),
            slip_chi_m_s: input
                .slip_m_s
                .map_or(Vector2::zeros(), |slip| chi(nominal, &zeta_m, &slip)),
        }
    }
}
