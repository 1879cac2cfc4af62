//! The localization source (lidar, UWB or camera localizer, motion capture): the pose of M at
//! its own rate, with white noise on x, y and θ, occasional dropouts, and a latency. Each
//! pose carries the time stamp of the instant it was measured and reaches the controller
//! `latency_s` later (at the first control instant at or after), as a localizer's message
//! does. θ is reported wrapped to (−π, π], as localizers report it.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::noise::Gaussian;
use super::schedule::Schedule;
use crate::model::Pose;

/// A localization source's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseConfig {
    /// Measurement rate \[Hz\].
    pub rate_hz: f64,
    /// From the measurement instant to its arrival \[s\].
    pub latency_s: f64,
    /// Standard deviation of the white noise on x and on y \[m\].
    pub noise_xy_m: f64,
    /// Standard deviation of the white noise on θ \[rad\].
    pub noise_theta_rad: f64,
    /// Probability that a measurement is lost [-].
    #[serde(default)]
    pub dropout_probability: f64,
}

/// One pose as it arrives: what was measured and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// The instant the pose was measured (its time stamp) \[s\].
    pub measured_at_s: f64,
    /// The measured pose of M, noise included.
    pub pose: Pose,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Localization {
    config: PoseConfig,
    schedule: Schedule,
    /// Poses measured but not yet arrived, oldest first (a ring of fixed capacity).
    in_flight: Vec<PoseSample>,
    head: usize,
    len: usize,
    noise: Gaussian,
    dropout: Gaussian,
}

impl Localization {
    /// `control_period_s` sizes the queue of poses in flight (never grown while running).
    pub(crate) fn new(config: PoseConfig, seed: u64, control_period_s: f64) -> Localization {
        let capacity = in_flight_capacity(&config, control_period_s);
        Localization {
            config,
            schedule: Schedule::new(config.rate_hz),
            in_flight: vec![
                PoseSample {
                    measured_at_s: 0.0,
                    pose: Pose::default(),
                };
                capacity
            ],
            head: 0,
            len: 0,
            noise: Gaussian::new(seed, "pose"),
            dropout: Gaussian::new(seed, "pose.dropout"),
        }
    }

    /// At `t_s`, with the robot at `pose`: measures if due, and returns the pose that arrives
    /// now, if any (the latest of those due, should several arrive at one instant).
    pub(crate) fn sample(&mut self, t_s: f64, pose: &Pose) -> Option<PoseSample> {
        if self.schedule.due(t_s) {
            self.measure(t_s, pose);
        }
        let mut arrived = None;
        while self.len > 0 {
            let oldest = self.in_flight[self.head];
            if oldest.measured_at_s + self.config.latency_s > t_s + 1e-9 {
                break;
            }
            arrived = Some(oldest);
            self.head = (self.head + 1) % self.in_flight.len();
            self.len -= 1;
        }
        arrived
    }

    fn measure(&mut self, t_s: f64, pose: &Pose) {
        let c = self.config;
        let noisy = Pose {
            x_m: pose.x_m + c.noise_xy_m * self.noise.standard(),
            y_m: pose.y_m + c.noise_xy_m * self.noise.standard(),
            theta_rad: wrap_angle(pose.theta_rad + c.noise_theta_rad * self.noise.standard()),
        };
        // Drawn every time, lost or not, so the noise stream does not depend on the dropouts.
        let lost = self.dropout.uniform() < c.dropout_probability;
        if lost || self.len == self.in_flight.len() {
            return;
        }
        let tail = (self.head + self.len) % self.in_flight.len();
        self.in_flight[tail] = PoseSample {
            measured_at_s: t_s,
            pose: noisy,
        };
        self.len += 1;
    }

    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.schedule.visit_state(f);
        for p in &mut self.in_flight {
            f(&mut p.measured_at_s);
            f(&mut p.pose.x_m);
            f(&mut p.pose.y_m);
            f(&mut p.pose.theta_rad);
        }
        let cap = self.in_flight.len();
        let (mut head, mut len) = (self.head as f64, self.len as f64);
        f(&mut head);
        f(&mut len);
        self.head = (head as usize).min(cap - 1);
        self.len = (len as usize).min(cap);
        self.noise.visit_state(f);
        self.dropout.visit_state(f);
    }
}

/// Poses that can be in flight at once: those measured within one latency (plus the period
/// by which arrival rounds up to a control instant).
fn in_flight_capacity(config: &PoseConfig, control_period_s: f64) -> usize {
    ((config.latency_s + control_period_s) * config.rate_hz).ceil() as usize + 1
}

/// An angle wrapped to (−π, π].
pub fn wrap_angle(theta_rad: f64) -> f64 {
    let wrapped = theta_rad - std::f64::consts::TAU * (theta_rad / std::f64::consts::TAU).round();
    if wrapped <= -PI {
        wrapped + std::f64::consts::TAU
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(latency_s: f64) -> PoseConfig {
        PoseConfig {
            rate_hz: 100.0,
            latency_s,
            noise_xy_m: 0.0,
            noise_theta_rad: 0.0,
            dropout_probability: 0.0,
        }
    }

    #[test]
    fn poses_arrive_one_latency_after_their_stamp() {
        let mut l = Localization::new(config(0.010), 1, 1e-3);
        let mut arrivals = Vec::new();
        for k in 0..100 {
            let t = k as f64 * 1e-3;
            let pose = Pose {
                x_m: t,
                ..Pose::default()
            };
            if let Some(p) = l.sample(t, &pose) {
                arrivals.push((k, p.measured_at_s, p.pose.x_m));
            }
        }
        assert_eq!(arrivals.len(), 9);
        for (k, stamp, x) in arrivals {
            assert!(
                (k as f64 * 1e-3 - stamp - 0.010).abs() < 1e-9,
                "{k} {stamp}"
            );
            assert_eq!(x, stamp);
        }
    }

    #[test]
    fn wrap_angle_maps_to_minus_pi_pi() {
        for (a, w) in [
            (0.0, 0.0),
            (PI, PI),
            (-PI, PI),
            (3.0 * PI, PI),
            (7.0, 7.0 - 2.0 * PI),
        ] {
            assert!((wrap_angle(a) - w).abs() < 1e-12, "{a}");
        }
    }
}
