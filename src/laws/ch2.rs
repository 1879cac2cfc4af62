//! Chapter 2: adaptive computed-torque control with a three-layer neural network (2.10–2.25),
//! after Lewis, Yesildirek & Liu (1996).

use nalgebra::{Matrix2, Vector2};

use super::{
    Adaptation, ControlInput, ControlOutput, Differentiator, Law, LawContext, LawError, LawsConfig,
    Learning, Tracking, in_net_domain, limit,
};
use crate::model::{psi1, rotate_to_body, zeta_rate_of_motion};
use crate::nets::Mlp;

/// Inputs of the network: e, ė, ζ, v, R(θ)ᵀṗ_D, R(θ)ᵀp̈_D, each scaled (the quantities f
/// depends on, spec §3.1).
const NET_INPUTS: usize = 12;

/// ζ̇ is not computable from the wheel speeds under slip (it holds χ), so the law measures it:
/// from a state estimator's motion of M when one runs ([`ControlInput::pose_rate`]), else by
/// the backward difference of ζ from localization, seeded on the first sample by the no-slip
/// model hv + R(θ)ᵀṗ_D (spec §6.2), and after a gap ([`Law::resume`]) by that model plus what
/// it missed at the last measured sample (slip varies slowly; the model alone would be off by
/// χ's effect for one period).
#[derive(Debug, Clone)]
pub struct Ch2 {
    ctx: LawContext,
    config: LawsConfig,
    /// M̂: the nominal mass matrix (2.19) [kg·m²].
    mass_matrix: Matrix2<f64>,
    scale: InputScale,
    net: Mlp,
    zeta_rate: Differentiator,
    /// ζ̇ − (hv + R(θ)ᵀṗ_D) at the last measured sample [m/s]: what the no-slip model misses.
    unmodelled_rate_m_s: Vector2<f64>,
}

/// The network's input scaling, from the scenario: positions by C, speeds by the target's peak
/// speed, accelerations by its peak acceleration, wheel speeds by the wheel speed of the peak.
#[derive(Debug, Clone, Copy, PartialEq)]
struct InputScale {
    position_m: f64,
    speed_m_s: f64,
    acceleration_m_s2: f64,
    wheel_speed_rad_s: f64,
}

impl Ch2 {
    /// The law with the gains of `config` for the robot and period of `ctx`.
    pub fn new(config: &LawsConfig, ctx: &LawContext) -> Result<Self, LawError> {
        let net = Mlp::new(NET_INPUTS, &config.ch2.net)
            .map_err(|source| LawError::Net { law: "ch2", source })?;
        Ok(Ch2 {
            ctx: *ctx,
            config: *config,
            mass_matrix: ctx.nominal.mass_matrix(),
            scale: InputScale {
                position_m: config.common.desired_distance_m,
                speed_m_s: ctx.motion.speed_m_s,
                acceleration_m_s2: ctx.motion.acceleration_m_s2,
                wheel_speed_rad_s: ctx.motion.wheel_speed_rad_s(&ctx.nominal),
            },
            net,
            zeta_rate: Differentiator::default(),
            unmodelled_rate_m_s: Vector2::zeros(),
        })
    }

    /// ζ̇ by backward difference of ζ from localization (ė = ζ̇), seeded as the type's
    /// documentation says.
    fn differentiated_zeta_rate(
        &mut self,
        tr: &Tracking,
        v: &Vector2<f64>,
        dt_s: f64,
    ) -> Vector2<f64> {
        let no_slip_rate = tr.h * v + tr.target_vel_body_m_s;
        let measured = self.zeta_rate.primed();
        let seed = no_slip_rate + self.unmodelled_rate_m_s;
        let e_dot = self.zeta_rate.rate(tr.zeta_m, dt_s, seed);
        if measured {
            self.unmodelled_rate_m_s = e_dot - no_slip_rate;
        }
        e_dot
    }

    fn net_input(
        &self,
        tr: &Tracking,
        e_dot: &Vector2<f64>,
        v: &Vector2<f64>,
        acc_body: &Vector2<f64>,
    ) -> [f64; NET_INPUTS] {
        let sc = &self.scale;
        [
            tr.e_m[0] / sc.position_m,
            tr.e_m[1] / sc.position_m,
            e_dot[0] / sc.speed_m_s,
            e_dot[1] / sc.speed_m_s,
            tr.zeta_m[0] / sc.position_m,
            tr.zeta_m[1] / sc.position_m,
            v[0] / sc.wheel_speed_rad_s,
            v[1] / sc.wheel_speed_rad_s,
            tr.target_vel_body_m_s[0] / sc.speed_m_s,
            tr.target_vel_body_m_s[1] / sc.speed_m_s,
            acc_body[0] / sc.acceleration_m_s2,
            acc_body[1] / sc.acceleration_m_s2,
        ]
    }
}

impl Law for Ch2 {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let (c, g) = (self.config.common, self.config.ch2);
        let dt_s = self.ctx.dt_s;
        let tr = Tracking::new(&self.ctx.nominal, &c, input);
        let m = &input.measurement;
        let v = m.wheel_speed_rad_s;
        let lambda = Vector2::from(c.lambda_per_s);

        let e_dot = match input.pose_rate {
            Some(rate) => zeta_rate_of_motion(
                &m.pose,
                &input.target.pos_m,
                &input.target.vel_m_s,
                &rate.velocity_m_s,
                rate.yaw_rate_rad_s,
            ), // ė = ζ̇ from the estimator's motion
            None => self.differentiated_zeta_rate(&tr, &v, dt_s),
        };
        let phi = e_dot + lambda.component_mul(&tr.e_m); // (2.10)
        let psi1 = psi1(
            &self.ctx.nominal,
            m.pose.theta_rad,
            &e_dot,
            &v,
            &input.target.vel_m_s,
            &input.target.acc_m_s2,
        ); // (2.8)
        let kappa = tr.h_inv * (-lambda.component_mul(&e_dot) - psi1); // (2.14), ζ̈_d = 0

        let acc_body = rotate_to_body(m.pose.theta_rad, &input.target.acc_m_s2);
        let x = self.net_input(&tr, &e_dot, &v, &acc_body);
        let f_hat = self.net.forward(&x);
        let k = Vector2::from(g.k_per_s);
        // (2.19): τ = M̂ [κ − h⁻¹(Kφ + f̂)], so that φ̇ = −Kφ + (f − f̂) − hM⁻¹τ_d.
        let torque = self.mass_matrix * (kappa - tr.h_inv * (k.component_mul(&phi) + f_hat));
        let limited = limit(torque, self.ctx.torque_limit_nm);
        let learned = !limited.saturated && in_net_domain(&x);
        if learned {
            self.net.update(phi, dt_s); // (2.24), (2.25)
        }

        ControlOutput {
            torque_nm: limited.torque_nm,
            demand_nm: torque,
            e_m: tr.e_m,
            s_rad_s: None,
            saturated: limited.saturated,
            learning: Some(Learning {
                f_hat,
                error: phi,
                learned,
            }),
        }
    }

    fn reset(&mut self) {
        self.net.reset();
        self.zeta_rate.reset();
        self.unmodelled_rate_m_s = Vector2::zeros();
    }

    fn resume(&mut self) {
        self.zeta_rate.reset(); // ζ̇ restarts from the model plus what it last missed
    }

    fn adaptation(&self) -> Adaptation {
        Adaptation {
            weight_norm: Some(self.net.weight_norm()),
            ..Adaptation::default()
        }
    }

    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.net.visit_state(f);
        self.zeta_rate.visit_state(f);
        self.unmodelled_rate_m_s.iter_mut().for_each(f);
    }
}
