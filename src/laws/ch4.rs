//! Chapter 4: backstepping with finite-time convergence at the dynamic level and an RBF
//! network (4.6–4.17).

use nalgebra::Vector2;

use super::backstepping::{DYNAMIC_NET_INPUTS, DynamicLevel, NET_SPAN, cross_term};
use super::{
    Adaptation, ControlInput, ControlOutput, KINEMATIC_GAIN_RATIO, KinematicLaw, Law, LawContext,
    LawError, LawsConfig, Learning, NOISE_ZONE, SAMPLED_GAIN_RATIO, Tracking,
    implicit_sig_pow_layered, limit, sampled_layer, unit_vector,
};
use crate::nets::Rbf;

/// Chapter 4: finite-time backstepping at the dynamic level with an RBF network and the
/// adaptive bounds Γ̂ (4.7) and ϒ̂ (4.16).
#[derive(Debug, Clone)]
pub struct Ch4 {
    ctx: LawContext,
    config: LawsConfig,
    kinematic: KinematicLaw,
    dynamic: DynamicLevel<Rbf<DYNAMIC_NET_INPUTS>>,
    /// λ_min(M̂) [kg·m²], the plant gain the sampled layer and dead zone of ϒ̂ use.
    inertia_kg_m2: f64,
    /// c = K dt / λ_min(M̂) of the implicit sig^ρ, per wheel.
    implicit_c: Vector2<f64>,
    /// Γ̂ of (4.7) [m/s].
    gamma_hat_m_s: f64,
    /// ϒ̂ of (4.16) [N·m].
    upsilon_hat_nm: f64,
}

impl Ch4 {
    /// The law with the gains of `config` for the robot and period of `ctx`.
    pub fn new(config: &LawsConfig, ctx: &LawContext) -> Result<Self, LawError> {
        let net = Rbf::new(&config.ch4.net, &NET_SPAN)
            .map_err(|source| LawError::Net { law: "ch4", source })?;
        let inertia_kg_m2 = ctx.min_inertia_kg_m2();
        let implicit_c = Vector2::from(config.backstepping.k) * (ctx.dt_s / inertia_kg_m2);
        Ok(Ch4 {
            ctx: *ctx,
            config: *config,
            kinematic: KinematicLaw::new(&config.common, &config.backstepping, ctx),
            dynamic: DynamicLevel::new(ctx, &config.common, net),
            inertia_kg_m2,
            implicit_c,
            gamma_hat_m_s: config.ch4.gamma_init_m_s,
            upsilon_hat_nm: config.ch4.upsilon_init_nm,
        })
    }
}

/// One Euler step of the adaptive gains (4.8), (4.17), Γ̂̇ = H‖e‖ and ϒ̂̇ = Ψ‖s‖, with a dead
/// zone (Peterson & Narendra, "Bounded error adaptive control", IEEE TAC 27(6), 1982; Ioannou
/// & Sun, *Robust Adaptive Control*, 1996, §8.5.4) whose width is the residual the sampled loop
/// leaves at that gain, G·dt/J ([`sampled_layer`] with no configured layer): below it the
/// error is set by the sampling, not by the gain, and the monotone law of the continuous-time
/// design would only drift upward (spec §6.4). So a gain grows until its term covers what it
/// has to (‖χ‖ for Γ̂, the uncompensated torque for ϒ̂) and then stays.
fn adapt(gain: f64, rate: f64, norm: f64, dead_zone: f64, dt_s: f64) -> f64 {
    if norm > dead_zone {
        gain + rate * norm * dt_s
    } else {
        gain
    }
}

impl Law for Ch4 {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let c = &self.config.common;
        let bs = &self.config.backstepping;
        let g = &self.config.ch4;
        let dt_s = self.ctx.dt_s;
        let tr = Tracking::new(&self.ctx.nominal, c, input);
        let v = input.measurement.wheel_speed_rad_s;

        let noise = input.noise.as_ref();
        let vc = self.kinematic.command(&tr, self.gamma_hat_m_s, noise); // (4.6), (4.7)
        let net = self.dynamic.observe(&v, &vc, noise);
        let (s, f_hat) = (net.s_rad_s, net.f_hat_nm);
        let robust_nm = self.upsilon_hat_nm + g.net.e_mod * g.weight_bound;
        // The residual the sampled loop leaves at gain ϒ̂, or the noise in s where that is
        // larger: the layer's floor and ϒ̂'s dead zone (below it, ‖s‖ is not the gain's doing).
        let s_zone = sampled_layer(0.0, robust_nm, dt_s, self.inertia_kg_m2, SAMPLED_GAIN_RATIO)
            .max(NOISE_ZONE * net.s_noise_rad_s);
        let s_layer = g.layer_rad_s.max(s_zone);
        let d_hat = unit_vector(&s, s_layer) * robust_nm; // (4.16)
        // With a noisy s, sig^ρ is linear inside NOISE_ZONE standard deviations of the noise.
        let sig_layer = NOISE_ZONE * net.s_noise_rad_s;
        let sig = implicit_sig_pow_layered(&s, g.rho, &self.implicit_c, sig_layer);
        let torque = -Vector2::from(bs.k).component_mul(&sig)
            - f_hat
            - d_hat
            - cross_term(&tr, bs.cross_term); // (4.12)
        let limited = limit(torque, self.ctx.torque_limit_nm);

        let learned = self.dynamic.learn(&net, limited.saturated, dt_s);
        if !limited.saturated {
            let e_noise = noise.map_or(0.0, |n| n.tracking_error_m);
            let e_zone = sampled_layer(0.0, self.gamma_hat_m_s, dt_s, 1.0, KINEMATIC_GAIN_RATIO)
                .max(NOISE_ZONE * e_noise);
            self.gamma_hat_m_s = adapt(
                self.gamma_hat_m_s,
                g.gamma_rate,
                tr.e_m.norm(),
                e_zone,
                dt_s,
            ); // (4.8)
            self.upsilon_hat_nm =
                adapt(self.upsilon_hat_nm, g.upsilon_rate, s.norm(), s_zone, dt_s); // (4.17)
        }
        self.kinematic.advance(&tr.e_m, limited.saturated);

        ControlOutput {
            torque_nm: limited.torque_nm,
            demand_nm: torque,
            e_m: tr.e_m,
            s_rad_s: Some(s),
            saturated: limited.saturated,
            learning: Some(Learning {
                f_hat,
                error: s,
                learned,
            }),
        }
    }

    fn reset(&mut self) {
        self.kinematic.reset();
        self.dynamic.reset();
        self.gamma_hat_m_s = self.config.ch4.gamma_init_m_s;
        self.upsilon_hat_nm = self.config.ch4.upsilon_init_nm;
    }

    fn resume(&mut self) {
        self.dynamic.resume();
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.kinematic.visit_state(f);
        self.dynamic.visit_state(f);
        f(&mut self.gamma_hat_m_s);
        f(&mut self.upsilon_hat_nm);
    }

    fn adaptation(&self) -> Adaptation {
        Adaptation {
            gamma_hat_m_s: Some(self.gamma_hat_m_s),
            upsilon_hat_nm: Some(self.upsilon_hat_nm),
            at_bound: false,
            weight_norm: Some(self.dynamic.net.weight_norm()),
        }
    }
}
