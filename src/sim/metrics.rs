//! Figures of merit of a run, over the windows the scenario defines
//! (`shared/spec/reference-scenario.md`), and what the laws' learning and adaptation did.

use nalgebra::Vector2;
use serde::Serialize;

use super::{Run, Sample};
use crate::config::MetricWindows;
use crate::laws::LawKind;

/// The figures of one law on one scenario; `None` where a figure does not apply.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Figures {
    /// max |e1| over the steady-state window [m].
    pub ss_max_abs_e1_m: f64,
    /// max |e2| over the steady-state window [m].
    pub ss_max_abs_e2_m: f64,
    /// max ‖e‖ over the steady-state window [m].
    pub ss_max_norm_e_m: f64,
    /// RMS of ‖e‖ over the steady-state window [m].
    pub ss_rms_e_m: f64,
    /// Peak |τ_R| of the command over the initial window [N·m].
    pub peak_tau_r_nm: f64,
    /// Peak |τ_L| of the command over the initial window [N·m].
    pub peak_tau_l_nm: f64,
    /// Peak |τ_R| the law asked over the initial window, before its actuators' limit [N·m]: what
    /// "asks for large initial torques" compares (under a limit every law's command is clamped
    /// to the same value).
    pub peak_demand_r_nm: f64,
    pub peak_demand_l_nm: f64,
    /// max |s1| over the steady-state window, backstepping laws [rad/s].
    pub ss_max_abs_s1_rad_s: Option<f64>,
    /// max |s2| over the steady-state window, backstepping laws [rad/s].
    pub ss_max_abs_s2_rad_s: Option<f64>,
    /// Total variation Σ(|Δτ_R| + |Δτ_L|) of the command over the steady-state window [N·m].
    pub ss_tv_tau_nm: f64,
    /// rms(f̂ − f_true) / rms(f_true) over the steady-state window: how well the network has
    /// learned the function it stands for (`sim::truth`); 1 is a network that learned nothing.
    pub ss_net_nrmse: Option<f64>,
    /// The same against f_true + f_disturbance, everything the network's error signal drives
    /// it toward: a network with no robust term to leave τ_d to learns τ_d as well, and then
    /// reads badly against f_true alone (README, "What the networks learn").
    pub ss_net_nrmse_with_disturbance: Option<f64>,
    /// The largest adaptive robust gains reached, Γ̂ [m/s] and ϒ̂ [N·m] (ch. 4).
    pub max_gamma_hat_m_s: Option<f64>,
    pub max_upsilon_hat_nm: Option<f64>,
    /// Fraction of the run an adapted quantity sat on a projection bound [-].
    pub at_bound_fraction: f64,
    /// Fraction of the run the command was at the actuators' limit [-].
    pub saturated_fraction: f64,
}

impl Figures {
    /// Peak initial torque max(|τ_R|, |τ_L|) [N·m].
    pub fn peak_tau_nm(&self) -> f64 {
        self.peak_tau_r_nm.max(self.peak_tau_l_nm)
    }

    /// Steady-state max(|s1|, |s2|) [rad/s], for the laws that have s.
    pub fn ss_max_abs_s_rad_s(&self) -> Option<f64> {
        Some(self.ss_max_abs_s1_rad_s?.max(self.ss_max_abs_s2_rad_s?))
    }

    /// The figures of `law`'s `samples` over `windows`.
    pub fn of(law: LawKind, samples: &[Sample], windows: &MetricWindows) -> Figures {
        let steady = || {
            samples.iter().filter(|s| {
                s.t_s >= windows.steady_from_s - 1e-9 && s.t_s <= windows.steady_to_s + 1e-9
            })
        };
        let initial = || {
            samples
                .iter()
                .filter(|s| s.t_s <= windows.initial_to_s + 1e-9)
        };
        let count = steady().count() as f64;
        let has_s = law.has_velocity_error();
        // A run that ends before its steady window has no steady figures: NaN, not 0.
        let mut tv = if count > 0.0 { 0.0 } else { f64::NAN };
        for (a, b) in steady().zip(steady().skip(1)) {
            tv += (b.torque_nm - a.torque_nm).abs().sum();
        }
        let fraction = |p: &dyn Fn(&Sample) -> bool| {
            samples.iter().filter(|s| p(s)).count() as f64 / samples.len().max(1) as f64
        };
        let gain = |g: &dyn Fn(&Sample) -> Option<f64>| -> Option<f64> {
            samples.iter().filter_map(g).reduce(f64::max)
        };
        Figures {
            ss_max_abs_e1_m: max(steady().map(|s| s.e_m[0].abs())),
            ss_max_abs_e2_m: max(steady().map(|s| s.e_m[1].abs())),
            ss_max_norm_e_m: max(steady().map(|s| s.e_m.norm())),
            ss_rms_e_m: (steady().map(|s| s.e_m.norm_squared()).sum::<f64>() / count).sqrt(),
            peak_tau_r_nm: max(initial().map(|s| s.torque_nm[0].abs())),
            peak_tau_l_nm: max(initial().map(|s| s.torque_nm[1].abs())),
            peak_demand_r_nm: max(initial().map(|s| s.demand_nm[0].abs())),
            peak_demand_l_nm: max(initial().map(|s| s.demand_nm[1].abs())),
            ss_max_abs_s1_rad_s: has_s.then(|| max(steady().map(|s| s.s_rad_s[0].abs()))),
            ss_max_abs_s2_rad_s: has_s.then(|| max(steady().map(|s| s.s_rad_s[1].abs()))),
            ss_tv_tau_nm: tv,
            ss_net_nrmse: net_nrmse(steady(), |s| s.f_true),
            ss_net_nrmse_with_disturbance: net_nrmse(steady(), |s| s.f_true + s.f_disturbance),
            max_gamma_hat_m_s: gain(&|s| s.adaptation.gamma_hat_m_s),
            max_upsilon_hat_nm: gain(&|s| s.adaptation.upsilon_hat_nm),
            at_bound_fraction: fraction(&|s| s.adaptation.at_bound),
            saturated_fraction: fraction(&|s| s.saturated),
        }
    }
}

impl Run {
    /// [`Figures::of`] this run.
    pub fn figures(&self, windows: &MetricWindows) -> Figures {
        Figures::of(self.law, &self.samples, windows)
    }
}

/// The largest value; NaN propagates, so a run that blew up never reports a small figure.
/// NaN for no values (a window the run did not reach).
fn max(values: impl Iterator<Item = f64>) -> f64 {
    values
        .fold(None, |m: Option<f64>, x| match m {
            Some(m) if m.is_nan() || x.is_nan() => Some(f64::NAN),
            Some(m) => Some(m.max(x)),
            None => Some(x),
        })
        .unwrap_or(f64::NAN)
}

/// rms(f̂ − f) / rms(f) over the samples where both are known, f = `truth` of the sample;
/// None without a network.
fn net_nrmse<'a>(
    samples: impl Iterator<Item = &'a Sample>,
    truth: impl Fn(&Sample) -> Vector2<f64>,
) -> Option<f64> {
    let (mut err2, mut f2) = (0.0, 0.0);
    let mut any = false;
    for s in samples {
        let f = truth(s);
        if !f.iter().chain(s.f_hat.iter()).all(|v| v.is_finite()) {
            continue;
        }
        err2 += (s.f_hat - f).norm_squared();
        f2 += f.norm_squared();
        any = true;
    }
    any.then(|| (err2 / f2).sqrt())
}
