//! Samples: what sample i changes in the base scenario is a pure function of (seed, i) and the
//! distribution, so a campaign gives the same scenarios on any number of threads, and one run
//! can be resumed or merged with another. Each parameter has its own random stream, so
//! declaring a further range does not move the values drawn for the others.

use serde::{Deserialize, Serialize};

use super::distribution::{Distribution, Range, TorqueLimit};
use crate::config::{Actuator, Scenario, Uncertainty};
use crate::model::Trajectory;
use crate::nets::{SplitMix64, fnv1a};
use crate::sensors::{SensorsConfig, SpeedEstimate};

/// What one sample changes in the base scenario: the drawn values (absent: the base's).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Overrides {
    /// Factor on the slip profile's amplitudes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slip_scale: Option<f64>,
    /// Factor on the disturbance torque's amplitudes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance_scale: Option<f64>,
    /// Added to the base's initial pose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_x_offset_m: Option<f64>,
    /// Added to the base's initial y \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_y_offset_m: Option<f64>,
    /// Added to the base's initial θ \[rad\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_heading_offset_rad: Option<f64>,
    /// The laws' m̂/m and Î/I_G.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_factor: Option<f64>,
    /// The laws' Î/I_G \[-\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_factor: Option<f64>,
    /// The control period \[s\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control_period_s: Option<f64>,
    /// RK4 steps per control period, set with the period (plant step ≤ `plant_step_max_s`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_substeps: Option<u32>,
    /// The actuators' torque limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit_nm: Option<TorqueLimit>,
    /// The circle's radius \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_radius_m: Option<f64>,
    /// The circle's angular rate [rad/s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_rate_rad_s: Option<f64>,
    /// The drift's speed [m/s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_drift_m_s: Option<f64>,
    /// The drift's slope \[-\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_drift_slope: Option<f64>,
    /// The sensors' noise seed (drawn for every sample of a base with `[sensors]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_seed: Option<u64>,
    /// Factor on the sensors' noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_noise_scale: Option<f64>,
    /// The localization's rate \[Hz\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_rate_hz: Option<f64>,
    /// The localization's latency \[s\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_latency_s: Option<f64>,
}

/// One 64-bit SplitMix64 output: a bijective mix of `x`.
fn mix(x: u64) -> u64 {
    SplitMix64::new(x).next_u64()
}

/// The uniform number in [0, 1) that `parameter` of sample `index` draws under `seed`.
fn unit(seed: u64, index: u64, parameter: &str) -> f64 {
    SplitMix64::new(mix(mix(mix(seed) ^ index) ^ fnv1a(parameter))).next_f64()
}

/// The values sample `index` draws under `seed`.
pub fn draw(dist: &Distribution, base: &Scenario, seed: u64, index: u64) -> Overrides {
    let value = |name: &str, range: Option<Range>| range.map(|r| r.at(unit(seed, index, name)));
    let control_period_s = value("control.period_s", dist.control.period_s);
    let plant_step_max_s = dist
        .control
        .plant_step_max_s
        .unwrap_or_else(|| base.plant_step_s());
    let torque_limit_nm = dist.actuator.torque_limit_nm.as_ref().map(|choices| {
        let u = unit(seed, index, "actuator.torque_limit_nm");
        choices[((u * choices.len() as f64) as usize).min(choices.len() - 1)]
    });
    Overrides {
        slip_scale: value("slip.scale", dist.slip.scale),
        disturbance_scale: value("disturbance.scale", dist.disturbance.scale),
        start_x_offset_m: value("start.x_offset_m", dist.start.x_offset_m),
        start_y_offset_m: value("start.y_offset_m", dist.start.y_offset_m),
        start_heading_offset_rad: value("start.heading_offset_rad", dist.start.heading_offset_rad),
        mass_factor: value("model.mass_factor", dist.model.mass_factor),
        inertia_factor: value("model.inertia_factor", dist.model.inertia_factor),
        control_period_s,
        // The tolerance keeps 5 ms / 1 ms from rounding up to 6 steps.
        plant_substeps: control_period_s
            .map(|dt| ((dt / plant_step_max_s - 1e-9).ceil() as u32).max(1)),
        torque_limit_nm,
        target_radius_m: value("target.radius_m", dist.target.radius_m),
        target_rate_rad_s: value("target.rate_rad_s", dist.target.rate_rad_s),
        target_drift_m_s: value("target.drift_m_s", dist.target.drift_m_s),
        target_drift_slope: value("target.drift_slope", dist.target.drift_slope),
        // 53 bits: the seed goes through JSON as a number and must come back the same.
        sensor_seed: base
            .sensors
            .map(|_| (unit(seed, index, "sensors.seed") * (1u64 << 53) as f64) as u64),
        sensor_noise_scale: value("sensors.noise_scale", dist.sensors.noise_scale),
        pose_rate_hz: value("sensors.pose_rate_hz", dist.sensors.pose_rate_hz),
        pose_latency_s: value("sensors.pose_latency_s", dist.sensors.pose_latency_s),
    }
}

impl Overrides {
    /// The base scenario with these values in place.
    pub fn apply(&self, base: &Scenario) -> Scenario {
        let mut s = base.clone();
        if let Some(k) = self.slip_scale {
            s.slip.right_m_s *= k;
            s.slip.left_m_s *= k;
            s.slip.lateral_m_s *= k;
        }
        if let Some(k) = self.disturbance_scale {
            s.disturbance.right_amplitude_nm *= k;
            s.disturbance.left_amplitude_nm *= k;
        }
        let pose = &mut s.initial.pose;
        pose.x_m += self.start_x_offset_m.unwrap_or(0.0);
        pose.y_m += self.start_y_offset_m.unwrap_or(0.0);
        pose.theta_rad += self.start_heading_offset_rad.unwrap_or(0.0);
        s.uncertainty = Uncertainty {
            mass_factor: self.mass_factor.unwrap_or(s.uncertainty.mass_factor),
            inertia_factor: self.inertia_factor.unwrap_or(s.uncertainty.inertia_factor),
        };
        if let Some(dt) = self.control_period_s {
            s.control_period_s = dt;
        }
        if let Some(n) = self.plant_substeps {
            s.plant_substeps = n;
        }
        match self.torque_limit_nm {
            Some(TorqueLimit::Unlimited) => s.actuator = None,
            Some(TorqueLimit::Nm(limit)) => {
                s.actuator = Some(Actuator {
                    torque_limit_nm: limit,
                })
            }
            None => {}
        }
        if let Some(sensors) = &mut s.sensors {
            self.apply_sensors(sensors, s.control_period_s);
        }
        // The trajectory ranges are those of the family (2.1); a distribution drawing them over
        // another shape is refused (Distribution::validate).
        if let Trajectory::DriftCircle(t) = &mut s.target {
            t.radius_m = self.target_radius_m.unwrap_or(t.radius_m);
            t.rate_rad_s = self.target_rate_rad_s.unwrap_or(t.rate_rad_s);
            t.drift_m_s = self.target_drift_m_s.unwrap_or(t.drift_m_s);
            t.drift_slope = self.target_drift_slope.unwrap_or(t.drift_slope);
        }
        s
    }
}

impl Overrides {
    /// The drawn sensor values in place. Sensors sample on the control instants, so with a
    /// drawn control period a sensor faster than the control rate is sampled at that rate
    /// (and a drive's tracking loop keeps its discrete stability rule, bandwidth ≤ rate/2).
    fn apply_sensors(&self, sensors: &mut SensorsConfig, control_period_s: f64) {
        let control_rate_hz = 1.0 / control_period_s;
        if let Some(seed) = self.sensor_seed {
            sensors.seed = seed;
        }
        if let Some(k) = self.sensor_noise_scale {
            if let Some(p) = &mut sensors.pose {
                p.noise_xy_m *= k;
                p.noise_theta_rad *= k;
            }
            if let Some(g) = &mut sensors.gyro {
                g.noise_density_rad_s_sqrt_hz *= k;
                g.bias_rad_s *= k;
                g.bias_walk_rad_s2_sqrt_hz *= k;
            }
        }
        if let Some(p) = &mut sensors.pose {
            p.rate_hz = self.pose_rate_hz.unwrap_or(p.rate_hz).min(control_rate_hz);
            p.latency_s = self.pose_latency_s.unwrap_or(p.latency_s);
        }
        if let Some(g) = &mut sensors.gyro {
            g.rate_hz = g.rate_hz.min(control_rate_hz);
        }
        if let Some(e) = &mut sensors.encoders {
            e.rate_hz = e.rate_hz.min(control_rate_hz);
            if let SpeedEstimate::Pll { bandwidth_rad_s } = &mut e.speed {
                *bandwidth_rad_s = bandwidth_rad_s.min(0.5 * e.rate_hz);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_pure_and_separate() {
        assert_eq!(unit(1, 7, "slip.scale"), unit(1, 7, "slip.scale"));
        assert_ne!(unit(1, 7, "slip.scale"), unit(1, 8, "slip.scale"));
        assert_ne!(unit(1, 7, "slip.scale"), unit(2, 7, "slip.scale"));
        assert_ne!(unit(1, 7, "slip.scale"), unit(1, 7, "disturbance.scale"));
        // Roughly uniform: the mean of 4000 draws is within 5 sd of 1/2.
        let mean = (0..4000).map(|i| unit(3, i, "x")).sum::<f64>() / 4000.0;
        assert!(
            (mean - 0.5).abs() < 5.0 * (1.0 / 12.0_f64 / 4000.0).sqrt(),
            "{mean}"
        );
    }
}
