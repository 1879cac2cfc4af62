//! The yaw-rate gyro, with the noise model of IEEE Std 952-1997 that IMU datasheets and
//! Allan-variance analyses use: white rate noise of density σ_g (angle random walk), a
//! constant turn-on bias, and a bias random walk of density σ_b.
//!
//! Sampled every Δt: z = ω + b₀ + b_k + σ_g/√Δt · n_k, b_{k+1} = b_k + σ_b √Δt · w_k, with
//! n, w independent N(0, 1). The Allan deviation of z falls as σ_g/√τ at short averaging
//! times τ (σ_g at τ = 1 s) and rises as σ_b √(τ/3) where the walk dominates.

use serde::{Deserialize, Serialize};

use super::noise::Gaussian;
use super::schedule::Schedule;

/// A gyro's datasheet figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroConfig {
    /// Output rate \[Hz\].
    pub rate_hz: f64,
    /// σ_g: white rate-noise density (angle random walk) [rad/s/√Hz].
    pub noise_density_rad_s_sqrt_hz: f64,
    /// b₀: the constant (turn-on) bias [rad/s].
    pub bias_rad_s: f64,
    /// σ_b: bias random-walk density [rad/s²/√Hz] (rate random walk).
    pub bias_walk_rad_s2_sqrt_hz: f64,
}

/// One gyro reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroSample {
    /// When it was sampled \[s\].
    pub t_s: f64,
    /// The measured yaw rate θ̇, noise and bias included [rad/s].
    pub yaw_rate_rad_s: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Gyro {
    config: GyroConfig,
    schedule: Schedule,
    /// b_k, the walk's part of the bias [rad/s].
    walk_rad_s: f64,
    noise: Gaussian,
}

impl Gyro {
    pub(crate) fn new(config: GyroConfig, seed: u64) -> Gyro {
        Gyro {
            config,
            schedule: Schedule::new(config.rate_hz),
            walk_rad_s: 0.0,
            noise: Gaussian::new(seed, "gyro"),
        }
    }

    /// The reading at `t_s` of a true yaw rate `yaw_rate_rad_s`, if one is due.
    pub(crate) fn sample(&mut self, t_s: f64, yaw_rate_rad_s: f64) -> Option<GyroSample> {
        if !self.schedule.due(t_s) {
            return None;
        }
        let c = &self.config;
        let dt_s = self.schedule.period_s();
        let white = c.noise_density_rad_s_sqrt_hz / dt_s.sqrt() * self.noise.standard();
        let reading = yaw_rate_rad_s + c.bias_rad_s + self.walk_rad_s + white;
        self.walk_rad_s += c.bias_walk_rad_s2_sqrt_hz * dt_s.sqrt() * self.noise.standard();
        Some(GyroSample {
            t_s,
            yaw_rate_rad_s: reading,
        })
    }

    /// The bias now, b₀ + b_k [rad/s] (what an estimator is scored against).
    pub(crate) fn bias_rad_s(&self) -> f64 {
        self.config.bias_rad_s + self.walk_rad_s
    }

    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.schedule.visit_state(f);
        f(&mut self.walk_rad_s);
        self.noise.visit_state(f);
    }
}
