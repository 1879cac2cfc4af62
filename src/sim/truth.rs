//! What each law's network stands for, computed from the true plant and the true slip after a
//! run (spec §3.5): f_true is what f̂ would have had to be for the law's nominal closed loop to
//! hold exactly with τ_d = 0.
//!
//! - ch3, ch3-bl, ch4 (τ = −Ks − f̂ − d̂): M ṡ = τ + f − τ_d with
//!   f = −(B(v)v + d + M v̇_c), the true M, B and slip loads d = Qγ̈ + Cωη̇ + Gη̈ + B̄v, and v̇_c
//!   the rate of the law's own command over the period, (v_c,k+1 − v_c,k)/dt, v_c = v − s.
//! - baseline (τ = K4 e_c + f̂ + …, e_c = v_c − v): M ė_c = f − τ + τ_d, so f = +(B(v)v + d +
//!   M v̇_c): the opposite sign.
//! - ch2 (τ = M̂[κ − h⁻¹(Kφ + f̂)]): φ̇ = −Kφ + (f − f̂) − hM⁻¹τ_d along the run, so
//!   f = φ̇ + Kφ + f̂ + hM⁻¹τ_d with φ̇ = (φ_k+1 − φ_k)/dt and the true M and τ_d: whatever the
//!   law's κ leaves uncancelled (slip, the model error in M̂) is in it.
//!
//! Beside it, `f_disturbance`: τ_d as it enters the same error equation (−τ_d for ch3/ch4, +τ_d
//! for the baseline, −hM⁻¹τ_d for ch2). The error a network is tuned by is driven by
//! f_true + f_disturbance, so a network that learns fast and has no robust term to leave τ_d
//! to (ch2) learns that sum; its nrmse against f_true alone cannot fall below the disturbance's
//! share (docs/figures.md, "What the networks learn").

use nalgebra::Vector2;

use crate::config::Scenario;
use crate::laws::{LawKind, LawsConfig};
use crate::model::{h_matrix, velocity_terms, zeta};
use crate::record::Sample;

/// Fills `f_true` and `f_disturbance` of every sample but the last (which has no next period).
pub(super) fn network_truth(
    scenario: &Scenario,
    law: LawKind,
    gains: &LawsConfig,
    samples: &mut [Sample],
) {
    let plant = scenario.plant();
    let dt_s = scenario.control_period_s;
    for k in 0..samples.len().saturating_sub(1) {
        let (now, next) = (samples[k], samples[k + 1]);
        let t = now.t_s;
        let dynamics = plant.dynamics_at(t);
        let slip = plant.slip_at(t);
        let tau_d = plant.disturbance_at(t);
        let (f, f_disturbance) = match law {
            LawKind::Ch2 => {
                let phi_rate = (next.learning_error - now.learning_error) / dt_s;
                let k_phi = Vector2::from(gains.ch2.k_per_s).component_mul(&now.learning_error);
                let h = h_matrix(&scenario.robot, &zeta(&now.pose, &now.target_m));
                let tau_d_term = h * (dynamics.mass_matrix_inv * tau_d);
                (phi_rate + k_phi + now.f_hat + tau_d_term, -tau_d_term)
            }
            LawKind::Baseline | LawKind::Ch3 | LawKind::Ch3Bl | LawKind::Ch4 => {
                let vc = |s: &Sample| s.wheel_speed_rad_s - s.s_rad_s;
                let vc_rate = (vc(&next) - vc(&now)) / dt_s;
                let loads = velocity_terms(&dynamics.params, &now.wheel_speed_rad_s, &slip)
                    + dynamics.slip_load(&slip);
                let f = -(loads + dynamics.mass_matrix * vc_rate);
                if law == LawKind::Baseline {
                    (-f, tau_d)
                } else {
                    (f, -tau_d)
                }
            }
        };
        samples[k].f_true = f;
        samples[k].f_disturbance = f_disturbance;
    }
}
