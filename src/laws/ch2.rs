//! Chapter 2: adaptive computed-torque control with a three-layer neural network (2.10–2.25),
//! after Lewis, Yesildirek & Liu (1996).

use nalgebra::{Matrix2, Vector2};

use super::{
    ControlInput, ControlOutput, Differentiator, Law, LawError, LawsConfig, Tracking, saturate,
};
use crate::model::{RobotParams, psi1, rotate_to_body};
use crate::nets::Mlp;

/// Inputs of the network: e, ė, ζ, v/scale, R(θ)ᵀṗ_D, R(θ)ᵀp̈_D (the quantities f depends on).
const NET_INPUTS: usize = 12;

/// ζ̇ is not computable from the wheel speeds under slip (it holds χ), so the law measures it:
/// the backward difference of ζ from localization, seeded on the first sample by the no-slip
/// model hv + R(θ)ᵀṗ_D (spec §6.2).
#[derive(Debug, Clone)]
pub struct Ch2 {
    nominal: RobotParams,
    config: LawsConfig,
    dt_s: f64,
    /// M̂: the nominal mass matrix (2.19) [kg·m²].
    mass_matrix: Matrix2<f64>,
    net: Mlp,
    zeta_rate: Differentiator,
}

impl Ch2 {
    pub fn new(config: &LawsConfig, nominal: &RobotParams, dt_s: f64) -> Result<Self, LawError> {
        let net = Mlp::new(NET_INPUTS, &config.ch2.net)
            .map_err(|source| LawError::Net { law: "ch2", source })?;
        Ok(Ch2 {
            nominal: *nominal,
            config: *config,
            dt_s,
            mass_matrix: nominal.mass_matrix(),
            net,
            zeta_rate: Differentiator::default(),
        })
    }
}

impl Law for Ch2 {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let c = &self.config.common;
        let g = &self.config.ch2;
        let tr = Tracking::new(&self.nominal, c.desired_distance_m, c.zeta1_min_m, input);
        let m = &input.measurement;
        let v = m.wheel_speed_rad_s;
        let lambda = Vector2::from(c.lambda_per_s);

        let no_slip_rate = tr.h * v + tr.target_vel_body_m_s;
        let e_dot = self.zeta_rate.rate(tr.zeta_m, self.dt_s, no_slip_rate); // ė = ζ̇
        let phi = e_dot + lambda.component_mul(&tr.e_m); // (2.10)
        let psi1 = psi1(
            &self.nominal,
            m.pose.theta_rad,
            &e_dot,
            &v,
            &input.target.vel_m_s,
            &input.target.acc_m_s2,
        ); // (2.8)
        let kappa = tr.h_inv * (-lambda.component_mul(&e_dot) - psi1); // (2.14), ζ̈_d = 0

        let acc_body = rotate_to_body(m.pose.theta_rad, &input.target.acc_m_s2);
        let vs = g.velocity_scale_rad_s;
        let x = [
            tr.e_m[0],
            tr.e_m[1],
            e_dot[0],
            e_dot[1],
            tr.zeta_m[0],
            tr.zeta_m[1],
            v[0] / vs,
            v[1] / vs,
            tr.target_vel_body_m_s[0],
            tr.target_vel_body_m_s[1],
            acc_body[0],
            acc_body[1],
        ];
        let f_hat = self.net.forward(&x);
        let k = Vector2::from(g.k_per_s);
        // (2.19): τ = M̂ [κ − h⁻¹(Kφ + f̂)], so that φ̇ = −Kφ + (f − f̂) − hM⁻¹τ_d.
        let torque = self.mass_matrix * (kappa - tr.h_inv * (k.component_mul(&phi) + f_hat));
        self.net.update(phi, self.dt_s); // (2.24), (2.25)

        ControlOutput {
            torque_nm: saturate(torque, c.torque_limit_nm),
            e_m: tr.e_m,
            s_rad_s: None,
        }
    }

    fn reset(&mut self) {
        self.net.reset();
        self.zeta_rate.reset();
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.net.visit_state(f);
        self.zeta_rate.visit_state(f);
    }
}
