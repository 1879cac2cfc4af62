//! Small nonlinearities shared by the laws, each with its rule at zero written down.

use nalgebra::Vector2;

/// sign(x) with sign(0) = 0 (unlike `f64::signum`, which returns 1 for +0.0).
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// sig^ρ(s) = [|s1|^ρ sign(s1), |s2|^ρ sign(s2)]ᵀ (4.12); `powf` only ever sees |s| ≥ 0,
/// and sig^ρ(0) = 0.
pub fn sig_pow(s: &Vector2<f64>, rho: f64) -> Vector2<f64> {
    s.map(|x| {
        if x == 0.0 {
            0.0
        } else {
            x.abs().powf(rho) * sign(x)
        }
    })
}

/// The unit-vector term x/‖x‖ of (3.10), (3.25), (4.7), (4.16), smoothed by a boundary layer
/// δ ≥ 0 as x/(‖x‖ + δ) (Slotine & Li). Rule: where ‖x‖ + δ = 0 (x = 0 with δ = 0) the result is
/// 0, as sign(0) = 0.
pub fn unit_vector(x: &Vector2<f64>, delta: f64) -> Vector2<f64> {
    let denom = x.norm() + delta;
    if denom > 0.0 {
        x / denom
    } else {
        Vector2::zeros()
    }
}

/// Clamps each component to ±limit [N·m] when a limit is set.
pub fn saturate(torque_nm: Vector2<f64>, limit_nm: Option<f64>) -> Vector2<f64> {
    match limit_nm {
        Some(l) => torque_nm.map(|t| t.clamp(-l, l)),
        None => torque_nm,
    }
}

/// Backward difference of a sampled signal, zero on the first sample and after a reset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Differentiator {
    previous: Option<Vector2<f64>>,
}

impl Differentiator {
    /// (x_k − x_{k−1})/dt, or `first` when there is no previous sample.
    pub fn rate(&mut self, x: Vector2<f64>, dt_s: f64, first: Vector2<f64>) -> Vector2<f64> {
        let rate = match self.previous {
            Some(prev) => (x - prev) / dt_s,
            None => first,
        };
        self.previous = Some(x);
        rate
    }

    pub fn reset(&mut self) {
        self.previous = None;
    }

    /// Visits the state as [has-previous flag (0 or 1), x1, x2].
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        let mut flag = if self.previous.is_some() { 1.0 } else { 0.0 };
        let mut x = self.previous.unwrap_or_else(Vector2::zeros);
        f(&mut flag);
        f(&mut x[0]);
        f(&mut x[1]);
        self.previous = (flag != 0.0).then_some(x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(3.0), 1.0);
        assert_eq!(sign(-1e-300), -1.0);
    }

    #[test]
    fn sig_pow_is_odd_and_finite() {
        let s = Vector2::new(-4.0, 0.0);
        let y = sig_pow(&s, 0.5);
        assert_eq!(y, Vector2::new(-2.0, 0.0));
        assert!(
            sig_pow(&Vector2::new(-0.0, 1e-300), 0.3)
                .iter()
                .all(|v| v.is_finite())
        );
    }

    #[test]
    fn unit_vector_guards_zero() {
        assert_eq!(unit_vector(&Vector2::zeros(), 0.0), Vector2::zeros());
        let u = unit_vector(&Vector2::new(3.0, 4.0), 0.0);
        assert!((u.norm() - 1.0).abs() < 1e-15);
        let smooth = unit_vector(&Vector2::new(3.0, 4.0), 5.0);
        assert!((smooth.norm() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn saturation_clamps_each_wheel() {
        let t = saturate(Vector2::new(30.0, -25.0), Some(20.0));
        assert_eq!(t, Vector2::new(20.0, -20.0));
        assert_eq!(
            saturate(Vector2::new(30.0, -25.0), None),
            Vector2::new(30.0, -25.0)
        );
    }
}
