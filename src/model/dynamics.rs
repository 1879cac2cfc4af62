//! The wheel-space dynamics with slip (1.23), derived by Lagrange–d'Alembert with the slip
//! velocities (1.9–1.11) as prescribed motions (`shared/spec/derivations/derive.py`):
//!
//! M v̇ + N(v, γ̇, η̇) + Q γ̈ + G η̈ + τ_d = τ                                        (1.23)

use nalgebra::{Matrix2, Vector2};

use super::{RobotParams, Slip};

/// N(v, γ̇, η̇) of (1.23) [N·m]: B(v)v + B̄v + Cωη̇ plus the slip×yaw residual.
///
/// N = (m a r ω/(2b)) [r φ̇_L + γ̇_L, −(r φ̇_R + γ̇_R)]ᵀ − (m r/2) ω η̇ [1, 1]ᵀ, with ω the yaw rate
/// with slip. With zero slip it is the Fierro–Lewis term V̄ v, V̄ = (r²/2b) m a θ̇ [0 1; −1 0].
pub fn velocity_terms(p: &RobotParams, v: &Vector2<f64>, slip: &Slip) -> Vector2<f64> {
    let (m, a, r, b) = (p.mass_kg, p.com_offset_m, p.wheel_radius_m, p.half_track_m);
    let s = &slip.velocity_m_s;
    let omega = (r * (v[0] - v[1]) + s[0] - s[1]) / (2.0 * b);
    let yaw = m * a * r * omega / (2.0 * b);
    let lateral = m * r / 2.0 * omega * s[2];
    Vector2::new(
        yaw * (r * v[1] + s[1]) - lateral,
        -yaw * (r * v[0] + s[0]) - lateral,
    )
}

/// The dynamics of one robot with its constant matrices computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// The robot these are of.
    pub params: RobotParams,
    /// M [kg·m²].
    pub mass_matrix: Matrix2<f64>,
    /// M⁻¹ [1/(kg·m²)].
    pub mass_matrix_inv: Matrix2<f64>,
    /// Q [kg·m].
    pub slip_coupling: Matrix2<f64>,
    /// G [kg·m].
    pub lateral_coupling: Vector2<f64>,
}

impl Dynamics {
    /// Precomputes the matrices of (1.23); `params` must have been validated.
    pub fn new(params: RobotParams) -> Self {
        let mass_matrix = params.mass_matrix();
        let mass_matrix_inv = mass_matrix
            .try_inverse()
            .expect("M is positive definite for validated parameters");
        Dynamics {
            params,
            mass_matrix,
            mass_matrix_inv,
            slip_coupling: params.slip_coupling(),
            lateral_coupling: params.lateral_coupling(),
        }
    }

    /// The slip load Q γ̈ + G η̈ of (1.23) [N·m].
    pub fn slip_load(&self, slip: &Slip) -> Vector2<f64> {
        let a = &slip.acceleration_m_s2;
        self.slip_coupling * Vector2::new(a[0], a[1]) + self.lateral_coupling * a[2]
    }

    /// (1.23) solved for v̇ [rad/s²]: M⁻¹ (τ − N − Qγ̈ − Gη̈ − τ_d).
    pub fn wheel_acceleration(
        &self,
        v: &Vector2<f64>,
        slip: &Slip,
        torque_nm: &Vector2<f64>,
        disturbance_nm: &Vector2<f64>,
    ) -> Vector2<f64> {
        let rhs = torque_nm
            - velocity_terms(&self.params, v, slip)
            - self.slip_load(slip)
            - disturbance_nm;
        self.mass_matrix_inv * rhs
    }
}
