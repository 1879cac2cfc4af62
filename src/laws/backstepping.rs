//! The kinematic level shared by the backstepping laws of chapters 3 and 4, and what their
//! networks see.

use nalgebra::Vector2;

use super::{
    BacksteppingGains, CommandFilter, CommonGains, InputNoise, KINEMATIC_GAIN_RATIO, LawContext,
    Tracking, in_net_domain, sampled_layer, unit_vector,
};
use crate::nets::{Gwn, Rbf};

/// (3.9), (4.6): the wheel-speed command that would drive e to zero,
///
/// v_c = h⁻¹ ( −Λe − Λ_I ∫₀ᵗ e dι + ζ̇_d − R(θ)ᵀ ṗ_D − Γ e/(‖e‖ + δ_e) ),   ζ̇_d = 0.
///
/// δ_e > 0 is needed in a sampled loop: with a pure unit vector, v_c jumps by about 2Γ‖h⁻¹‖
/// each time e changes sign, and the dynamic level would have to follow that in one period.
/// The layer is at least Γ·dt ([`sampled_layer`]), so it widens with the period and the gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct KinematicLaw {
    lambda_per_s: Vector2<f64>,
    lambda_i_per_s2: Vector2<f64>,
    layer_m: f64,
    dt_s: f64,
    /// ∫₀ᵗ e dι [m·s].
    integral_e_m_s: Vector2<f64>,
}

impl KinematicLaw {
    pub(crate) fn new(common: &CommonGains, gains: &BacksteppingGains, ctx: &LawContext) -> Self {
        KinematicLaw {
            lambda_per_s: Vector2::from(common.lambda_per_s),
            lambda_i_per_s2: Vector2::from(gains.lambda_i_per_s2),
            layer_m: gains.kinematic_layer_m,
            dt_s: ctx.dt_s,
            integral_e_m_s: Vector2::zeros(),
        }
    }

    /// v_c [rad/s] for the robust gain Γ [m/s] (fixed in (3.10), adaptive in (4.7)), and how
    /// much of the measurement's `noise` reaches it.
    ///
    /// The layer is at least its sampled floor Γ·dt/ratio and, with a noisy measurement, at
    /// least the noise floor of [`noise_layer`]: inside the layer the robust term is the gain
    /// Γ/δ_e on e, and that gain must not turn the pose estimate's noise into more command
    /// noise than the wheel-speed estimate already carries.
    pub(crate) fn command(
        &self,
        tr: &Tracking,
        gamma_m_s: f64,
        noise: Option<&InputNoise>,
    ) -> KinematicCommand {
        let h_inv_norm = tr.h_inv.norm();
        let mut layer = sampled_layer(
            self.layer_m,
            gamma_m_s,
            self.dt_s,
            1.0,
            KINEMATIC_GAIN_RATIO,
        );
        if let Some(n) = noise {
            layer = layer.max(noise_layer(gamma_m_s, h_inv_norm, n));
        }
        let robust = unit_vector(&tr.e_m, layer) * gamma_m_s; // (3.10), (4.7)
        let desired = -self.lambda_per_s.component_mul(&tr.e_m)
            - self.lambda_i_per_s2.component_mul(&self.integral_e_m_s)
            - tr.target_vel_body_m_s
            - tr.slip_chi_m_s
            - robust;
        // Small-signal gain of desired on e: Λ plus the layer's Γ/δ_e.
        let gain = self.lambda_per_s.max() + if layer > 0.0 { gamma_m_s / layer } else { 0.0 };
        KinematicCommand {
            vc_rad_s: tr.h_inv * desired,
            noise_rad_s: noise.map_or(0.0, |n| {
                gain * h_inv_norm * n.tracking_error_m / std::f64::consts::SQRT_2
            }),
        }
    }

    /// Integrates e over one period (explicit Euler, after the command was formed), unless the
    /// actuators are saturated (conditional integration: no windup).
    pub(crate) fn advance(&mut self, e_m: &Vector2<f64>, saturated: bool) {
        if !saturated {
            self.integral_e_m_s += e_m * self.dt_s;
        }
    }

    pub(crate) fn reset(&mut self) {
        self.integral_e_m_s = Vector2::zeros();
    }

    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.integral_e_m_s.iter_mut().for_each(f);
    }
}

/// The kinematic command and the noise it carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct KinematicCommand {
    pub vc_rad_s: Vector2<f64>,
    /// Standard deviation of the measurement noise in v_c, as a vector [rad/s] (0 for exact
    /// inputs).
    pub noise_rad_s: f64,
}

/// The kinematic layer's noise floor: the robust term's gain Γ/δ_e inside its layer turns a
/// tracking-error noise σ_e (a vector's) into command noise ‖h⁻¹‖_F·(Γ/δ_e)·σ_e/√2, which must
/// not exceed the noise √2·σ_v the wheel-speed estimate already puts into s = v − v_c: so
/// δ_e ≥ Γ·‖h⁻¹‖_F·σ_e/(2σ_v). With exact wheel speeds (σ_v = 0) there is no floor.
pub(crate) fn noise_layer(gamma_m_s: f64, h_inv_norm: f64, noise: &InputNoise) -> f64 {
    if noise.wheel_speed_rad_s > 0.0 {
        gamma_m_s * h_inv_norm * noise.tracking_error_m / (2.0 * noise.wheel_speed_rad_s)
    } else {
        0.0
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

/// What the networks of ch. 3 and ch. 4 approximate depends on: f = −(B(v)v + d + M v̇_c)
/// (spec §3.2) is a function of the wheel speeds v and of the command's rate v̇_c (the slip
/// terms in d vary with time and are left to the robust term). The law measures v̇_c by the
/// backward difference of its own command. Both are scaled from the scenario's target motion
/// ([`MotionScale`](super::MotionScale)): v by the wheel speed of the peak target speed, v̇_c by
/// the bound on the wheel accelerations exact tracking needs, so the network's grid covers
/// the motion whatever the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DynamicNetInput {
    speed_scale_rad_s: f64,
    acceleration_scale_rad_s2: f64,
}

/// Inputs of [`DynamicNetInput`]: v_R, v_L, v̇_cR, v̇_cL, each scaled.
pub(super) const DYNAMIC_NET_INPUTS: usize = 4;

/// The networks' input spans: every input is scaled so that ±1 is the scenario's peak motion.
pub(super) const NET_SPAN: [f64; DYNAMIC_NET_INPUTS] = [1.0; DYNAMIC_NET_INPUTS];

impl DynamicNetInput {
    pub(super) fn new(ctx: &LawContext, common: &CommonGains) -> Self {
        DynamicNetInput {
            speed_scale_rad_s: ctx.motion.wheel_speed_rad_s(&ctx.nominal),
            acceleration_scale_rad_s2: ctx
                .motion
                .wheel_acceleration_bound_rad_s2(&ctx.nominal, common.desired_distance_m),
        }
    }

    pub(super) fn of(
        &self,
        v_rad_s: &Vector2<f64>,
        vc_rate_rad_s2: &Vector2<f64>,
    ) -> [f64; DYNAMIC_NET_INPUTS] {
        [
            v_rad_s[0] / self.speed_scale_rad_s,
            v_rad_s[1] / self.speed_scale_rad_s,
            vc_rate_rad_s2[0] / self.acceleration_scale_rad_s2,
            vc_rate_rad_s2[1] / self.acceleration_scale_rad_s2,
        ]
    }
}

/// A network of the dynamic level: the GWN of ch. 3, the RBF network of ch. 4.
pub(super) trait DynamicNet {
    fn forward(&mut self, x: &[f64; DYNAMIC_NET_INPUTS]) -> Vector2<f64>;
    /// One step of the tuning law, driven by s.
    fn update(&mut self, s_rad_s: Vector2<f64>, dt_s: f64);
    fn reset(&mut self);
    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64));
}

impl DynamicNet for Gwn<DYNAMIC_NET_INPUTS> {
    fn forward(&mut self, x: &[f64; DYNAMIC_NET_INPUTS]) -> Vector2<f64> {
        Gwn::forward(self, x)
    }
    fn update(&mut self, s_rad_s: Vector2<f64>, dt_s: f64) {
        Gwn::update(self, s_rad_s, dt_s);
    }
    fn reset(&mut self) {
        Gwn::reset(self);
    }
    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        Gwn::visit_state(self, f);
    }
}

impl DynamicNet for Rbf<DYNAMIC_NET_INPUTS> {
    fn forward(&mut self, x: &[f64; DYNAMIC_NET_INPUTS]) -> Vector2<f64> {
        Rbf::forward(self, x)
    }
    fn update(&mut self, s_rad_s: Vector2<f64>, dt_s: f64) {
        Rbf::update(self, s_rad_s, dt_s);
    }
    fn reset(&mut self) {
        Rbf::reset(self);
    }
    fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        Rbf::visit_state(self, f);
    }
}

/// The dynamic level's network with what it sees: s = v − v_c (3.13) and f̂(v, v̇_c), with v̇_c
/// the rate of the law's own command out of a command filter ([`CommandFilter`]: Farrell et
/// al. 2009), not a backward difference, which would hand the network the command's noise
/// divided by dt.
#[derive(Debug, Clone)]
pub(super) struct DynamicLevel<N> {
    input: DynamicNetInput,
    vc_filter: CommandFilter,
    pub(super) net: N,
}

/// One period of [`DynamicLevel`]: s, f̂ and what learning on them needs.
#[derive(Debug, Clone, Copy)]
pub(super) struct NetStep {
    pub(super) s_rad_s: Vector2<f64>,
    /// Standard deviation of the measurement noise in s, as a vector [rad/s]: the wheel-speed
    /// estimate's and the command's (0 for exact inputs).
    pub(super) s_noise_rad_s: f64,
    pub(super) f_hat_nm: Vector2<f64>,
    x: [f64; DYNAMIC_NET_INPUTS],
    /// v̇_c is a measured rate (not the first sample's).
    measured: bool,
}

impl<N: DynamicNet> DynamicLevel<N> {
    pub(super) fn new(ctx: &LawContext, common: &CommonGains, net: N) -> Self {
        DynamicLevel {
            input: DynamicNetInput::new(ctx, common),
            vc_filter: CommandFilter::for_period(ctx.dt_s),
            net,
        }
    }

    /// s and f̂ for the wheel speeds `v_rad_s` (of noise `noise`) and the command `vc` of
    /// this period.
    pub(super) fn observe(
        &mut self,
        v_rad_s: &Vector2<f64>,
        vc: &KinematicCommand,
        noise: Option<&InputNoise>,
    ) -> NetStep {
        let measured = self.vc_filter.primed();
        let vc_rate = self.vc_filter.step(&vc.vc_rad_s).rate;
        let x = self.input.of(v_rad_s, &vc_rate);
        let speed_noise = noise.map_or(0.0, |n| n.wheel_speed_rad_s);
        NetStep {
            s_rad_s: v_rad_s - vc.vc_rad_s, // (3.13)
            s_noise_rad_s: (2.0 * speed_noise * speed_noise + vc.noise_rad_s * vc.noise_rad_s)
                .sqrt(),
            f_hat_nm: self.net.forward(&x),
            x,
            measured,
        }
    }

    /// The tuning law on `step`, except while the actuators are saturated (no windup), on the
    /// first period (whose v̇_c is not measured) and outside the compact set the network is
    /// trained on ([`NET_DOMAIN`](super::NET_DOMAIN)).
    /// Returns whether it learned.
    pub(super) fn learn(&mut self, step: &NetStep, saturated: bool, dt_s: f64) -> bool {
        let learns = !saturated && step.measured && in_net_domain(&step.x);
        if learns {
            self.net.update(step.s_rad_s, dt_s);
        }
        learns
    }

    pub(super) fn reset(&mut self) {
        self.vc_filter.reset();
        self.net.reset();
    }

    /// After a gap: v̇_c restarts (its first rate is not measured, so the network does not
    /// learn on it); the network keeps what it learned.
    pub(super) fn resume(&mut self) {
        self.vc_filter.reset();
    }

    /// Visits the command filter's state, then the network's.
    pub(super) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.vc_filter.visit_state(f);
        self.net.visit_state(f);
    }
}
