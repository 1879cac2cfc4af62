//! Kinematics with slip (1.6–1.8) and the target point in the body frame (2.6–2.8).
//!
//! v = [φ̇_R, φ̇_L]ᵀ (wheel speeds, rad/s) is the velocity state throughout.

use nalgebra::{Matrix2, Vector2, Vector3};

use super::{Pose, RobotParams};

/// Body velocities of M with slip: forward speed Ω (1.6), lateral slip speed η̇ and yaw rate
/// ω = μ + ϑ (1.7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyTwist {
    /// Ω: the speed of M along the robot's axis [m/s].
    pub forward_m_s: f64,
    /// η̇: the lateral slip speed [m/s].
    pub lateral_m_s: f64,
    /// ω: the yaw rate [rad/s].
    pub yaw_rate_rad_s: f64,
}

/// (1.6), (1.7): the twist of M from wheel speeds `v` [rad/s] and slip velocities [m/s].
pub fn body_twist(
    p: &RobotParams,
    v: &Vector2<f64>,
    slip_velocity_m_s: &Vector3<f64>,
) -> BodyTwist {
    let (r, b) = (p.wheel_radius_m, p.half_track_m);
    let (g_r, g_l, eta) = (
        slip_velocity_m_s[0],
        slip_velocity_m_s[1],
        slip_velocity_m_s[2],
    );
    BodyTwist {
        forward_m_s: r * (v[0] + v[1]) / 2.0 + (g_r + g_l) / 2.0,
        lateral_m_s: eta,
        yaw_rate_rad_s: (r * (v[0] - v[1]) + g_r - g_l) / (2.0 * b),
    }
}

/// (1.8): [ẋ_M, ẏ_M, θ̇] = [Ω cosθ − η̇ sinθ, Ω sinθ + η̇ cosθ, ω].
pub fn pose_rate(theta_rad: f64, twist: &BodyTwist) -> Vector3<f64> {
    let (s, c) = theta_rad.sin_cos();
    Vector3::new(
        twist.forward_m_s * c - twist.lateral_m_s * s,
        twist.forward_m_s * s + twist.lateral_m_s * c,
        twist.yaw_rate_rad_s,
    )
}

/// R(θ)ᵀ w: a world-frame vector in the body frame.
pub fn rotate_to_body(theta_rad: f64, w: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = theta_rad.sin_cos();
    Vector2::new(c * w[0] + s * w[1], -s * w[0] + c * w[1])
}

/// (dR(θ)ᵀ/dθ) w = [−w_x sinθ + w_y cosθ, −w_x cosθ − w_y sinθ]: how R(θ)ᵀw turns with θ.
pub fn yaw_rotation_rate(theta_rad: f64, w: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = theta_rad.sin_cos();
    Vector2::new(-s * w[0] + c * w[1], -c * w[0] - s * w[1])
}

/// (2.6): ζ = R(θ)ᵀ (p_D − p_M), the target D seen from M in the body frame \[m\].
pub fn zeta(pose: &Pose, target_pos_m: &Vector2<f64>) -> Vector2<f64> {
    let d = Vector2::new(target_pos_m[0] - pose.x_m, target_pos_m[1] - pose.y_m);
    rotate_to_body(pose.theta_rad, &d)
}

/// (2.7): h(ζ), the map from wheel speeds to ζ̇ [m/rad]; det h = −r²ζ1/(2b).
pub fn h_matrix(p: &RobotParams, zeta: &Vector2<f64>) -> Matrix2<f64> {
    let (r, b) = (p.wheel_radius_m, p.half_track_m);
    Matrix2::new(
        r / 2.0 * (zeta[1] / b - 1.0),
        -r / 2.0 * (zeta[1] / b + 1.0),
        -r * zeta[0] / (2.0 * b),
        r * zeta[0] / (2.0 * b),
    )
}

/// (2.7): h⁻¹(ζ) [rad/m], guarded against the singularity at ζ1 = 0 (Remark 2.2).
///
/// Rule: 1/ζ1 is used as is for |ζ1| ≥ `zeta1_min_m` and replaced by ζ1/ζ1_min² inside: a
/// continuous, odd guard, bounded by 1/ζ1_min and 0 at ζ1 = 0. With the target beside the axle
/// the robot has no authority over ζ2 (h is singular), and the guarded inverse stops asking for
/// it instead of flipping sign: a guard that jumps from +1/ζ1_min to −1/ζ1_min as ζ1 crosses 0
/// made v_c, and the torques, jump by thousands.
pub fn h_inverse(p: &RobotParams, zeta: &Vector2<f64>, zeta1_min_m: f64) -> Matrix2<f64> {
    let (r, b) = (p.wheel_radius_m, p.half_track_m);
    let inv_z1 = if zeta[0].abs() >= zeta1_min_m {
        1.0 / zeta[0]
    } else {
        zeta[0] / (zeta1_min_m * zeta1_min_m)
    };
    Matrix2::new(
        -1.0 / r,
        -(b + zeta[1]) * inv_z1 / r,
        -1.0 / r,
        (b - zeta[1]) * inv_z1 / r,
    )
}

/// (2.7): χ = −[(γ̇_R + γ̇_L)/2, η̇]ᵀ + ϑ[ζ2, −ζ1]ᵀ, the slip part of ζ̇ [m/s], ϑ = (γ̇_R − γ̇_L)/(2b).
pub fn chi(p: &RobotParams, zeta: &Vector2<f64>, slip_velocity_m_s: &Vector3<f64>) -> Vector2<f64> {
    let s = slip_velocity_m_s;
    let vartheta = (s[0] - s[1]) / (2.0 * p.half_track_m);
    Vector2::new(
        -(s[0] + s[1]) / 2.0 + vartheta * zeta[1],
        -s[2] - vartheta * zeta[0],
    )
}

/// (2.7): ζ̇ = h v + R(θ)ᵀ ṗ_D + χ [m/s], the true rate (the plant's view, slip included).
pub fn zeta_rate(
    p: &RobotParams,
    pose: &Pose,
    zeta: &Vector2<f64>,
    v: &Vector2<f64>,
    target_vel_m_s: &Vector2<f64>,
    slip_velocity_m_s: &Vector3<f64>,
) -> Vector2<f64> {
    h_matrix(p, zeta) * v
        + rotate_to_body(pose.theta_rad, target_vel_m_s)
        + chi(p, zeta, slip_velocity_m_s)
}

/// ζ̇ from the motion of M [m/s]: the derivative of (2.6),
/// ζ̇ = θ̇ (dR(θ)ᵀ/dθ)(p_D − p_M) + R(θ)ᵀ(ṗ_D − ṗ_M),
/// with `velocity_m_s` = ṗ_M and `yaw_rate_rad_s` = θ̇ as an estimator measures them (slip
/// included): equal to (2.7)'s h v + R(θ)ᵀṗ_D + χ, without knowing χ.
pub fn zeta_rate_of_motion(
    pose: &Pose,
    target_pos_m: &Vector2<f64>,
    target_vel_m_s: &Vector2<f64>,
    velocity_m_s: &Vector2<f64>,
    yaw_rate_rad_s: f64,
) -> Vector2<f64> {
    let d = Vector2::new(target_pos_m[0] - pose.x_m, target_pos_m[1] - pose.y_m);
    yaw_rotation_rate(pose.theta_rad, &d) * yaw_rate_rad_s
        + rotate_to_body(pose.theta_rad, &(target_vel_m_s - velocity_m_s))
}

/// ḣ = (r/(2b)) [ζ̇2 −ζ̇2; −ζ̇1 ζ̇1] (2.8) [m/(rad·s)].
pub fn h_rate(p: &RobotParams, zeta_rate: &Vector2<f64>) -> Matrix2<f64> {
    let k = p.wheel_radius_m / (2.0 * p.half_track_m);
    Matrix2::new(
        k * zeta_rate[1],
        -k * zeta_rate[1],
        -k * zeta_rate[0],
        k * zeta_rate[0],
    )
}

/// (2.8): Ψ1, the known part of ζ̈ = h v̇ + Ψ1 + Ψ2 [m/s²], built from what a controller measures:
/// ζ̇, the wheel speeds v, the no-slip yaw rate μ = r(φ̇_R − φ̇_L)/(2b) and the target's motion.
pub fn psi1(
    p: &RobotParams,
    theta_rad: f64,
    zeta_rate: &Vector2<f64>,
    v: &Vector2<f64>,
    target_vel_m_s: &Vector2<f64>,
    target_acc_m_s2: &Vector2<f64>,
) -> Vector2<f64> {
    let mu = p.wheel_radius_m * (v[0] - v[1]) / (2.0 * p.half_track_m);
    h_rate(p, zeta_rate) * v
        + rotate_to_body(theta_rad, target_acc_m_s2)
        + mu * yaw_rotation_rate(theta_rad, target_vel_m_s)
}

/// (2.8): Ψ2 = χ̇ + ϑ (dRᵀ/dθ) ṗ_D, the slip part of ζ̈ [m/s²]; unknown to every law, used by
/// tests and diagnostics only.
pub fn psi2(
    p: &RobotParams,
    theta_rad: f64,
    zeta: &Vector2<f64>,
    zeta_rate: &Vector2<f64>,
    target_vel_m_s: &Vector2<f64>,
    slip_velocity_m_s: &Vector3<f64>,
    slip_acceleration_m_s2: &Vector3<f64>,
) -> Vector2<f64> {
    let two_b = 2.0 * p.half_track_m;
    let (s, a) = (slip_velocity_m_s, slip_acceleration_m_s2);
    let vartheta = (s[0] - s[1]) / two_b;
    let vartheta_rate = (a[0] - a[1]) / two_b;
    let chi_rate = Vector2::new(
        -(a[0] + a[1]) / 2.0 + vartheta_rate * zeta[1] + vartheta * zeta_rate[1],
        -a[2] - vartheta_rate * zeta[0] - vartheta * zeta_rate[0],
    );
    chi_rate + vartheta * yaw_rotation_rate(theta_rad, target_vel_m_s)
}
