//! Incremental wheel encoders and the drive's speed estimate from their count.
//!
//! The count is floor(φ N / 2π) for N counts per revolution (quadrature: 4× the line count).
//! The drive reports the count as an angle and estimates speed from it in one of two ways
//! drives use: the count difference over a window (M method), or a tracking loop on the count
//! (ODrive's PLL: pos += dt·vel; δ = count − pos; pos += dt·kp·δ; vel += dt·ki·δ, with
//! kp = 2·bandwidth, ki = kp²/4, a critically damped second-order loop).

use std::f64::consts::TAU;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::schedule::Schedule;

/// The wheel encoders of both drives and how the drives estimate speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Counts per wheel revolution, every quadrature edge counted (4× the line count).
    pub counts_per_rev: u32,
    /// How often the drive samples the count and updates its speed estimate \[Hz\].
    pub rate_hz: f64,
    /// The drive's speed estimate.
    pub speed: SpeedEstimate,
}

/// How a drive turns its count into a speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SpeedEstimate {
    /// M method: the count difference over the last `window_s` (one sample: Δcount/dt).
    Window {
        /// The window's length \[s\].
        window_s: f64,
    },
    /// A phase-locked tracking loop on the count of bandwidth `bandwidth_rad_s` (ODrive's
    /// `encoder.config.bandwidth`); the discrete loop needs bandwidth·dt ≤ 1/2.
    Pll {
        /// The loop's bandwidth [rad/s].
        bandwidth_rad_s: f64,
    },
}

/// The longest M-method window, in samples.
pub(crate) const MAX_WINDOW_SAMPLES: usize = 1000;

impl EncoderConfig {
    /// The angle one count stands for \[rad\].
    pub fn count_rad(&self) -> f64 {
        TAU / f64::from(self.counts_per_rev)
    }

    /// The count nearest to `angle_rad`, as an angle (count·2π/N, as [`EncoderSample`] has it):
    /// what a drive's report of its count reads back as once converted to a wheel angle, its
    /// units' rounding undone (a zero count as +0, whatever the sign of the report).
    pub fn count_angle_rad(&self, angle_rad: f64) -> f64 {
        (angle_rad / self.count_rad()).round() * self.count_rad() + 0.0
    }

    /// The M method's window in samples (≥ 1).
    pub(crate) fn window_samples(&self, window_s: f64) -> usize {
        ((window_s * self.rate_hz).round() as usize).max(1)
    }
}

/// One encoder reading of both wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderSample {
    /// When the drives sampled the count \[s\].
    pub t_s: f64,
    /// The count as an angle, count·2π/N \[rad\] (right, left).
    pub angle_rad: Vector2<f64>,
    /// The drives' speed estimates [rad/s] (right, left).
    pub speed_rad_s: Vector2<f64>,
}

/// Both wheels' encoders with their drives' speed estimators.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Encoders {
    config: EncoderConfig,
    schedule: Schedule,
    wheels: [Wheel; 2],
}

/// One wheel: its last counts (the M method's window, oldest first, as a ring) or its PLL.
#[derive(Debug, Clone, PartialEq)]
struct Wheel {
    /// Ring of the last `window + 1` counts and the instants they were read at \[s\]; `head`
    /// is the oldest.
    counts: Vec<f64>,
    times_s: Vec<f64>,
    head: usize,
    /// PLL position [counts] and speed [counts/s], and the instant of its last update \[s\].
    pll_pos: f64,
    pll_vel: f64,
    pll_t_s: f64,
}

impl Encoders {
    /// Encoders on wheels that start at `angle_rad`.
    pub(crate) fn new(config: EncoderConfig, angle_rad: [f64; 2]) -> Encoders {
        let ring = match config.speed {
            SpeedEstimate::Window { window_s } => config.window_samples(window_s) + 1,
            SpeedEstimate::Pll { .. } => 1,
        };
        // At rest before the start, read every period (what the first window spans).
        let period_s = 1.0 / config.rate_hz;
        let wheel = |phi: f64| {
            let count = (phi / config.count_rad()).floor();
            Wheel {
                counts: vec![count; ring],
                times_s: (0..ring)
                    .map(|k| (k as f64 - ring as f64) * period_s)
                    .collect(),
                head: 0,
                pll_pos: count,
                pll_vel: 0.0,
                pll_t_s: -period_s,
            }
        };
        Encoders {
            config,
            schedule: Schedule::new(config.rate_hz),
            wheels: [wheel(angle_rad[0]), wheel(angle_rad[1])],
        }
    }

    /// The reading at `t_s` of wheels at `angle_rad`, if one is due.
    pub(crate) fn sample(&mut self, t_s: f64, angle_rad: &Vector2<f64>) -> Option<EncoderSample> {
        if !self.schedule.due(t_s) {
            return None;
        }
        let q = self.config.count_rad();
        let mut out = EncoderSample {
            t_s,
            angle_rad: Vector2::zeros(),
            speed_rad_s: Vector2::zeros(),
        };
        for (i, wheel) in self.wheels.iter_mut().enumerate() {
            let count = (angle_rad[i] / q).floor();
            let counts_s = match self.config.speed {
                SpeedEstimate::Window { .. } => wheel.window_rate(count, t_s),
                SpeedEstimate::Pll { bandwidth_rad_s } => wheel.pll(count, bandwidth_rad_s, t_s),
            };
            out.angle_rad[i] = count * q;
            out.speed_rad_s[i] = counts_s * q;
        }
        Some(out)
    }

    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.schedule.visit_state(f);
        for w in &mut self.wheels {
            w.counts.iter_mut().for_each(&mut *f);
            w.times_s.iter_mut().for_each(&mut *f);
            let mut head = w.head as f64;
            f(&mut head);
            w.head = (head as usize).min(w.counts.len() - 1);
            f(&mut w.pll_pos);
            f(&mut w.pll_vel);
            f(&mut w.pll_t_s);
        }
    }
}

impl Wheel {
    /// M method: (count − count `window` samples ago) over the time between the two readings
    /// [counts/s]. Sampled on the control instants, a rate that does not divide the control
    /// rate reads the count with up to one period of jitter: dividing by the time that really
    /// passed keeps each estimate right (a drive on its own clock divides by its own period).
    fn window_rate(&mut self, count: f64, t_s: f64) -> f64 {
        // The ring holds the last window + 1 readings: the newest overwrites the oldest, and
        // the slot after it is then the reading `window` samples ago.
        self.counts[self.head] = count;
        self.times_s[self.head] = t_s;
        self.head = (self.head + 1) % self.counts.len();
        (count - self.counts[self.head]) / (t_s - self.times_s[self.head])
    }

    /// One update of the tracking loop over the time since its last one [counts/s].
    fn pll(&mut self, count: f64, bandwidth_rad_s: f64, t_s: f64) -> f64 {
        let dt_s = t_s - self.pll_t_s;
        self.pll_t_s = t_s;
        let kp = 2.0 * bandwidth_rad_s;
        let ki = 0.25 * kp * kp;
        self.pll_pos += dt_s * self.pll_vel;
        let delta = count - self.pll_pos;
        self.pll_pos += dt_s * kp * delta;
        self.pll_vel += dt_s * ki * delta;
        self.pll_vel
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(speed: SpeedEstimate) -> EncoderConfig {
        EncoderConfig {
            counts_per_rev: 4096,
            rate_hz: 1000.0,
            speed,
        }
    }

    #[test]
    fn count_is_the_floor_of_the_angle() {
        let c = config(SpeedEstimate::Window { window_s: 0.001 });
        let q = c.count_rad();
        let mut e = Encoders::new(c, [0.0, 0.0]);
        let s = e.sample(0.0, &Vector2::new(2.5 * q, -0.5 * q)).unwrap();
        assert_eq!(s.angle_rad, Vector2::new(2.0 * q, -q));
    }

    #[test]
    fn a_count_read_back_from_a_rounded_angle_is_the_count_bit_for_bit() {
        let c = config(SpeedEstimate::Window { window_s: 0.001 });
        let q = c.count_rad();
        let mut e = Encoders::new(c, [0.0, 0.0]);
        for k in 0..2000 {
            let phi = 0.0137 * k as f64 - 3.0;
            let s = e.sample(k as f64 * 1e-3, &Vector2::new(phi, -phi)).unwrap();
            // A report in other units (a 16-bit single turn, motor increments) and back.
            let reported = (s.angle_rad[0] / q * 16.0).round() / 16.0 * q * (1.0 + 1e-13);
            assert_eq!(
                c.count_angle_rad(reported).to_bits(),
                s.angle_rad[0].to_bits()
            );
            assert_eq!(
                c.count_angle_rad(s.angle_rad[1]).to_bits(),
                s.angle_rad[1].to_bits()
            );
        }
    }

    #[test]
    fn window_speed_is_the_count_difference_over_the_window() {
        let c = config(SpeedEstimate::Window { window_s: 0.004 });
        let q = c.count_rad();
        let mut e = Encoders::new(c, [0.0, 0.0]);
        // 1 count per ms: after the window has filled, 1000 counts/s exactly.
        let mut last = Vector2::zeros();
        for k in 0..10 {
            let phi = (k as f64 + 0.5) * q;
            last = e
                .sample(k as f64 * 1e-3, &Vector2::new(phi, -phi))
                .unwrap()
                .speed_rad_s;
        }
        assert!((last[0] - 1000.0 * q).abs() < 1e-9 && (last[1] + 1000.0 * q).abs() < 1e-9);
    }

    #[test]
    fn pll_locks_onto_a_constant_speed() {
        let c = config(SpeedEstimate::Pll {
            bandwidth_rad_s: 200.0,
        });
        let mut e = Encoders::new(c, [0.0, 0.0]);
        let speed = 6.0;
        let mut last = Vector2::zeros();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            last = e
                .sample(t, &Vector2::new(speed * t, 0.0))
                .unwrap()
                .speed_rad_s;
        }
        // Quantization leaves a ripple (well under q·bandwidth); the mean is the speed.
        assert!((last[0] - speed).abs() < 0.5, "{last}");
        assert_eq!(last[1], 0.0);
    }
}
