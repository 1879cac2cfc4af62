//! The kinematic level shared by the backstepping laws of chapters 3 and 4.

use nalgebra::Vector2;

use super::{BacksteppingGains, CommonGains, Tracking, unit_vector};

/// (3.9), (4.6): the wheel-speed command that would drive e to zero,
///
/// v_c = h⁻¹ ( −Λe − Λ_I ∫₀ᵗ e dι + ζ̇_d − R(θ)ᵀ ṗ_D − Γ e/(‖e‖ + δ_e) ),   ζ̇_d = 0.
///
/// δ_e > 0 is needed in a sampled loop: with a pure unit vector, v_c jumps by about 2Γ‖h⁻¹‖
/// each time e changes sign, and the dynamic level would have to follow that in one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicLaw {
    lambda_per_s: Vector2<f64>,
    lambda_i_per_s2: Vector2<f64>,
    layer_m: f64,
    /// ∫₀ᵗ e dι [m·s].
    integral_e_m_s: Vector2<f64>,
}

impl KinematicLaw {
    pub fn new(common: &CommonGains, gains: &BacksteppingGains) -> Self {
        KinematicLaw {
            lambda_per_s: Vector2::from(common.lambda_per_s),
            lambda_i_per_s2: Vector2::from(gains.lambda_i_per_s2),
            layer_m: gains.kinematic_layer_m,
            integral_e_m_s: Vector2::zeros(),
        }
    }

    /// v_c [rad/s] for the robust gain Γ [m/s] (fixed in (3.10), adaptive in (4.7)).
    pub fn command(&self, tr: &Tracking, gamma_m_s: f64) -> Vector2<f64> {
        let robust = unit_vector(&tr.e_m, self.layer_m) * gamma_m_s; // (3.10), (4.7)
        let desired = -self.lambda_per_s.component_mul(&tr.e_m)
            - self.lambda_i_per_s2.component_mul(&self.integral_e_m_s)
            - tr.target_vel_body_m_s
            - robust;
        tr.h_inv * desired
    }

    /// Integrates e over one period (explicit Euler, after the command was formed).
    pub fn advance(&mut self, e_m: &Vector2<f64>, dt_s: f64) {
        self.integral_e_m_s += e_m * dt_s;
    }

    pub fn reset(&mut self) {
        self.integral_e_m_s = Vector2::zeros();
    }

    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.integral_e_m_s.iter_mut().for_each(f);
    }
}

/// hᵀe, the term strict backstepping subtracts from τ to cancel eᵀh s in V̇ (spec §3.2); zero
/// when the switch is off, as the summary shows the laws.
pub(super) fn cross_term(tr: &Tracking, enabled: bool) -> Vector2<f64> {
    if enabled {
        tr.h.transpose() * tr.e_m
    } else {
        Vector2::zeros()
    }
}

/// The network input of the dynamic level: [s1, s2, φ̇_R/scale, φ̇_L/scale].
pub(super) fn dynamic_net_input(
    s_rad_s: &Vector2<f64>,
    v_rad_s: &Vector2<f64>,
    velocity_scale_rad_s: f64,
) -> [f64; 4] {
    [
        s_rad_s[0],
        s_rad_s[1],
        v_rad_s[0] / velocity_scale_rad_s,
        v_rad_s[1] / velocity_scale_rad_s,
    ]
}
