//! Angles on the bus: a single-turn angle (what an encoder frame or the pose's heading
//! carries, modulo 2π) wrapped for encoding and unwrapped back into a continuous one.

use std::f64::consts::{PI, TAU};

use super::MessagePlan;

/// `x` modulo 2π in [0, 2π).
pub fn wrap_two_pi(x: f64) -> f64 {
    let w = x.rem_euclid(TAU);
    if w >= TAU { 0.0 } else { w }
}

/// Turns a single-turn angle in [0, 2π) back into a continuous one (the change between two
/// samples is taken in (−π, π]); the first sample is taken in (−π, π].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AngleUnwrap {
    last: Option<(f64, f64)>,
}

impl AngleUnwrap {
    /// The continuous angle \[rad\] of the next wrapped sample.
    pub fn update(&mut self, wrapped: f64) -> f64 {
        let out = match self.last {
            None => {
                if wrapped > PI {
                    wrapped - TAU
                } else {
                    wrapped
                }
            }
            Some((w0, c0)) => {
                let mut d = wrapped - w0;
                if d > PI {
                    d -= TAU;
                } else if d <= -PI {
                    d += TAU;
                }
                c0 + d
            }
        };
        self.last = Some((wrapped, out));
        out
    }
}

/// A single-turn angle ready to encode: wrapped into [0, 2π); one just below 2π, which would
/// round up to the raw value 2^n (one past the last), goes out as 0.
pub fn single_turn(m: &MessagePlan, signal: usize, x: f64) -> f64 {
    let w = wrap_two_pi(x);
    match m.signals.get(signal) {
        Some(s) if s.to_raw(w) > s.raw_max => 0.0,
        _ => w,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwrap_follows_turns() {
        let mut u = AngleUnwrap::default();
        let mut x = 1.0_f64;
        let mut last = u.update(wrap_two_pi(x));
        for _ in 0..2000 {
            x += 0.01;
            last = u.update(wrap_two_pi(x));
        }
        assert!((last - x).abs() < 1e-9);
        let mut u = AngleUnwrap::default();
        assert!((u.update(wrap_two_pi(-0.001)) + 0.001).abs() < 1e-12);
    }
}
