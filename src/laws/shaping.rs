//! Small nonlinearities shared by the laws, each with its rule at zero written down.

use nalgebra::Vector2;

/// sign(x) with sign(0) = 0 (unlike `f64::signum`, which returns 1 for +0.0).
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// sig^ρ(s) = [|s1|^ρ sign(s1), |s2|^ρ sign(s2)]ᵀ (4.12); `powf` only ever sees |s| ≥ 0,
/// and sig^ρ(0) = 0. The laws use its implicit form ([`implicit_sig_pow`]); this explicit one
/// is the definition the tests check that against.
#[cfg(test)]
pub(crate) fn sig_pow(s: &Vector2<f64>, rho: f64) -> Vector2<f64> {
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
pub(crate) fn unit_vector(x: &Vector2<f64>, delta: f64) -> Vector2<f64> {
    let denom = x.norm() + delta;
    if denom > 0.0 {
        x / denom
    } else {
        Vector2::zeros()
    }
}

/// Clamps each component to ±limit [N·m] when a limit is set.
pub(crate) fn saturate(torque_nm: Vector2<f64>, limit_nm: Option<f64>) -> Vector2<f64> {
    match limit_nm {
        Some(l) => torque_nm.map(|t| t.clamp(-l, l)),
        None => torque_nm,
    }
}

/// The actuators' view of a command: clamped to ±limit, and whether the limit was reached.
/// While it is, the laws freeze their integrators and adaptive laws (conditional
/// integration, Åström & Hägglund, *PID Controllers*, 2nd ed., 1995, §3.5): what the
/// wheels cannot deliver must not be integrated into a command that would later overshoot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Limited {
    pub torque_nm: Vector2<f64>,
    pub saturated: bool,
}

pub(crate) fn limit(torque_nm: Vector2<f64>, limit_nm: Option<f64>) -> Limited {
    let clamped = saturate(torque_nm, limit_nm);
    Limited {
        saturated: clamped != torque_nm,
        torque_nm: clamped,
    }
}

/// The compact set the networks learn on, in scaled inputs (every input is scaled so that ±1 is
/// the scenario's peak motion): |x_i| ≤ 1.5. A network approximates its function on a compact
/// set only (the universal-approximation argument of Lewis et al. 1996 and Ge, Lee & Harris,
/// *Adaptive Neural Network Control of Robotic Manipulators*, 1998, holds on one), so its
/// weights are not tuned while the input is outside: there the robust term and the gains
/// carry the loop, and a start far from the target (v̇_c of hundreds of rad/s²) teaches the
/// network nothing it would have to unlearn.
pub(crate) const NET_DOMAIN: f64 = 1.5;

/// Whether every scaled input lies in [`NET_DOMAIN`].
pub(crate) fn in_net_domain(x: &[f64]) -> bool {
    x.iter().all(|v| v.abs() <= NET_DOMAIN)
}

/// The rule every sampled boundary layer follows: a unit-vector term G·x/(‖x‖ + δ) is, inside
/// its layer, a linear gain G/δ, which a loop sampled every dt with plant gain 1/J follows
/// without chatter while (G/δ)·dt/J ≤ `ratio` (the zero-order-hold limit is 2). So a layer is
/// never thinner than G·dt/(J·ratio): the configured layer holds at the reference 1 kHz and
/// widens by itself at slower control rates and larger gains.
///
/// The dynamic level uses [`SAMPLED_GAIN_RATIO`] = 1. The kinematic level (plant: an
/// integrator, J = 1) uses [`KINEMATIC_GAIN_RATIO`] = 1/2: its gain reaches the dynamic level
/// once more through v̇_c, which the networks of ch. 3 and ch. 4 learn to compensate one
/// period late (measured: at 1 the learned M v̇_c feedback destabilizes the loop on the
/// figure-eight; at 1/2 it does not).
pub(crate) const SAMPLED_GAIN_RATIO: f64 = 1.0;
pub(crate) const KINEMATIC_GAIN_RATIO: f64 = 0.5;

/// Dead zones and layers sized to a measurement's noise cover this many standard deviations:
/// a noise vector of standard deviation σ exceeds 3σ with probability e^(−9) ≈ 1e-4 (χ² with 2
/// degrees of freedom), so an adaptive gain whose dead zone is 3σ wide integrates noise in one
/// step of 10⁴ instead of every step (Ioannou & Sun, *Robust Adaptive Control*, 1996, §8.5.4:
/// a dead zone must cover the noise level, not only the sampling residual).
pub(crate) const NOISE_ZONE: f64 = 3.0;

/// max(δ, G·dt/(J·ratio)) for gain `gain`, period `dt_s` and plant gain 1/`inertia`.
pub(crate) fn sampled_layer(layer: f64, gain: f64, dt_s: f64, inertia: f64, ratio: f64) -> f64 {
    layer.max(gain * dt_s / (inertia * ratio))
}

/// The implicit (backward-Euler) discretization of sig^ρ in −K sig^ρ(s) (4.12): the term is
/// evaluated at the next sample s⁺ the nominal loop J ṡ = −K sig^ρ(s) reaches,
///
/// s⁺ + c sig^ρ(s⁺) = s,   c = K dt / J,
///
/// solved per component (it has exactly one root, of the sign of s), and sig^ρ(s⁺) returned.
/// Explicit sampling of sig^ρ, whose slope is infinite at 0, gives a limit cycle of amplitude
/// about (c)^(1/(1−ρ)) with torque jumps of K·c^(ρ/(1−ρ)); the implicit form converges to 0
/// in finite time without it (Polyakov, Efimov & Brogliato, "Consistent discretization of
/// finite-time and fixed-time stable systems", SIAM J. Control Optim. 57(1), 2019; Acary &
/// Brogliato, Syst. Control Lett. 59, 2010, for the sign function). Far from 0 it equals the
/// explicit sig^ρ(s) to O(c).
pub(crate) fn implicit_sig_pow(s: &Vector2<f64>, rho: f64, c: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(
        implicit_sig_pow1(s[0], rho, c[0]),
        implicit_sig_pow1(s[1], rho, c[1]),
    )
}

/// [`implicit_sig_pow`] with a linear layer of half-width `layer` ≥ 0 around 0: inside it
/// sig^ρ is replaced by s·δ^(ρ−1) (continuous at |s| = δ), whose slope is finite. Without the
/// layer the implicit term's gain near 0 is J/dt, dead-beat: it hands every bit of
/// measurement noise in s to the torque. With a noisy measurement the layer covers the noise
/// ([`NOISE_ZONE`] standard deviations), so the finite-time convergence of (4.12) holds down to
/// the layer, and inside it the convergence is exponential (rate K δ^(ρ−1)/J): the price of
/// not differentiating noise. δ = 0 is [`implicit_sig_pow`] exactly.
pub(crate) fn implicit_sig_pow_layered(
    s: &Vector2<f64>,
    rho: f64,
    c: &Vector2<f64>,
    layer: f64,
) -> Vector2<f64> {
    if layer <= 0.0 {
        return implicit_sig_pow(s, rho, c);
    }
    let slope = layer.powf(rho - 1.0); // of the linear part, on s⁺
    let one = |s: f64, c: f64| {
        // s⁺ inside the layer: s⁺ + c·slope·s⁺ = s.
        if s.abs() <= layer * (1.0 + c * slope) {
            slope * s / (1.0 + c * slope)
        } else {
            implicit_sig_pow1(s, rho, c)
        }
    };
    Vector2::new(one(s[0], c[0]), one(s[1], c[1]))
}

/// One component: u = |s⁺|^ρ solves g(u) = u^(1/ρ) + c·u − |s| = 0. g is convex and
/// increasing on u ≥ 0, so Newton's method started above the root (both |s|^ρ and |s|/c are)
/// decreases monotonically onto it.
fn implicit_sig_pow1(s: f64, rho: f64, c: f64) -> f64 {
    let a = s.abs();
    if a == 0.0 || !a.is_finite() {
        return if a.is_finite() { 0.0 } else { s };
    }
    let p = 1.0 / rho;
    let mut u = if c > 0.0 {
        a.powf(rho).min(a / c)
    } else {
        a.powf(rho)
    };
    for _ in 0..MAX_NEWTON {
        let up = u.powf(p - 1.0);
        let g = up * u + c * u - a;
        let step = g / (p * up + c);
        let next = (u - step).max(0.0);
        let done = (u - next).abs() <= 1e-14 * u;
        u = next;
        if done {
            break;
        }
    }
    u * sign(s)
}

/// Newton steps of [`implicit_sig_pow`]; it converges in 3–6 from its starting point.
const MAX_NEWTON: usize = 30;

/// Backward difference of a sampled signal, zero on the first sample and after a reset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Differentiator {
    previous: Option<Vector2<f64>>,
}

impl Differentiator {
    /// (x_k − x_{k−1})/dt, or `first` when there is no previous sample.
    pub(crate) fn rate(&mut self, x: Vector2<f64>, dt_s: f64, first: Vector2<f64>) -> Vector2<f64> {
        let rate = match self.previous {
            Some(prev) => (x - prev) / dt_s,
            None => first,
        };
        self.previous = Some(x);
        rate
    }

    /// Whether a previous sample exists, so the next rate is a measured one.
    pub(crate) fn primed(&self) -> bool {
        self.previous.is_some()
    }

    pub(crate) fn reset(&mut self) {
        self.previous = None;
    }

    /// Visits the state as [has-previous flag (0 or 1), x1, x2].
    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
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
    fn implicit_sig_pow_solves_its_equation_and_matches_explicit_far_from_zero() {
        for (s, rho, c) in [
            (40.0, 0.5, 0.1),
            (-3e-3, 0.5, 0.1),
            (0.7, 0.3, 0.02),
            (1e-9, 0.8, 1.0),
        ] {
            let w = implicit_sig_pow1(s, rho, c);
            let s_next = w.abs().powf(1.0 / rho) * sign(w);
            assert!(
                (s_next + c * w - s).abs() <= 1e-12 * s.abs().max(1.0),
                "{s} {rho} {c}"
            );
            assert_eq!(sign(w), sign(s));
        }
        // Far from 0 the implicit term is the explicit one to O(c).
        let w = implicit_sig_pow1(40.0, 0.5, 0.1);
        assert!((w - 40f64.sqrt()).abs() / 40f64.sqrt() < 0.01);
        assert_eq!(implicit_sig_pow1(0.0, 0.5, 0.1), 0.0);
    }

    #[test]
    fn limit_says_when_it_clamps() {
        let l = limit(Vector2::new(3.0, -1.0), Some(2.0));
        assert!(l.saturated && l.torque_nm == Vector2::new(2.0, -1.0));
        assert!(!limit(Vector2::new(3.0, -1.0), None).saturated);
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
