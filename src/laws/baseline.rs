//! The baseline \[8\]: Fierro & Lewis (IEEE TNN 9(4), 1998), a three-layer NN backstepping
//! controller that assumes pure rolling (spec §3.4).
//!
//! Adapted to the target-point task as the spec suggests: the same ζ-error mapping as the
//! other laws, with χ = Ψ2 = 0 assumed, so the kinematic command is the no-slip inversion
//! v_c = h⁻¹(−Λe − R(θ)ᵀṗ_D). Under slip this leaves a bias of about χ/Λ in e.

use nalgebra::Vector2;

use super::{
    Adaptation, CommandFilter, ControlInput, ControlOutput, Law, LawContext, LawError, LawsConfig,
    Learning, Tracking, in_net_domain, limit,
};
use crate::nets::Mlp;

/// The Fierro–Lewis baseline \[8\]: a backstepping kinematic law and a three-layer network
/// at the dynamic level, without slip compensation (spec §3.4).
#[derive(Debug, Clone)]
pub struct Baseline {
    ctx: LawContext,
    config: LawsConfig,
    /// Wheel speed and acceleration of the scenario's peak motion: the network's input scale.
    speed_scale_rad_s: f64,
    acceleration_scale_rad_s2: f64,
    net: Mlp,
    vc_rate: CommandFilter,
}

impl Baseline {
    /// The law with the gains of `config` for the robot and period of `ctx`.
    pub fn new(config: &LawsConfig, ctx: &LawContext) -> Result<Self, LawError> {
        let net = Mlp::new(6, &config.baseline.net).map_err(|source| LawError::Net {
            law: "baseline",
            source,
        })?;
        Ok(Baseline {
            ctx: *ctx,
            config: *config,
            speed_scale_rad_s: ctx.motion.wheel_speed_rad_s(&ctx.nominal),
            acceleration_scale_rad_s2: ctx.motion.wheel_acceleration_rad_s2(&ctx.nominal),
            net,
            vc_rate: CommandFilter::for_period(ctx.dt_s),
        })
    }
}

impl Law for Baseline {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let c = &self.config.common;
        let g = &self.config.baseline;
        let dt_s = self.ctx.dt_s;
        let tr = Tracking::new(&self.ctx.nominal, c, input);
        let lambda = Vector2::from(c.lambda_per_s);
        let v = input.measurement.wheel_speed_rad_s;

        let vc =
            tr.h_inv * (-lambda.component_mul(&tr.e_m) - tr.target_vel_body_m_s - tr.slip_chi_m_s);
        // The first rate (after a start or a gap) is not a measured one: no learning on it.
        let measured = self.vc_rate.primed();
        let vc_dot = self.vc_rate.step(&vc).rate; // v̇_c from the command filter
        let e_c = vc - v; // velocity error of [8]

        let (vs, acs) = (self.speed_scale_rad_s, self.acceleration_scale_rad_s2);
        let x = [
            v[0] / vs,
            v[1] / vs,
            vc[0] / vs,
            vc[1] / vs,
            vc_dot[0] / acs,
            vc_dot[1] / acs,
        ];
        let f_hat = self.net.forward(&x);
        // τ = K4 e_c + Ŵᵀσ(V̂ᵀx) − γ,  γ = −K_Z(‖Ẑ‖_F + Z_M) e_c
        let robust = e_c * (g.robust_kz * (self.net.weight_norm() + g.weight_bound));
        let torque = Vector2::from(g.k_nm_s_per_rad).component_mul(&e_c) + f_hat + robust;
        let limited = limit(torque, self.ctx.torque_limit_nm);
        let learned = !limited.saturated && measured && in_net_domain(&x);
        if learned {
            self.net.update(e_c, dt_s); // (2.24–2.25) with φ → e_c
        }

        ControlOutput {
            torque_nm: limited.torque_nm,
            demand_nm: torque,
            e_m: tr.e_m,
            s_rad_s: Some(-e_c),
            saturated: limited.saturated,
            learning: Some(Learning {
                f_hat,
                error: e_c,
                learned,
            }),
        }
    }

    fn reset(&mut self) {
        self.net.reset();
        self.vc_rate.reset();
    }

    fn resume(&mut self) {
        self.vc_rate.reset();
    }

    fn adaptation(&self) -> Adaptation {
        Adaptation {
            weight_norm: Some(self.net.weight_norm()),
            ..Adaptation::default()
        }
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.net.visit_state(f);
        self.vc_rate.visit_state(f);
    }
}
