//! Chapter 4: backstepping with finite-time convergence at the dynamic level and an RBF
//! network (4.6–4.17).

use nalgebra::Vector2;

use super::backstepping::{cross_term, dynamic_net_input};
use super::{
    ControlInput, ControlOutput, KinematicLaw, Law, LawError, LawsConfig, Tracking, saturate,
    sig_pow, unit_vector,
};
use crate::model::RobotParams;
use crate::nets::Rbf;

/// RBF input spans: s [rad/s] and v/scale [-].
const NET_SPAN: [f64; 4] = [1.0, 1.0, 1.0, 1.0];

#[derive(Debug, Clone)]
pub struct Ch4 {
    nominal: RobotParams,
    config: LawsConfig,
    dt_s: f64,
    kinematic: KinematicLaw,
    net: Rbf<4>,
    /// Γ̂ of (4.7) [m/s].
    gamma_hat_m_s: f64,
    /// ϒ̂ of (4.16) [N·m].
    upsilon_hat_nm: f64,
}

impl Ch4 {
    pub fn new(config: &LawsConfig, nominal: &RobotParams, dt_s: f64) -> Result<Self, LawError> {
        let net = Rbf::new(&config.ch4.net, &NET_SPAN)
            .map_err(|source| LawError::Net { law: "ch4", source })?;
        Ok(Ch4 {
            nominal: *nominal,
            config: *config,
            dt_s,
            kinematic: KinematicLaw::new(&config.common, &config.backstepping),
            net,
            gamma_hat_m_s: config.ch4.gamma_init_m_s,
            upsilon_hat_nm: config.ch4.upsilon_init_nm,
        })
    }

    /// The adaptive robust gains (Γ̂ [m/s], ϒ̂ [N·m]).
    pub fn robust_gains(&self) -> (f64, f64) {
        (self.gamma_hat_m_s, self.upsilon_hat_nm)
    }
}

/// One Euler step of a monotone adaptive gain, frozen inside a dead zone and capped
/// (spec §6.4: under sampling chatter the pure law drifts upward without bound).
fn adapt(gain: f64, rate: f64, norm: f64, dead_zone: f64, max: f64, dt_s: f64) -> f64 {
    if norm > dead_zone {
        (gain + rate * norm * dt_s).min(max)
    } else {
        gain
    }
}

impl Law for Ch4 {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let c = &self.config.common;
        let bs = &self.config.backstepping;
        let g = &self.config.ch4;
        let tr = Tracking::new(&self.nominal, c.desired_distance_m, c.zeta1_min_m, input);
        let v = input.measurement.wheel_speed_rad_s;

        let vc = self.kinematic.command(&tr, self.gamma_hat_m_s); // (4.6), (4.7)
        let s = v - vc;
        let f_hat = self
            .net
            .forward(&dynamic_net_input(&s, &v, bs.velocity_scale_rad_s));
        let d_hat =
            unit_vector(&s, g.layer_rad_s) * (self.upsilon_hat_nm + g.net.e_mod * g.weight_bound); // (4.16)
        let torque = -Vector2::from(bs.k).component_mul(&sig_pow(&s, g.rho))
            - f_hat
            - d_hat
            - cross_term(&tr, bs.cross_term); // (4.12)

        self.net.update(s, self.dt_s);
        self.kinematic.advance(&tr.e_m, self.dt_s);
        let (e_norm, s_norm) = (tr.e_m.norm(), s.norm());
        self.gamma_hat_m_s = adapt(
            self.gamma_hat_m_s,
            g.gamma_rate,
            e_norm,
            g.e_dead_zone_m,
            g.gamma_max_m_s,
            self.dt_s,
        ); // (4.8)
        self.upsilon_hat_nm = adapt(
            self.upsilon_hat_nm,
            g.upsilon_rate,
            s_norm,
            g.s_dead_zone_rad_s,
            g.upsilon_max_nm,
            self.dt_s,
        ); // (4.17)

        ControlOutput {
            torque_nm: saturate(torque, c.torque_limit_nm),
            e_m: tr.e_m,
            s_rad_s: Some(s),
        }
    }

    fn reset(&mut self) {
        self.kinematic.reset();
        self.net.reset();
        self.gamma_hat_m_s = self.config.ch4.gamma_init_m_s;
        self.upsilon_hat_nm = self.config.ch4.upsilon_init_nm;
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.kinematic.visit_state(f);
        self.net.visit_state(f);
        f(&mut self.gamma_hat_m_s);
        f(&mut self.upsilon_hat_nm);
    }
}
