//! Seeded, deterministic noise: one stream per sensor, so declaring a further sensor does not
//! move the noise the others draw, and the same seed gives the same bits on every face.

use crate::nets::{SplitMix64, fnv1a};

/// Standard normal numbers from SplitMix64 by the Box–Muller transform (Box & Muller, "A note
/// on the generation of random normal deviates", Ann. Math. Stat. 29(2), 1958): each draw
/// takes two uniforms and keeps the cosine branch only, so the stream's state is one u64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Gaussian {
    rng: SplitMix64,
}

impl Gaussian {
    /// The stream of `sensor` (its name) under `seed`.
    pub(crate) fn new(seed: u64, sensor: &str) -> Gaussian {
        let name = fnv1a(sensor);
        let mut mix = SplitMix64::new(seed ^ name);
        Gaussian {
            rng: SplitMix64::new(mix.next_u64()),
        }
    }

    /// One N(0, 1) number.
    pub(crate) fn standard(&mut self) -> f64 {
        let u1 = 1.0 - self.rng.next_f64(); // (0, 1]: ln never sees 0
        let u2 = self.rng.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// One uniform number in [0, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        self.rng.next_f64()
    }

    /// Visits the generator's state as two exact halves (an f64 holds 53 bits, not 64).
    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        visit_u64(&mut self.rng.0, f);
    }
}

/// Visits a u64 as its high and low 32-bit halves, each an exact f64.
pub(crate) fn visit_u64(x: &mut u64, f: &mut dyn FnMut(&mut f64)) {
    let mut hi = (*x >> 32) as f64;
    let mut lo = (*x & 0xFFFF_FFFF) as f64;
    f(&mut hi);
    f(&mut lo);
    *x = ((hi as u64 & 0xFFFF_FFFF) << 32) | (lo as u64 & 0xFFFF_FFFF);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_are_standard_and_streams_differ() {
        let mut g = Gaussian::new(7, "gyro");
        let n = 200_000;
        let (mut sum, mut sum2, mut sum4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = g.standard();
            sum += z;
            sum2 += z * z;
            sum4 += z * z * z * z;
        }
        let n = f64::from(n);
        assert!((sum / n).abs() < 0.01, "mean {}", sum / n);
        assert!((sum2 / n - 1.0).abs() < 0.015, "variance {}", sum2 / n);
        assert!((sum4 / n - 3.0).abs() < 0.1, "kurtosis {}", sum4 / n);
        let (mut a, mut b) = (Gaussian::new(7, "gyro"), Gaussian::new(7, "pose"));
        assert_ne!(a.standard(), b.standard());
        assert_eq!(
            Gaussian::new(7, "gyro").standard(),
            Gaussian::new(7, "gyro").standard()
        );
    }

    #[test]
    fn state_round_trips_through_f64_halves() {
        let mut x = 0xFEDC_BA98_7654_3210u64;
        let mut saved = Vec::new();
        visit_u64(&mut x, &mut |v| saved.push(*v));
        let mut y = 0;
        let mut it = saved.iter();
        visit_u64(&mut y, &mut |v| *v = *it.next().unwrap());
        assert_eq!(y, 0xFEDC_BA98_7654_3210);
    }
}
