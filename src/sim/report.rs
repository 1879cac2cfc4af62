//! One law on one scenario, as `wmr simulate`, `wmr compare` and the campaign report it: how
//! the run ended, its figures when it completed, and the ablation (the same run with the
//! networks' learning off) that shows the network's share.

use serde::Serialize;

use super::{Divergence, Run, RunStatus, simulate_with};
use crate::config::Scenario;
use crate::laws::{LawError, LawKind};
use crate::record::Figures;

/// A law's result. Serialized flat: `status`, then the figures when completed or the
/// divergence when not; never a NaN (a run that produced one is diverged).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawReport {
    /// The law that ran.
    pub law: LawKind,
    /// How its run ended.
    pub status: RunEnd,
    /// When and why it diverged, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub divergence: Option<Divergence>,
    /// Its figures of merit, if it completed.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub figures: Option<Figures>,
    /// The run with learning off against this one, if asked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ablation: Option<Ablation>,
}

/// How a reported run ended, as its report says it (`status`: `completed`, `diverged`); the run's
/// own [`RunStatus`] carries the divergence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunEnd {
    /// It ran to the scenario's duration.
    Completed,
    /// It was stopped as diverged.
    Diverged,
}

/// With learning off ÷ with learning on: > 1 where the network carries part of the job.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ablation {
    /// How the run with learning off ended.
    pub status: RunEnd,
    /// Steady max‖e‖ ratio (the issue's `ablation_ratio`).
    pub ablation_ratio: Option<f64>,
    /// Steady total variation of τ ratio.
    pub ss_tv_tau_ratio: Option<f64>,
    /// Largest adaptive robust gain ϒ̂ ratio (ch. 4; the fixed-gain laws have none).
    pub robust_gain_ratio: Option<f64>,
    /// Steady max|s| ratio: the dynamic level, where the networks of ch. 3 and ch. 4 act.
    pub ss_max_abs_s_ratio: Option<f64>,
}

impl LawReport {
    /// The report of a finished run.
    pub fn of(run: &Run, scenario: &Scenario) -> LawReport {
        match &run.status {
            RunStatus::Completed => LawReport {
                law: run.law,
                status: RunEnd::Completed,
                divergence: None,
                figures: Some(run.figures(&scenario.metrics)),
                ablation: None,
            },
            RunStatus::Diverged(d) => LawReport {
                law: run.law,
                status: RunEnd::Diverged,
                divergence: Some(d.clone()),
                figures: None,
                ablation: None,
            },
        }
    }

    /// Adds the ablation from `off`, the same law run with learning off.
    pub fn with_ablation(mut self, off: &LawReport) -> LawReport {
        let ratio = |f: &dyn Fn(&Figures) -> Option<f64>| -> Option<f64> {
            Some(f(off.figures.as_ref()?)? / f(self.figures.as_ref()?)?)
        };
        self.ablation = Some(Ablation {
            status: off.status,
            ablation_ratio: ratio(&|f| Some(f.ss_max_norm_e_m)),
            ss_tv_tau_ratio: ratio(&|f| Some(f.ss_tv_tau_nm)),
            robust_gain_ratio: ratio(&|f| f.max_upsilon_hat_nm),
            ss_max_abs_s_ratio: ratio(&|f| f.ss_max_abs_s_rad_s()),
        });
        self
    }
}

/// Runs `law` on `scenario` twice, with learning on and off, and reports both.
pub fn run_with_ablation(scenario: &Scenario, law: LawKind) -> Result<(Run, LawReport), LawError> {
    let run = simulate_with(scenario, law, &scenario.laws)?;
    let off = simulate_with(scenario, law, &scenario.laws.without_learning())?;
    let report = LawReport::of(&run, scenario).with_ablation(&LawReport::of(&off, scenario));
    Ok((run, report))
}
