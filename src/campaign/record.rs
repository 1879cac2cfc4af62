//! One JSON line per (sample, law): who wrote it (campaign, configuration fingerprint, seed),
//! the sample and its overrides, the law, how its run ended and its figures. Non-finite
//! figures are written as "NaN", "inf" or "-inf" (never `null`, which means "does not apply").

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::sample::{Overrides, draw};
use super::{Campaign, CampaignError};
use crate::laws::LawKind;
use crate::sim::claims::{LawFigures, NotAnObject};
use crate::sim::json;
use crate::sim::{Run, simulate};

/// How a campaign's run ended, as its line says it (read back: the reason is the text the line
/// holds).
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// It ran to the scenario's duration.
    Completed,
    /// The run produced a value it must not have, first at `at_s`.
    Diverged {
        /// Why, as the line says it.
        reason: String,
        /// When \[s\].
        at_s: f64,
    },
}

/// One line as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The sample's number.
    pub sample: u64,
    /// The law that ran.
    pub law: LawKind,
    /// What the sample drew (the fields that differ from the base scenario).
    pub overrides: Overrides,
    /// How the run ended.
    pub status: RunOutcome,
    /// Its figures of merit.
    pub figures: LawFigures,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
/// The line's `status` field (`completed`, `diverged`).
enum OutcomeKind {
    Completed,
    Diverged,
}

/// The line's layout, field by field.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    campaign: String,
    config_hash: String,
    seed: u64,
    sample: u64,
    law: LawKind,
    overrides: Overrides,
    status: OutcomeKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reason: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    diverged_at_s: Option<f64>,
    figures: Value,
}

/// Runs `law` on sample `sample` of the campaign under `seed`: its JSON line.
pub(super) fn run_one(
    campaign: &Campaign,
    seed: u64,
    sample: u64,
    law: LawKind,
) -> Result<String, CampaignError> {
    let overrides = draw(&campaign.distribution, &campaign.base, seed, sample);
    let scenario = overrides.apply(&campaign.base);
    scenario
        .validate(&campaign.origin)
        .map_err(|source| CampaignError::Sample { sample, source })?;
    let run = simulate(&scenario, law).map_err(|source| CampaignError::Law {
        sample,
        law: law.name(),
        source,
    })?;
    let figures = run.figures(&scenario.metrics);
    let figures = json::to_value(&figures)?;
    let status = status_of(&run, &figures);
    let (status, reason, diverged_at_s) = match status {
        RunOutcome::Completed => (OutcomeKind::Completed, None, None),
        RunOutcome::Diverged { reason, at_s } => (OutcomeKind::Diverged, Some(reason), Some(at_s)),
    };
    // A diverged run has no figures: what it did before it stopped is not a result.
    let figures = if status == OutcomeKind::Completed {
        figures
    } else {
        Value::Null
    };
    let line = Line {
        campaign: campaign.name().to_owned(),
        config_hash: campaign.config_hash().to_owned(),
        seed,
        sample,
        law,
        overrides,
        status,
        reason,
        diverged_at_s,
        figures,
    };
    Ok(serde_json::to_string(&line).expect("a line of finite numbers and strings"))
}

/// The run's status: the simulator's, which stops a run at its first non-finite value (every
/// step is checked); else, as a second line of defence, diverged at its end when a figure is
/// non-finite.
fn status_of(run: &Run, figures: &Value) -> RunOutcome {
    if let Some(d) = run.status.diverged() {
        return RunOutcome::Diverged {
            reason: d.reason.to_string(),
            at_s: d.t_s,
        };
    }
    let bad_figure = figures
        .as_object()
        .and_then(|m| m.iter().find(|(_, v)| v.is_string()));
    match bad_figure {
        Some((name, _)) => RunOutcome::Diverged {
            reason: format!("non-finite figure `{name}`"),
            at_s: run.samples.last().map_or(0.0, |s| s.t_s),
        },
        None => RunOutcome::Completed,
    }
}

/// The campaign a line must come from to be resumed or merged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Identity<'a> {
    pub campaign: &'a str,
    pub config_hash: &'a str,
    pub seed: u64,
}

/// Why a line of results cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum LineError {
    /// The line is not JSON, or not a campaign line's fields.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The line was written by another campaign or configuration.
    #[error(
        "written by campaign `{campaign}` with configuration {config_hash}, not \
         `{expected_campaign}` with {expected_hash} (the ranges or the base scenario changed)"
    )]
    OtherCampaign {
        /// The line's campaign.
        campaign: String,
        /// The line's fingerprint.
        config_hash: String,
        /// This campaign's name.
        expected_campaign: String,
        /// This campaign's fingerprint.
        expected_hash: String,
    },
    /// The line was written with another seed.
    #[error("written with seed {seed}, not {expected}")]
    OtherSeed {
        /// The line's seed.
        seed: u64,
        /// This run's seed.
        expected: u64,
    },
    /// The status and the divergence fields disagree.
    #[error("a diverged run needs `reason` and `diverged_at_s`, a completed one neither")]
    Status,
    /// The figures are not a JSON object.
    #[error(transparent)]
    Figures(#[from] NotAnObject),
}

impl Record {
    /// Reads one line, checking that `identity` wrote it.
    pub(super) fn parse(text: &str, identity: &Identity) -> Result<Record, LineError> {
        let line: Line = serde_json::from_str(text)?;
        if line.campaign != identity.campaign || line.config_hash != identity.config_hash {
            return Err(LineError::OtherCampaign {
                campaign: line.campaign,
                config_hash: line.config_hash,
                expected_campaign: identity.campaign.to_owned(),
                expected_hash: identity.config_hash.to_owned(),
            });
        }
        if line.seed != identity.seed {
            return Err(LineError::OtherSeed {
                seed: line.seed,
                expected: identity.seed,
            });
        }
        let status = match (line.status, line.reason, line.diverged_at_s) {
            (OutcomeKind::Completed, None, None) => RunOutcome::Completed,
            (OutcomeKind::Diverged, Some(reason), Some(at_s)) => {
                RunOutcome::Diverged { reason, at_s }
            }
            _ => return Err(LineError::Status),
        };
        Ok(Record {
            sample: line.sample,
            law: line.law,
            overrides: line.overrides,
            status,
            // A diverged run's line carries no figures.
            figures: match &line.figures {
                Value::Null => LawFigures::from_json(&Value::Object(Default::default())),
                figures => LawFigures::from_json(figures),
            }?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;

    #[test]
    fn a_divergence_keeps_the_simulators_reason_and_time() {
        let mut scenario = Scenario::builtin_circle();
        scenario.duration_s = 0.01;
        // Windows the short run reaches (over a window it does not, the figures are NaN).
        scenario.metrics.steady_from_s = 0.005;
        scenario.metrics.steady_to_s = 0.01;
        scenario.metrics.initial_to_s = 0.005;
        let run = simulate(&scenario, LawKind::Ch4).unwrap();
        let figures = json::to_value(&run.figures(&scenario.metrics)).unwrap();
        assert_eq!(status_of(&run, &figures), RunOutcome::Completed);
        let blown = serde_json::json!({ "ss_max_norm_e_m": "inf" });
        assert!(matches!(
            status_of(&run, &blown),
            RunOutcome::Diverged { .. }
        ));

        // The plant overflows: the simulator stops the run at the first non-finite input.
        scenario.slip.right_m_s = 1e200;
        let run = simulate(&scenario, LawKind::Ch4).unwrap();
        let stop = run.status.diverged().expect("the simulator stops the run");
        let figures = json::to_value(&run.figures(&scenario.metrics)).unwrap();
        let RunOutcome::Diverged { reason, at_s } = status_of(&run, &figures) else {
            panic!("a stopped run is a divergence");
        };
        assert_eq!((reason, at_s), (stop.reason.to_string(), stop.t_s));
    }

    #[test]
    fn a_diverged_line_reads_back_with_its_nan_figures() {
        let identity = Identity {
            campaign: "c",
            config_hash: "h",
            seed: 3,
        };
        let line = Line {
            campaign: "c".into(),
            config_hash: "h".into(),
            seed: 3,
            sample: 2,
            law: LawKind::Ch3,
            overrides: Overrides::default(),
            status: OutcomeKind::Diverged,
            reason: Some("non-finite value".into()),
            diverged_at_s: Some(1.5),
            figures: json::to_value(&serde_json::json!({ "a": 1.0 })).unwrap(),
        };
        let mut text = serde_json::to_string(&line).unwrap();
        text = text.replace("{\"a\":1.0}", "{\"a\":\"NaN\",\"b\":null}");
        let record = Record::parse(&text, &identity).unwrap();
        assert_eq!(
            record.status,
            RunOutcome::Diverged {
                reason: "non-finite value".into(),
                at_s: 1.5
            }
        );
        assert!(record.figures.get("a").unwrap().unwrap().is_nan());
        assert_eq!(record.figures.get("b").unwrap(), None);
        let other = Identity {
            seed: 4,
            ..identity
        };
        assert!(
            Record::parse(&text, &other)
                .unwrap_err()
                .to_string()
                .contains("seed 3, not 4")
        );
    }
}
