//! The command filter of command-filtered backstepping (Farrell, Polycarpou, Sharma & Dong,
//! "Command filtered backstepping", IEEE TAC 54(6), 2009): a critically damped second-order
//! low-pass of natural frequency ω_f whose two states are the filtered command and its rate,
//!
//! ẍ_f = ω_f² (u − x_f) − 2ω_f ẋ_f,
//!
//! so the rate a law needs comes out of the filter instead of a backward difference (which
//! turns measurement noise σ into rate noise σ/dt). Discretized exactly for an input held
//! over each period (zero-order hold), so the filter is stable and accurate at any ω_f·dt.

use nalgebra::{Matrix2, Vector2};

/// Both channels (wheels) of a command filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CommandFilter {
    /// x⁺ = Φ x + Γ u per channel, x = [value, rate].
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    /// [value, rate] of each channel; None before the first input.
    state: Option<[Vector2<f64>; 2]>,
    /// Inputs taken since the start (saturating), and how many the rate needs to settle.
    inputs: u32,
    settle_inputs: u32,
}

/// The filtered command and its rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Filtered {
    pub value: Vector2<f64>,
    pub rate: Vector2<f64>,
}

/// The laws' command filters run at ω_f = `COMMAND_FILTER_RATIO`/dt. The rule, measured:
/// - with exact sensing ω_f·dt = 2 moves no figure of the shipped scenarios by more than 2 %
///   against the backward difference it replaces, while 1 lags v̇_c enough in the start
///   transient (hundreds of rad/s²) that ch. 4's ϒ̂ adapts to 2.4 instead of 1.5 and its peak
///   torques grow by a third, and 0.2 (a 10 ms lag) multiplies them by 2.4;
/// - at ω_f·dt = 2 the rate's noise is a backward difference's (σ√(ω_f³dt/4) = σ√2/dt), yet
///   under realistic sensing no lower ω_f improves any steady figure (0.5 and 0.2 leave
///   max‖e‖ and TV(τ) of ch3-bl within 1 %, and raise ch. 4's transient ϒ̂): what keeps noise
///   out of v̇_c is the kinematic layer's noise floor ([`noise_layer`](super::noise_layer)),
///   which bounds the noise in v_c itself.
pub(crate) const COMMAND_FILTER_RATIO: f64 = 2.0;

impl CommandFilter {
    /// The filter of the laws' rule for control period `dt_s`.
    pub(crate) fn for_period(dt_s: f64) -> CommandFilter {
        CommandFilter::new(COMMAND_FILTER_RATIO / dt_s, dt_s)
    }

    /// A filter of natural frequency `bandwidth_rad_s` run every `dt_s`.
    pub(crate) fn new(bandwidth_rad_s: f64, dt_s: f64) -> CommandFilter {
        let (w, h) = (bandwidth_rad_s, dt_s);
        let decay = (-w * h).exp();
        // e^{A h} for A = [0 1; −ω² −2ω] (double pole at −ω), and ∫₀ʰ e^{A s} ds · [0, ω²]ᵀ.
        let phi = decay * Matrix2::new(1.0 + w * h, h, -w * w * h, 1.0 - w * h);
        let gamma = Vector2::new(1.0 - decay * (1.0 + w * h), w * w * h * decay);
        CommandFilter {
            phi,
            gamma,
            state: None,
            inputs: 0,
            // The filter starts at rest (rate 0) on its first input: its rate has settled to
            // e^(−5) of its error after 5/ω.
            settle_inputs: 1 + (5.0 / (w * h)).ceil() as u32,
        }
    }

    /// Takes the command `u` of this period; returns the filtered command and its rate. The
    /// first input sets the filter at rest on it (rate 0, not measured).
    pub(crate) fn step(&mut self, u: &Vector2<f64>) -> Filtered {
        let [value, rate] = match self.state {
            None => [*u, Vector2::zeros()],
            Some([value, rate]) => {
                let mut next = [Vector2::zeros(); 2];
                for i in 0..2 {
                    let x = self.phi * Vector2::new(value[i], rate[i]) + self.gamma * u[i];
                    next[0][i] = x[0];
                    next[1][i] = x[1];
                }
                next
            }
        };
        self.state = Some([value, rate]);
        self.inputs = self.inputs.saturating_add(1);
        Filtered { value, rate }
    }

    /// Whether the next rate is a measured one: the filter has followed the command long
    /// enough for its start at rest to have died out.
    pub(crate) fn primed(&self) -> bool {
        self.inputs >= self.settle_inputs
    }

    pub(crate) fn reset(&mut self) {
        self.state = None;
        self.inputs = 0;
    }

    /// Visits the state as [inputs taken, value₁, value₂, rate₁, rate₂] (0 inputs: no state).
    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        let mut inputs = f64::from(self.inputs);
        let [mut value, mut rate] = self.state.unwrap_or([Vector2::zeros(); 2]);
        f(&mut inputs);
        value.iter_mut().for_each(&mut *f);
        rate.iter_mut().for_each(&mut *f);
        self.inputs = inputs as u32;
        self.state = (self.inputs > 0).then_some([value, rate]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_a_ramp_with_the_right_rate_and_a_lag_of_two_over_omega() {
        let (w, dt) = (50.0, 1e-3);
        let mut f = CommandFilter::new(w, dt);
        let mut last = f.step(&Vector2::zeros());
        for k in 1..=2000 {
            let t = k as f64 * dt;
            last = f.step(&Vector2::new(3.0 * t, -t));
        }
        // A critically damped second-order filter follows a ramp with lag 2/ω (the input is a
        // staircase held over each period: its rate at the instants is off by O(ω·dt)·1e-2).
        assert!((last.rate[0] - 3.0).abs() < 1e-3 && (last.rate[1] + 1.0).abs() < 1e-3);
        let lag_s = 2.0 - last.value[0] / 3.0;
        assert!((lag_s - 2.0 / w).abs() < 1e-3, "lag {lag_s}");
    }
}
