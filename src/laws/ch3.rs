//! Chapter 3: robust adaptive backstepping with a Gaussian wavelet network (3.9–3.25),
//! network updates after Lin (2002).

use nalgebra::Vector2;

use super::backstepping::{cross_term, dynamic_net_input};
use super::{
    ControlInput, ControlOutput, KinematicLaw, Law, LawError, LawsConfig, Tracking, saturate,
    unit_vector,
};
use crate::model::RobotParams;
use crate::nets::Gwn;

/// GWN input spans: s [rad/s] and v/scale [-].
const NET_SPAN: [f64; 4] = [1.0, 1.0, 1.0, 1.0];

#[derive(Debug, Clone)]
pub struct Ch3 {
    nominal: RobotParams,
    config: LawsConfig,
    dt_s: f64,
    /// δ_s of the robust term: 0 for plain ch. 3, the anti-chattering layer for `ch3-bl`.
    layer_rad_s: f64,
    kinematic: KinematicLaw,
    net: Gwn<4>,
}

impl Ch3 {
    pub fn new(
        config: &LawsConfig,
        nominal: &RobotParams,
        dt_s: f64,
        anti_chattering: bool,
    ) -> Result<Self, LawError> {
        let net = Gwn::new(&config.ch3.net, &NET_SPAN)
            .map_err(|source| LawError::Net { law: "ch3", source })?;
        Ok(Ch3 {
            nominal: *nominal,
            config: *config,
            dt_s,
            layer_rad_s: if anti_chattering {
                config.ch3.anti_chattering_layer_rad_s
            } else {
                0.0
            },
            kinematic: KinematicLaw::new(&config.common, &config.backstepping),
            net,
        })
    }
}

impl Law for Ch3 {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let c = &self.config.common;
        let bs = &self.config.backstepping;
        let g = &self.config.ch3;
        let tr = Tracking::new(&self.nominal, c.desired_distance_m, c.zeta1_min_m, input);
        let v = input.measurement.wheel_speed_rad_s;

        let vc = self.kinematic.command(&tr, g.gamma_m_s); // (3.9), (3.10)
        let s = v - vc; // (3.13)
        let f_hat = self
            .net
            .forward(&dynamic_net_input(&s, &v, bs.velocity_scale_rad_s));
        let d_hat = unit_vector(&s, self.layer_rad_s) * g.upsilon_nm; // (3.25)
        let torque =
            -Vector2::from(bs.k).component_mul(&s) - f_hat - d_hat - cross_term(&tr, bs.cross_term); // (3.14)
        self.net.update(s, self.dt_s);
        self.kinematic.advance(&tr.e_m, self.dt_s);

        ControlOutput {
            torque_nm: saturate(torque, c.torque_limit_nm),
            e_m: tr.e_m,
            s_rad_s: Some(s),
        }
    }

    fn reset(&mut self) {
        self.kinematic.reset();
        self.net.reset();
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.kinematic.visit_state(f);
        self.net.visit_state(f);
    }
}
