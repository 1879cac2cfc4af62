//! Chapter 3: robust adaptive backstepping with a Gaussian wavelet network (3.9–3.25),
//! network updates after Lin (2002).

use nalgebra::Vector2;

use super::backstepping::{DYNAMIC_NET_INPUTS, DynamicLevel, NET_SPAN, cross_term};
use super::{
    Adaptation, ControlInput, ControlOutput, KinematicLaw, Law, LawContext, LawError, LawsConfig,
    Learning, NOISE_ZONE, SAMPLED_GAIN_RATIO, Tracking, limit, sampled_layer, unit_vector,
};
use crate::nets::Gwn;

/// Chapter 3: robust adaptive backstepping with a Gaussian wavelet network; with
/// `anti_chattering` its robust term has a boundary layer (`ch3-bl`).
#[derive(Debug, Clone)]
pub struct Ch3 {
    ctx: LawContext,
    config: LawsConfig,
    /// δ_s of the robust term: 0 for plain ch. 3 (the pure unit vector of (3.25), which
    /// chatters), the anti-chattering layer for `ch3-bl`, at least its sampled floor.
    layer_rad_s: f64,
    kinematic: KinematicLaw,
    dynamic: DynamicLevel<Gwn<DYNAMIC_NET_INPUTS>>,
}

impl Ch3 {
    /// The law with the gains of `config` for the robot and period of `ctx`, with the
    /// boundary layer of `ch3-bl` if `anti_chattering`.
    pub fn new(
        config: &LawsConfig,
        ctx: &LawContext,
        anti_chattering: bool,
    ) -> Result<Self, LawError> {
        let net = Gwn::new(&config.ch3.net, &NET_SPAN)
            .map_err(|source| LawError::Net { law: "ch3", source })?;
        let g = &config.ch3;
        let layer_rad_s = if anti_chattering {
            sampled_layer(
                g.anti_chattering_layer_rad_s,
                g.upsilon_nm,
                ctx.dt_s,
                ctx.min_inertia_kg_m2(),
                SAMPLED_GAIN_RATIO,
            )
        } else {
            0.0
        };
        Ok(Ch3 {
            ctx: *ctx,
            config: *config,
            layer_rad_s,
            kinematic: KinematicLaw::new(&config.common, &config.backstepping, ctx),
            dynamic: DynamicLevel::new(ctx, &config.common, net),
        })
    }
}

impl Law for Ch3 {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let c = &self.config.common;
        let bs = &self.config.backstepping;
        let g = &self.config.ch3;
        let dt_s = self.ctx.dt_s;
        let tr = Tracking::new(&self.ctx.nominal, c, input);
        let v = input.measurement.wheel_speed_rad_s;

        let noise = input.noise.as_ref();
        let vc = self.kinematic.command(&tr, g.gamma_m_s, noise); // (3.9), (3.10)
        let net = self.dynamic.observe(&v, &vc, noise);
        let (s, f_hat) = (net.s_rad_s, net.f_hat_nm);
        // Plain ch3 keeps the pure unit vector; ch3-bl's layer also covers the noise in s.
        let layer = if self.layer_rad_s > 0.0 {
            self.layer_rad_s.max(NOISE_ZONE * net.s_noise_rad_s)
        } else {
            0.0
        };
        let d_hat = unit_vector(&s, layer) * g.upsilon_nm; // (3.25)
        let torque =
            -Vector2::from(bs.k).component_mul(&s) - f_hat - d_hat - cross_term(&tr, bs.cross_term); // (3.14)
        let limited = limit(torque, self.ctx.torque_limit_nm);
        let learned = self.dynamic.learn(&net, limited.saturated, dt_s);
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
    }

    fn resume(&mut self) {
        self.dynamic.resume();
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.kinematic.visit_state(f);
        self.dynamic.visit_state(f);
    }

    fn adaptation(&self) -> Adaptation {
        Adaptation {
            at_bound: self.dynamic.net.dilations_at_floor(),
            weight_norm: Some(self.dynamic.net.weight_norm()),
            ..Adaptation::default()
        }
    }
}
