//! The robot's sensors as a robot has them: incremental wheel encoders with the drives' speed
//! estimates, a yaw-rate gyro with bias and noise, and a localization source that is slow,
//! late and noisy. Declared in the scenario's `[sensors]` table, seeded and deterministic,
//! each sampled at its own rate on the control instants. A sensor that is not declared reads
//! the plant exactly at every instant, so a scenario without `[sensors]` measures the plant
//! as the simulator always has.
//!
//! Pure functions of the true readings and a seed: no I/O, and no allocation after
//! construction.

mod encoder;
mod gyro;
mod localization;
mod noise;
mod schedule;

use serde::{Deserialize, Serialize};

pub use encoder::{EncoderConfig, EncoderSample, SpeedEstimate};
pub use gyro::{GyroConfig, GyroSample};
pub use localization::{PoseConfig, PoseSample, wrap_angle};

use encoder::{Encoders, MAX_WINDOW_SAMPLES};
use gyro::Gyro;
use localization::Localization;

use crate::model::Measurement;
use crate::rule::{BadValue, Fields, Rule};

/// The `[sensors]` table: which sensors have models, and the seed of their noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsConfig {
    /// Seed of every sensor's noise (each sensor draws from its own stream).
    #[serde(default)]
    pub seed: u64,
    /// The wheels' encoders (`[sensors.encoders]`); none: the exact wheel angles and speeds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoders: Option<EncoderConfig>,
    /// The yaw-rate gyro (`[sensors.gyro]`); none: no gyro.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyro: Option<GyroConfig>,
    /// The localization's poses (`[sensors.pose]`); none: the exact pose every instant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<PoseConfig>,
}

/// A sensor declaration that cannot work, with the field at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// A number outside its rule.
    #[error(transparent)]
    Value(#[from] BadValue),
    /// A combination of fields that cannot work.
    #[error("`{field}` {reason}")]
    Invalid {
        /// The field's dotted name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

impl SensorsConfig {
    /// Checks every declared sensor against the control period it is sampled on.
    pub fn validate(&self, control_period_s: f64) -> Result<(), SensorError> {
        let control_rate_hz = 1.0 / control_period_s;
        let rate = |field: &'static str, prefix: &str, rate_hz: f64| {
            Fields { prefix }.check("rate_hz", rate_hz, Rule::Positive)?;
            if rate_hz > control_rate_hz * (1.0 + 1e-9) {
                return Err(SensorError::Invalid {
                    field,
                    reason: format!(
                        "({rate_hz} Hz) must not exceed the control rate ({control_rate_hz} Hz): \
                         sensors are sampled on the control instants"
                    ),
                });
            }
            Ok(())
        };
        if let Some(e) = &self.encoders {
            rate("sensors.encoders.rate_hz", "sensors.encoders", e.rate_hz)?;
            if e.counts_per_rev == 0 {
                return Err(invalid("sensors.encoders.counts_per_rev", "must be ≥ 1"));
            }
            let f = Fields {
                prefix: "sensors.encoders.speed",
            };
            match e.speed {
                SpeedEstimate::Window { window_s } => {
                    f.check("window_s", window_s, Rule::Positive)?;
                    if e.window_samples(window_s) > MAX_WINDOW_SAMPLES {
                        return Err(invalid(
                            "sensors.encoders.speed.window_s",
                            &format!("spans more than {MAX_WINDOW_SAMPLES} samples"),
                        ));
                    }
                }
                SpeedEstimate::Pll { bandwidth_rad_s } => {
                    f.check("bandwidth_rad_s", bandwidth_rad_s, Rule::Positive)?;
                    if bandwidth_rad_s / e.rate_hz > 0.5 {
                        return Err(invalid(
                            "sensors.encoders.speed.bandwidth_rad_s",
                            "must be ≤ rate_hz/2 (kp·dt ≤ 1: the sampled loop stays damped)",
                        ));
                    }
                }
            }
        }
        if let Some(g) = &self.gyro {
            rate("sensors.gyro.rate_hz", "sensors.gyro", g.rate_hz)?;
            let f = Fields {
                prefix: "sensors.gyro",
            };
            f.check(
                "noise_density_rad_s_sqrt_hz",
                g.noise_density_rad_s_sqrt_hz,
                Rule::NonNegative,
            )?;
            f.check("bias_rad_s", g.bias_rad_s, Rule::Finite)?;
            f.check(
                "bias_walk_rad_s2_sqrt_hz",
                g.bias_walk_rad_s2_sqrt_hz,
                Rule::NonNegative,
            )?;
        }
        if let Some(p) = &self.pose {
            rate("sensors.pose.rate_hz", "sensors.pose", p.rate_hz)?;
            let f = Fields {
                prefix: "sensors.pose",
            };
            f.check("latency_s", p.latency_s, Rule::NonNegative)?;
            f.check("noise_xy_m", p.noise_xy_m, Rule::NonNegative)?;
            f.check("noise_theta_rad", p.noise_theta_rad, Rule::NonNegative)?;
            if !(0.0..1.0).contains(&p.dropout_probability) {
                return Err(invalid(
                    "sensors.pose.dropout_probability",
                    "must lie in [0, 1)",
                ));
            }
        }
        Ok(())
    }
}

fn invalid(field: &'static str, reason: &str) -> SensorError {
    SensorError::Invalid {
        field,
        reason: reason.to_owned(),
    }
}

/// What the sensors deliver at one control instant: each reading that is new now. A sensor
/// sampling slower than the control rate leaves its slot empty in between; a pose arrives
/// with the time stamp of the instant it was measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFrame {
    /// The control instant \[s\].
    pub t_s: f64,
    /// The encoders' reading, if they sampled at this instant.
    pub encoders: Option<EncoderSample>,
    /// The gyro's reading, if it sampled at this instant.
    pub gyro: Option<GyroSample>,
    /// A pose, if one arrived at this instant (measured earlier: its stamp says when).
    pub pose: Option<PoseSample>,
}

/// Every sensor of the robot: the declared ones with their models, the others exact.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    encoders: Option<Encoders>,
    gyro: Option<Gyro>,
    pose: Option<Localization>,
}

impl Sensors {
    /// The sensors `config` declares, on wheels that start at `wheel_angle_rad`, sampled on a
    /// control period of `control_period_s` (`config` must have been validated against it).
    pub fn new(
        config: &SensorsConfig,
        wheel_angle_rad: [f64; 2],
        control_period_s: f64,
    ) -> Sensors {
        Sensors {
            encoders: config.encoders.map(|c| Encoders::new(c, wheel_angle_rad)),
            gyro: config.gyro.map(|c| Gyro::new(c, config.seed)),
            pose: config
                .pose
                .map(|c| Localization::new(c, config.seed, control_period_s)),
        }
    }

    /// Exact sensors: every reading is the plant's, at every instant.
    pub fn exact() -> Sensors {
        Sensors {
            encoders: None,
            gyro: None,
            pose: None,
        }
    }

    /// What the sensors deliver at `truth.t_s`, the plant reading `truth` exactly.
    pub fn sample(&mut self, truth: &Measurement) -> SensorFrame {
        let t_s = truth.t_s;
        let encoders = match &mut self.encoders {
            Some(e) => e.sample(t_s, &truth.wheel_angle_rad),
            None => Some(EncoderSample {
                t_s,
                angle_rad: truth.wheel_angle_rad,
                speed_rad_s: truth.wheel_speed_rad_s,
            }),
        };
        let gyro = match &mut self.gyro {
            Some(g) => g.sample(t_s, truth.yaw_rate_rad_s),
            None => Some(GyroSample {
                t_s,
                yaw_rate_rad_s: truth.yaw_rate_rad_s,
            }),
        };
        let pose = match &mut self.pose {
            Some(p) => p.sample(t_s, &truth.pose),
            None => Some(PoseSample {
                measured_at_s: t_s,
                pose: truth.pose,
            }),
        };
        SensorFrame {
            t_s,
            encoders,
            gyro,
            pose,
        }
    }

    /// The gyro's bias now [rad/s] (0 for an exact gyro): the truth an estimate is scored by.
    pub fn gyro_bias_rad_s(&self) -> f64 {
        self.gyro.as_ref().map_or(0.0, Gyro::bias_rad_s)
    }

    /// Visits every number of the sensors' evolving state (counts, filters, noise streams,
    /// poses in flight) in a fixed order.
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        if let Some(e) = &mut self.encoders {
            e.visit_state(f);
        }
        if let Some(g) = &mut self.gyro {
            g.visit_state(f);
        }
        if let Some(p) = &mut self.pose {
            p.visit_state(f);
        }
    }
}

/// The latest reading of every sensor, held between samples: what a law sees when it is fed
/// the sensors directly, with no estimator between (the pose as it last arrived, stale by
/// its latency, θ as the localizer wraps it: the laws use only its sine and cosine).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeldReadings {
    measurement: Measurement,
}

impl HeldReadings {
    /// Takes in what `frame` brings and returns the measurement at its instant.
    pub fn update(&mut self, frame: &SensorFrame) -> Measurement {
        let m = &mut self.measurement;
        m.t_s = frame.t_s;
        if let Some(e) = frame.encoders {
            m.wheel_angle_rad = e.angle_rad;
            m.wheel_speed_rad_s = e.speed_rad_s;
        }
        if let Some(g) = frame.gyro {
            m.yaw_rate_rad_s = g.yaw_rate_rad_s;
        }
        if let Some(p) = frame.pose {
            m.pose = p.pose;
        }
        *m
    }
}

/// The latest reading of each sensor with the instant it was taken: what a face's inputs
/// hold between samples (an FMU's input variables, the last frame of each kind on a bus).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LatestSamples {
    /// The encoders' latest reading, none before the first.
    pub encoders: Option<EncoderSample>,
    /// The gyro's latest reading, none before the first.
    pub gyro: Option<GyroSample>,
    /// The latest pose, none before the first.
    pub pose: Option<PoseSample>,
}

/// Turns held readings back into frames: a reading is new when its time stamp is later than
/// that of the last one of its kind. So a face that only holds the latest values (and their
/// stamps) hands the controller the same frames as the simulator's sensors deliver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameAssembler {
    /// The stamps of the last encoder, gyro and pose readings taken in \[s\].
    last_s: [f64; 3],
}

impl Default for FrameAssembler {
    fn default() -> Self {
        FrameAssembler {
            last_s: [f64::MIN; 3],
        }
    }
}

impl FrameAssembler {
    /// The frame at `t_s`: each reading of `latest` that is newer than the last one taken.
    pub fn frame(&mut self, t_s: f64, latest: &LatestSamples) -> SensorFrame {
        let mut newer = |slot: usize, stamp_s: f64| {
            let new = stamp_s > self.last_s[slot];
            if new {
                self.last_s[slot] = stamp_s;
            }
            new
        };
        SensorFrame {
            t_s,
            encoders: latest.encoders.filter(|e| newer(0, e.t_s)),
            gyro: latest.gyro.filter(|g| newer(1, g.t_s)),
            pose: latest.pose.filter(|p| newer(2, p.measured_at_s)),
        }
    }

    /// Visits the three stamps (f64::MIN before the first reading of a kind).
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.last_s.iter_mut().for_each(f);
    }
}

/// Holds the latest reading of each kind from a stream of frames (the inverse of
/// [`FrameAssembler`]): what a robot face keeps in its outputs.
impl LatestSamples {
    /// Keeps each reading `frame` brings, the older ones where it brings none.
    pub fn update(&mut self, frame: &SensorFrame) {
        if frame.encoders.is_some() {
            self.encoders = frame.encoders;
        }
        if frame.gyro.is_some() {
            self.gyro = frame.gyro;
        }
        if frame.pose.is_some() {
            self.pose = frame.pose;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pose;
    use nalgebra::Vector2;

    #[test]
    fn undeclared_sensors_read_the_plant_exactly() {
        let truth = Measurement {
            t_s: 0.25,
            wheel_angle_rad: Vector2::new(1.0, 2.0),
            wheel_speed_rad_s: Vector2::new(3.0, 4.0),
            yaw_rate_rad_s: 0.5,
            pose: Pose {
                x_m: 1.0,
                y_m: -1.0,
                theta_rad: 7.0,
            },
        };
        let frame = Sensors::exact().sample(&truth);
        let mut held = HeldReadings::default();
        assert_eq!(held.update(&frame), truth);
    }

    #[test]
    fn held_readings_become_the_same_frames_again() {
        let config = SensorsConfig {
            seed: 3,
            encoders: None,
            gyro: Some(GyroConfig {
                rate_hz: 500.0,
                noise_density_rad_s_sqrt_hz: 0.01,
                bias_rad_s: 0.0,
                bias_walk_rad_s2_sqrt_hz: 0.0,
            }),
            pose: Some(PoseConfig {
                rate_hz: 100.0,
                latency_s: 0.01,
                noise_xy_m: 0.001,
                noise_theta_rad: 0.001,
                dropout_probability: 0.2,
            }),
        };
        let mut sensors = Sensors::new(&config, [0.0, 0.0], 1e-3);
        let (mut latest, mut assembler) = (LatestSamples::default(), FrameAssembler::default());
        for k in 0..500 {
            let truth = Measurement {
                t_s: k as f64 * 1e-3,
                ..Measurement::default()
            };
            let frame = sensors.sample(&truth);
            latest.update(&frame);
            assert_eq!(assembler.frame(truth.t_s, &latest), frame, "at step {k}");
        }
    }

    #[test]
    fn a_rate_above_the_control_rate_is_refused() {
        let config = SensorsConfig {
            seed: 0,
            encoders: None,
            gyro: Some(GyroConfig {
                rate_hz: 2000.0,
                noise_density_rad_s_sqrt_hz: 0.0,
                bias_rad_s: 0.0,
                bias_walk_rad_s2_sqrt_hz: 0.0,
            }),
            pose: None,
        };
        let e = config.validate(1e-3).unwrap_err();
        assert!(e.to_string().contains("sensors.gyro.rate_hz"), "{e}");
    }
}
