//! Figures of merit of a run, over the windows the scenario defines
//! (`shared/spec/reference-scenario.md`), and what the laws' learning and adaptation did.

use nalgebra::Vector2;
use serde::Serialize;

use super::sample::Sample;
use crate::config::MetricWindows;
use crate::laws::LawKind;

/// The figures of one law on one scenario; `None` where a figure does not apply.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Figures {
    /// max |e1| over the steady-state window \[m\].
    pub ss_max_abs_e1_m: f64,
    /// max |e2| over the steady-state window \[m\].
    pub ss_max_abs_e2_m: f64,
    /// max ‖e‖ over the steady-state window \[m\].
    pub ss_max_norm_e_m: f64,
    /// RMS of ‖e‖ over the steady-state window \[m\].
    pub ss_rms_e_m: f64,
    /// Peak |τ_R| of the command over the initial window [N·m].
    pub peak_tau_r_nm: f64,
    /// Peak |τ_L| of the command over the initial window [N·m].
    pub peak_tau_l_nm: f64,
    /// Peak |τ_R| the law asked over the initial window, before its actuators' limit [N·m]: what
    /// "asks for large initial torques" compares (under a limit every law's command is clamped
    /// to the same value).
    pub peak_demand_r_nm: f64,
    /// Peak |τ_L| the law asked over the initial window, as above [N·m].
    pub peak_demand_l_nm: f64,
    /// max |s1| over the steady-state window, backstepping laws [rad/s].
    pub ss_max_abs_s1_rad_s: Option<f64>,
    /// max |s2| over the steady-state window, backstepping laws [rad/s].
    pub ss_max_abs_s2_rad_s: Option<f64>,
    /// Total variation Σ(|Δτ_R| + |Δτ_L|) of the command over the steady-state window [N·m].
    pub ss_tv_tau_nm: f64,
    /// Peak |τ| of the command over the steady-state window, both wheels [N·m].
    pub ss_max_abs_tau_nm: f64,
    /// Fraction of the steady-state steps in which the law's network learned [-]: it learns
    /// only on its compact set, unsaturated, on measured rates, and noise can take it out.
    pub ss_learning_fraction: Option<f64>,
    /// rms(f̂ − f_true) / rms(f_true) over the steady-state window: how well the network has
    /// learned the function it stands for (`sim::truth`); 1 is a network that learned nothing.
    pub ss_net_nrmse: Option<f64>,
    /// The same against f_true + f_disturbance, everything the network's error signal drives
    /// it toward: a network with no robust term to leave τ_d to learns τ_d as well, and then
    /// reads badly against f_true alone (docs/figures.md, "What the networks learn").
    pub ss_net_nrmse_with_disturbance: Option<f64>,
    /// The largest adaptive robust gains reached, Γ̂ [m/s] and ϒ̂ [N·m] (ch. 4).
    pub max_gamma_hat_m_s: Option<f64>,
    /// The largest ϒ̂ reached [N·m] (ch. 4).
    pub max_upsilon_hat_nm: Option<f64>,
    /// Fraction of the run an adapted quantity sat on a projection bound [-].
    pub at_bound_fraction: f64,
    /// Fraction of the run the command was at the actuators' limit [-].
    pub saturated_fraction: f64,
    /// Relative growth over the last third of the run, (x(T) − x(2T/3))/x(2T/3), of the
    /// adaptive gains Γ̂, ϒ̂ (ch. 4) and of the network's weight norm: an adaptation that has
    /// settled grows by ~0; one that integrates noise keeps growing.
    pub gamma_hat_growth: Option<f64>,
    /// The same growth of ϒ̂ (ch. 4) [-].
    pub upsilon_hat_growth: Option<f64>,
    /// The same growth of the network's weight norm [-].
    pub weight_norm_growth: Option<f64>,
    /// How well the estimator did, when one ran.
    #[serde(flatten)]
    pub estimator: Option<EstimatorFigures>,
}

/// The estimator against the truth over the steady-state window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimatorFigures {
    /// RMS of the position error ‖p̂_M − p_M‖ \[m\].
    pub est_position_rms_m: f64,
    /// RMS of the heading error \[rad\].
    pub est_heading_rms_rad: f64,
    /// RMS of the wheel-speed error, both wheels [rad/s].
    pub est_wheel_speed_rms_rad_s: f64,
    /// rms(slip estimate − slip)/rms(slip) over γ̇_R, γ̇_L, η̇ together [-].
    pub est_slip_nrmse: f64,
    /// RMS of the gyro-bias error [rad/s].
    pub est_gyro_bias_rms_rad_s: f64,
    /// Mean normalized estimation error squared of the pose filter (7 degrees of freedom:
    /// 7 for a filter whose covariance is honest).
    pub est_mean_nees: f64,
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
            ss_max_abs_tau_nm: max(steady().map(|s| s.torque_nm.abs().max())),
            ss_learning_fraction: law_has_net(samples)
                .then(|| steady().filter(|s| s.learned).count() as f64 / count),
            ss_net_nrmse: net_nrmse(steady(), |s| s.f_true),
            ss_net_nrmse_with_disturbance: net_nrmse(steady(), |s| s.f_true + s.f_disturbance),
            max_gamma_hat_m_s: gain(&|s| s.adaptation.gamma_hat_m_s),
            max_upsilon_hat_nm: gain(&|s| s.adaptation.upsilon_hat_nm),
            at_bound_fraction: fraction(&|s| s.adaptation.at_bound),
            saturated_fraction: fraction(&|s| s.saturated),
            gamma_hat_growth: last_third_growth(samples, |s| s.adaptation.gamma_hat_m_s),
            upsilon_hat_growth: last_third_growth(samples, |s| s.adaptation.upsilon_hat_nm),
            weight_norm_growth: last_third_growth(samples, |s| s.adaptation.weight_norm),
            estimator: EstimatorFigures::of(steady()),
        }
    }
}

/// Whether the run's law has a network (its samples carry f̂).
fn law_has_net(samples: &[Sample]) -> bool {
    samples
        .iter()
        .any(|s| s.f_hat.iter().all(|v| v.is_finite()))
}

/// (x(T) − x(2T/3))/x(2T/3) of the quantity `of` over the run; None where it does not apply.
/// A quantity that starts the last third at 0 is measured against its end value instead
/// (a growth from 0 is 100 %, none is 0), so the figure stays finite.
fn last_third_growth(samples: &[Sample], of: impl Fn(&Sample) -> Option<f64>) -> Option<f64> {
    let end = samples.last()?;
    let t_mark = end.t_s * 2.0 / 3.0;
    let mark = samples.iter().find(|s| s.t_s >= t_mark - 1e-9)?;
    let (x0, x1) = (of(mark)?, of(end)?);
    let scale = if x0 != 0.0 { x0.abs() } else { x1.abs() };
    Some(if scale > 0.0 { (x1 - x0) / scale } else { 0.0 })
}

impl EstimatorFigures {
    fn of<'a>(steady: impl Iterator<Item = &'a Sample>) -> Option<EstimatorFigures> {
        let (mut n, mut pos2, mut head2, mut speed2, mut slip_err2, mut slip2, mut bias2) =
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut nees = 0.0;
        for s in steady {
            let Some(e) = &s.estimate else { continue };
            n += 1.0;
            pos2 += (e.pose.x_m - s.pose.x_m).powi(2) + (e.pose.y_m - s.pose.y_m).powi(2);
            head2 += crate::sensors::wrap_angle(e.pose.theta_rad - s.pose.theta_rad).powi(2);
            speed2 += (e.wheel_speed_rad_s - s.wheel_speed_rad_s).norm_squared() / 2.0;
            slip_err2 += (e.slip_m_s - e.true_slip_m_s).norm_squared();
            slip2 += e.true_slip_m_s.norm_squared();
            bias2 += (e.gyro_bias_rad_s - e.true_gyro_bias_rad_s).powi(2);
            nees += e.nees;
        }
        (n > 0.0).then(|| EstimatorFigures {
            est_position_rms_m: (pos2 / n).sqrt(),
            est_heading_rms_rad: (head2 / n).sqrt(),
            est_wheel_speed_rms_rad_s: (speed2 / n).sqrt(),
            est_slip_nrmse: (slip_err2 / slip2).sqrt(),
            est_gyro_bias_rms_rad_s: (bias2 / n).sqrt(),
            est_mean_nees: nees / n,
        })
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
