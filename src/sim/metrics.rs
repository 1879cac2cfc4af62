//! Figures of merit of a run, over the windows the scenario defines
//! (`shared/spec/reference-scenario.md`).

use serde::Serialize;

use super::Run;
use crate::config::MetricWindows;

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
    /// max |s1| over the steady-state window, backstepping laws [rad/s].
    pub ss_max_abs_s1_rad_s: Option<f64>,
    /// max |s2| over the steady-state window, backstepping laws [rad/s].
    pub ss_max_abs_s2_rad_s: Option<f64>,
    /// Total variation Σ(|Δτ_R| + |Δτ_L|) of the command over the steady-state window [N·m].
    pub ss_tv_tau_nm: f64,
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

    pub fn of(run: &Run, windows: &MetricWindows) -> Figures {
        let steady = || {
            run.samples.iter().filter(|s| {
                s.t_s >= windows.steady_from_s - 1e-9 && s.t_s <= windows.steady_to_s + 1e-9
            })
        };
        // NaN propagates: a run that blew up must not report a small figure.
        let max = |it: &mut dyn Iterator<Item = f64>| {
            it.fold(0.0_f64, |m, x| {
                if m.is_nan() || x.is_nan() {
                    f64::NAN
                } else {
                    m.max(x)
                }
            })
        };
        let count = steady().count().max(1) as f64;
        let has_s = run.law.has_velocity_error();
        let mut tv = 0.0;
        let mut previous: Option<nalgebra::Vector2<f64>> = None;
        for s in steady() {
            if let Some(p) = previous {
                tv += (s.torque_nm - p).abs().sum();
            }
            previous = Some(s.torque_nm);
        }
        let initial = || {
            run.samples
                .iter()
                .filter(|s| s.t_s <= windows.initial_to_s + 1e-9)
        };
        Figures {
            ss_max_abs_e1_m: max(&mut steady().map(|s| s.e_m[0].abs())),
            ss_max_abs_e2_m: max(&mut steady().map(|s| s.e_m[1].abs())),
            ss_max_norm_e_m: max(&mut steady().map(|s| s.e_m.norm())),
            ss_rms_e_m: (steady().map(|s| s.e_m.norm_squared()).sum::<f64>() / count).sqrt(),
            peak_tau_r_nm: max(&mut initial().map(|s| s.torque_nm[0].abs())),
            peak_tau_l_nm: max(&mut initial().map(|s| s.torque_nm[1].abs())),
            ss_max_abs_s1_rad_s: has_s.then(|| max(&mut steady().map(|s| s.s_rad_s[0].abs()))),
            ss_max_abs_s2_rad_s: has_s.then(|| max(&mut steady().map(|s| s.s_rad_s[1].abs()))),
            ss_tv_tau_nm: tv,
        }
    }
}
