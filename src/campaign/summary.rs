//! What a campaign's lines say: per claim, the fraction of samples where it holds and its worst
//! case; per law, the fraction of runs that diverged and the quantiles of its figures. Computed
//! from the lines alone, so a resumed or merged run summarizes like one run.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use super::record::{Identity, Record, RunOutcome};
use super::runner::Options;
use super::{Campaign, CampaignError};
use crate::laws::LawKind;
use crate::sim::claims::{CLAIMS, Claim, Condition, LawFigures, Quantity};
use crate::sim::json;

/// p5, p50, p95 (linear interpolation between order statistics) and the maximum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantiles {
    /// The 5th percentile (the values' unit).
    pub p5: f64,
    /// The median.
    pub p50: f64,
    /// The 95th percentile.
    pub p95: f64,
    /// The largest value.
    pub max: f64,
}

impl Quantiles {
    /// Of the finite values; `None` if there are none.
    pub fn of(values: &[f64]) -> Option<Quantiles> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let h = p * (v.len() - 1) as f64;
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            v[lo] + (h - lo as f64) * (v[hi] - v[lo])
        };
        Some(Quantiles {
            p5: q(0.05),
            p50: q(0.5),
            p95: q(0.95),
            max: v[v.len() - 1],
        })
    }
}

/// One law over the campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawSummary {
    /// The law.
    pub law: LawKind,
    /// Its runs (one per sample).
    pub runs: usize,
    /// How many diverged.
    pub diverged: usize,
    /// diverged / runs \[-\].
    pub diverged_fraction: f64,
    /// Steady-state max ‖e‖ over the completed runs \[m\]; `None` if none completed.
    pub ss_max_norm_e_m: Option<Quantiles>,
    /// Peak initial |τ| over the completed runs [N·m].
    pub peak_tau_nm: Option<Quantiles>,
}

/// The worst sample of a condition or claim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worst {
    pub sample: u64,
    /// The condition's ratio, or for a claim each condition's.
    pub ratios: Vec<f64>,
    /// Factor inside the bound (< 1: outside), the smallest over the claim's conditions.
    pub margin: f64,
}

/// One condition of a claim over the campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionSummary {
    /// "ch2/ch3 steady max‖e‖".
    pub ratio: String,
    /// "ch2/ch3 ss_max_norm_e".
    pub key: String,
    /// "≥ 10".
    pub bound: String,
    /// The bound's number (10 of "≥ 10").
    pub threshold: f64,
    /// The fraction of samples where the condition holds \[-\].
    pub holds_fraction: f64,
    /// Over the samples where both laws completed; `None` if there are none.
    pub worst: Option<Worst>,
    /// The ratio's quantiles over those samples.
    pub quantiles: Option<Quantiles>,
}

/// One claim over the campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClaimSummary {
    /// The claim's number.
    pub number: u8,
    /// The claim's words.
    pub name: &'static str,
    /// The fraction of samples where every condition holds \[-\].
    pub holds_fraction: f64,
    /// Samples where a law the claim compares diverged (the claim does not hold there).
    pub not_evaluated: usize,
    /// The sample with the smallest margin, if any was evaluated.
    pub worst: Option<Worst>,
    /// Each condition's summary, in the claim's order.
    pub conditions: Vec<ConditionSummary>,
}

/// A campaign's summary (the JSON file `<name>-summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The campaign's name.
    pub campaign: String,
    /// Its fingerprint (see [`Campaign::config_hash`](super::Campaign::config_hash)).
    pub config_hash: String,
    /// The seed.
    pub seed: u64,
    /// The samples summarized.
    pub samples: usize,
    /// Fraction of samples where all six claims hold together.
    pub all_claims_hold_fraction: f64,
    /// Each claim's summary, in order.
    pub claims: Vec<ClaimSummary>,
    /// Each law's summary, in [`LawKind::ALL`] order.
    pub laws: Vec<LawSummary>,
}

/// A campaign's records, with what the summary and the figure are made from.
#[derive(Debug, Clone)]
pub struct Report {
    /// The summary.
    pub summary: Summary,
    /// Per condition, claims in order.
    pub(super) ratios: Vec<RatioValues>,
    /// Per law, in [`LawKind::ALL`] order.
    pub(super) laws: Vec<LawValues>,
}

/// A condition's ratio over the samples.
#[derive(Debug, Clone)]
pub(super) struct RatioValues {
    pub claim: u8,
    pub condition: Condition,
    /// The finite ratios (samples where both laws completed).
    pub values: Vec<f64>,
    /// Samples where a compared law diverged.
    pub not_evaluated: usize,
}

/// A law's figures over its completed runs.
#[derive(Debug, Clone)]
pub(super) struct LawValues {
    pub law: LawKind,
    pub ss_max_norm_e_m: Vec<f64>,
    pub peak_tau_nm: Vec<f64>,
    pub diverged: usize,
}

impl LawValues {
    pub(super) fn runs(&self) -> usize {
        self.ss_max_norm_e_m.len() + self.diverged
    }
}

type Sample = [Option<Record>; LawKind::ALL.len()];

impl Report {
    /// Reads the campaign's lines (as [`super::run`] returns them) and summarizes them.
    pub fn of(
        campaign: &Campaign,
        options: &Options,
        lines: &[String],
    ) -> Result<Report, CampaignError> {
        let identity = Identity {
            campaign: campaign.name(),
            config_hash: campaign.config_hash(),
            seed: options.seed,
        };
        let mut samples: BTreeMap<u64, Sample> = BTreeMap::new();
        for (i, text) in lines.iter().enumerate() {
            let record =
                Record::parse(text, &identity).map_err(|source| CampaignError::Record {
                    line: i + 1,
                    source,
                })?;
            let slot = LawKind::ALL
                .iter()
                .position(|&l| l == record.law)
                .unwrap_or(0);
            let sample = record.sample;
            samples.entry(sample).or_default()[slot] = Some(record);
        }
        let (claims, ratios, all) = summarize_claims(&samples)?;
        let values = law_values(&samples)?;
        let n = samples.len();
        let laws = values
            .iter()
            .map(|v| LawSummary {
                law: v.law,
                runs: v.runs(),
                diverged: v.diverged,
                diverged_fraction: fraction(v.diverged, v.runs()),
                ss_max_norm_e_m: Quantiles::of(&v.ss_max_norm_e_m),
                peak_tau_nm: Quantiles::of(&v.peak_tau_nm),
            })
            .collect();
        Ok(Report {
            summary: Summary {
                campaign: campaign.name().to_owned(),
                config_hash: campaign.config_hash().to_owned(),
                seed: options.seed,
                samples: n,
                all_claims_hold_fraction: fraction(all, n),
                claims,
                laws,
            },
            ratios,
            laws: values,
        })
    }

    /// The summary as pretty JSON.
    pub fn json(&self) -> String {
        let value = json::to_value(&self.summary).expect("the summary is plain data");
        serde_json::to_string_pretty(&value).expect("a JSON value") + "\n"
    }

    /// The summary as an aligned text table.
    pub fn table(&self) -> String {
        let s = &self.summary;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "campaign {}: {} samples × {} laws, seed {} (reference robot, not the dissertation's)\n",
            s.campaign,
            s.samples,
            s.laws.len(),
            s.seed
        );
        let _ = writeln!(
            out,
            "{:<58} {:>7}   worst case",
            "claim (condition)", "holds"
        );
        for c in &s.claims {
            let name = format!("{} {}", c.number, c.name);
            let worst = c.worst.as_ref().map_or("—".into(), |w| {
                format!("sample {} (margin {:.3})", w.sample, w.margin)
            });
            let _ = writeln!(out, "{name:<58} {:>7}   {worst}", percent(c.holds_fraction));
            for d in &c.conditions {
                let label = format!("  {} {}", d.ratio, d.bound);
                let worst = d.worst.as_ref().map_or("—".into(), |w| {
                    format!("{:.4} at sample {}", w.ratios[0], w.sample)
                });
                let _ = writeln!(
                    out,
                    "{label:<58} {:>7}   {worst}",
                    percent(d.holds_fraction)
                );
            }
            if c.not_evaluated > 0 {
                let _ = writeln!(
                    out,
                    "  ({} samples where a compared law diverged count as not holding)",
                    c.not_evaluated
                );
            }
        }
        let _ = writeln!(
            out,
            "{:<58} {:>7}\n",
            "all six together",
            percent(s.all_claims_hold_fraction)
        );
        let _ = writeln!(
            out,
            "{:<9} {:>9}   {:<40}   peak initial |τ| N·m: p5 p50 p95 max",
            "law", "diverged", "steady max‖e‖ m: p5 p50 p95 max",
        );
        for l in &s.laws {
            let q = |q: &Option<Quantiles>| {
                q.map_or("—".into(), |q| {
                    format!("{:.2e} {:.2e} {:.2e} {:.2e}", q.p5, q.p50, q.p95, q.max)
                })
            };
            let _ = writeln!(
                out,
                "{:<9} {:>9}   {:<40}   {}",
                l.law.name(),
                percent(l.diverged_fraction),
                q(&l.ss_max_norm_e_m),
                q(&l.peak_tau_nm)
            );
        }
        out
    }
}

fn fraction(count: usize, of: usize) -> f64 {
    if of == 0 {
        0.0
    } else {
        count as f64 / of as f64
    }
}

pub(super) fn percent(f: f64) -> String {
    format!("{:.1} %", 100.0 * f)
}

/// The figures of a law that completed on the sample.
fn completed(sample: &Sample, law: LawKind) -> Option<&LawFigures> {
    let slot = LawKind::ALL.iter().position(|&l| l == law)?;
    sample[slot]
        .as_ref()
        .filter(|r| r.status == RunOutcome::Completed)
        .map(|r| &r.figures)
}

/// The claims' summaries, their ratios, and the samples where all claims hold.
type ClaimTally = (Vec<ClaimSummary>, Vec<RatioValues>, usize);

fn summarize_claims(samples: &BTreeMap<u64, Sample>) -> Result<ClaimTally, CampaignError> {
    let n = samples.len();
    let mut all_hold = vec![true; n];
    let mut summaries = Vec::new();
    let mut ratios_out = Vec::new();
    for claim in &CLAIMS {
        let outcomes = samples
            .iter()
            .map(|(&index, sample)| {
                let lookup = |law| completed(sample, law);
                claim
                    .evaluate(&lookup)
                    .map(|o| (index, o))
                    .map_err(|source| CampaignError::Figure {
                        sample: index,
                        source,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let holds: Vec<bool> = outcomes.iter().map(|(_, o)| o.holds()).collect();
        for (a, h) in all_hold.iter_mut().zip(&holds) {
            *a &= h;
        }
        let not_evaluated = outcomes
            .iter()
            .filter(|(_, o)| o.ratios.iter().any(|r| r.is_nan()))
            .count();
        let worst = outcomes
            .iter()
            .filter(|(_, o)| !o.margin().is_nan())
            .min_by(|a, b| a.1.margin().total_cmp(&b.1.margin()))
            .map(|(i, o)| Worst {
                sample: *i,
                ratios: o.ratios.clone(),
                margin: o.margin(),
            });
        let conditions = condition_summaries(claim, &outcomes, &mut ratios_out);
        summaries.push(ClaimSummary {
            number: claim.number,
            name: claim.name,
            holds_fraction: fraction(holds.iter().filter(|&&h| h).count(), n),
            not_evaluated,
            worst,
            conditions,
        });
    }
    let all = all_hold.iter().filter(|&&h| h).count();
    Ok((summaries, ratios_out, all))
}

fn condition_summaries(
    claim: &Claim,
    outcomes: &[(u64, crate::sim::claims::Outcome)],
    ratios_out: &mut Vec<RatioValues>,
) -> Vec<ConditionSummary> {
    claim
        .conditions
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let evaluated: Vec<(u64, f64)> = outcomes
                .iter()
                .map(|(i, o)| (*i, o.ratios[k]))
                .filter(|(_, r)| !r.is_nan())
                .collect();
            let holds = outcomes
                .iter()
                .filter(|(_, o)| c.bound.holds(o.ratios[k]))
                .count();
            let worst = evaluated
                .iter()
                .min_by(|a, b| c.bound.margin(a.1).total_cmp(&c.bound.margin(b.1)))
                .map(|&(sample, r)| Worst {
                    sample,
                    ratios: vec![r],
                    margin: c.bound.margin(r),
                });
            let values: Vec<f64> = evaluated.iter().map(|&(_, r)| r).collect();
            ratios_out.push(RatioValues {
                claim: claim.number,
                condition: *c,
                values: values.clone(),
                not_evaluated: outcomes.len() - evaluated.len(),
            });
            ConditionSummary {
                ratio: c.label(),
                key: c.key(),
                bound: c.bound.to_string(),
                threshold: c.bound.threshold(),
                holds_fraction: fraction(holds, outcomes.len()),
                worst,
                quantiles: Quantiles::of(&values),
            }
        })
        .collect()
}

/// Per law: the completed runs' steady max‖e‖ and peak torque, and the diverged count.
fn law_values(samples: &BTreeMap<u64, Sample>) -> Result<Vec<LawValues>, CampaignError> {
    LawKind::ALL
        .iter()
        .map(|&law| {
            let (mut e, mut tau, mut diverged) = (Vec::new(), Vec::new(), 0);
            for (index, sample) in samples {
                let present = sample.iter().flatten().any(|r| r.law == law);
                match completed(sample, law) {
                    Some(f) => {
                        let get = |q: Quantity| {
                            q.of(f).map_err(|source| CampaignError::Figure {
                                sample: *index,
                                source,
                            })
                        };
                        e.push(get(Quantity::SteadyMaxNormE)?);
                        tau.push(get(Quantity::PeakInitialTorque)?);
                    }
                    None if present => diverged += 1,
                    None => {}
                }
            }
            Ok(LawValues {
                law,
                ss_max_norm_e_m: e,
                peak_tau_nm: tau,
                diverged,
            })
        })
        .collect()
}
