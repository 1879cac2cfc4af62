//! How a run ended: completed, or diverged, with the reason and the time. A diverged run is
//! never reported with figures as if it had tracked: `simulate` and `compare` say so and exit
//! with [`DIVERGED_EXIT_CODE`].

use serde::Serialize;

use crate::config::Scenario;
use crate::laws::StepError;
use crate::record::Sample;

/// The exit code of `wmr simulate` and `wmr compare` when a requested law diverged (after
/// writing what the runs produced).
pub const DIVERGED_EXIT_CODE: u8 = 3;

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// It ran to the scenario's duration.
    Completed,
    /// It was stopped: when and why.
    Diverged(Divergence),
}

impl RunStatus {
    /// The divergence, if the run diverged.
    pub fn diverged(&self) -> Option<&Divergence> {
        match self {
            RunStatus::Completed => None,
            RunStatus::Diverged(d) => Some(d),
        }
    }
}

/// When and why a run was stopped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// Time of the control instant at fault \[s\].
    pub t_s: f64,
    /// Why.
    pub reason: DivergenceReason,
}

/// Why a run was stopped.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum DivergenceReason {
    /// An input (the plant's state) or the law's torque is not a finite number.
    NotFinite {
        /// Which number.
        what: String,
    },
    /// In the steady-state window, ‖e‖ exceeded the scenario's bound: the target is lost.
    LostTarget {
        /// ‖e‖ \[m\].
        error_m: f64,
        /// The scenario's bound \[m\].
        bound_m: f64,
    },
    /// The law asked a torque above the scenario's sanity bound.
    Torque {
        /// The torque asked [N·m].
        torque_nm: f64,
        /// The scenario's bound [N·m].
        bound_nm: f64,
    },
}

impl std::fmt::Display for DivergenceReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DivergenceReason::NotFinite { what } => write!(f, "{what}"),
            DivergenceReason::LostTarget { error_m, bound_m } => {
                write!(f, "target lost: ‖e‖ = {error_m:.3} m above {bound_m} m")
            }
            DivergenceReason::Torque {
                torque_nm,
                bound_nm,
            } => write!(
                f,
                "torque {torque_nm:.3e} N·m above the sanity bound {bound_nm} N·m"
            ),
        }
    }
}

impl Divergence {
    /// A step the law refused (non-finite input) or whose torque is not finite.
    pub(super) fn step(t_s: f64, e: StepError) -> Divergence {
        Divergence {
            t_s,
            reason: DivergenceReason::NotFinite {
                what: e.to_string(),
            },
        }
    }

    /// Whether `sample` ends the run: a torque above the sanity bound, or a lost target in
    /// the steady-state window.
    pub(super) fn judge(scenario: &Scenario, sample: &Sample) -> Option<Divergence> {
        let limits = &scenario.divergence;
        let torque = sample.torque_nm.abs().max();
        let reason = if torque > limits.max_torque_nm {
            DivergenceReason::Torque {
                torque_nm: torque,
                bound_nm: limits.max_torque_nm,
            }
        } else if sample.t_s >= scenario.metrics.steady_from_s - 1e-9
            && sample.e_m.norm() > limits.lost_target_m
        {
            DivergenceReason::LostTarget {
                error_m: sample.e_m.norm(),
                bound_m: limits.lost_target_m,
            }
        } else {
            return None;
        };
        Some(Divergence {
            t_s: sample.t_s,
            reason,
        })
    }
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "diverged at t = {:.3} s: {}", self.t_s, self.reason)
    }
}
