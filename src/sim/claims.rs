//! The six claims of the dissertation (`shared/spec/reference-scenario.md`, "What the
//! dissertation claims"), written once as data: each is one or two conditions, and a condition
//! is a named ratio of one figure of merit between two laws with its bound. `tests/claims.rs`
//! asserts them on the circle; `wmr campaign` counts how often they hold over a distribution
//! of scenarios.

use std::collections::BTreeMap;
use std::fmt;

use serde_json::Value;

use crate::laws::LawKind;

/// The figures of one law, by the names `wmr compare --json` and the campaign's lines give
/// them (the fields of [`crate::record::Figures`]): `None` where a figure does not apply. A
/// non-finite figure stays non-finite (it is written as the string "NaN", "inf" or "-inf").
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LawFigures {
    values: BTreeMap<String, Option<f64>>,
}

/// A figures object that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("figures must be a JSON object, got {0}")]
pub struct NotAnObject(pub String);

impl LawFigures {
    /// Reads the figures of a JSON object (a law's entry of `wmr compare --json`, a campaign
    /// line's `figures`): every number, `null` (does not apply) and "NaN", "inf" or "-inf".
    /// Other members (the law's name, its status, nested objects) are not figures and are
    /// passed over; a claim that needs a figure the object lacks says so.
    pub fn from_json(value: &Value) -> Result<LawFigures, NotAnObject> {
        let Value::Object(map) = value else {
            return Err(NotAnObject(value.to_string()));
        };
        let values = map
            .iter()
            .filter_map(|(name, v)| {
                let number = match v {
                    Value::Null => None,
                    Value::Number(n) => n.as_f64(),
                    Value::String(s) => Some(non_finite_from_str(s)?),
                    Value::Bool(_) | Value::Object(_) | Value::Array(_) => return None,
                };
                Some((name.clone(), number))
            })
            .collect();
        Ok(LawFigures { values })
    }

    /// The figure `name`: `Err` if there is no such figure, `Ok(None)` if it does not apply.
    pub fn get(&self, name: &str) -> Result<Option<f64>, MissingFigure> {
        self.values
            .get(name)
            .copied()
            .ok_or_else(|| MissingFigure(name.to_owned()))
    }
}

/// A figure a claim reads is absent from a law's figures.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no figure `{0}`")]
pub struct MissingFigure(pub String);

/// The spelling of a non-finite number in JSON ("NaN", "inf", "-inf"); `None` for a finite one.
pub fn non_finite_str(x: f64) -> Option<&'static str> {
    if x.is_nan() {
        Some("NaN")
    } else if x == f64::INFINITY {
        Some("inf")
    } else if x == f64::NEG_INFINITY {
        Some("-inf")
    } else {
        None
    }
}

fn non_finite_from_str(s: &str) -> Option<f64> {
    match s {
        "NaN" => Some(f64::NAN),
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => None,
    }
}

/// A figure of merit a claim compares between two laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Steady-state max ‖e‖ \[m\].
    SteadyMaxNormE,
    /// Peak initial |τ| the law asked over both wheels, before its actuators' limit [N·m].
    PeakInitialTorque,
    /// Steady-state max |s| over both wheels [rad/s].
    SteadyMaxAbsS,
    /// Total variation of τ over the steady-state window [N·m].
    SteadyTvTau,
}

impl Quantity {
    /// How the README and the summary name it.
    pub fn label(self) -> &'static str {
        match self {
            Quantity::SteadyMaxNormE => "steady max‖e‖",
            Quantity::PeakInitialTorque => "peak initial |τ| asked",
            Quantity::SteadyMaxAbsS => "steady max|s|",
            Quantity::SteadyTvTau => "steady TV(τ)",
        }
    }

    /// Its unit, as the tables print it.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::SteadyMaxNormE => "m",
            Quantity::PeakInitialTorque | Quantity::SteadyTvTau => "N·m",
            Quantity::SteadyMaxAbsS => "rad/s",
        }
    }

    /// A short machine name (summary JSON, file names).
    pub fn key(self) -> &'static str {
        match self {
            Quantity::SteadyMaxNormE => "ss_max_norm_e",
            Quantity::PeakInitialTorque => "peak_tau",
            Quantity::SteadyMaxAbsS => "ss_max_abs_s",
            Quantity::SteadyTvTau => "ss_tv_tau",
        }
    }

    /// The figures it is the maximum of.
    fn figures(self) -> &'static [&'static str] {
        match self {
            Quantity::SteadyMaxNormE => &["ss_max_norm_e_m"],
            Quantity::PeakInitialTorque => &["peak_demand_r_nm", "peak_demand_l_nm"],
            Quantity::SteadyMaxAbsS => &["ss_max_abs_s1_rad_s", "ss_max_abs_s2_rad_s"],
            Quantity::SteadyTvTau => &["ss_tv_tau_nm"],
        }
    }

    /// Its value in `figures`: NaN if a figure is NaN or does not apply; an error if absent.
    pub fn of(self, figures: &LawFigures) -> Result<f64, MissingFigure> {
        let mut value = f64::NEG_INFINITY;
        for name in self.figures() {
            let x = figures.get(name)?.unwrap_or(f64::NAN);
            // NaN propagates: a figure that blew up must not hide behind its partner's.
            value = if x.is_nan() || value.is_nan() {
                f64::NAN
            } else {
                value.max(x)
            };
        }
        Ok(value)
    }
}

/// The bound a ratio must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// ratio ≥ the value.
    AtLeast(f64),
    /// ratio > the value.
    Above(f64),
    /// ratio ≤ the value.
    AtMost(f64),
}

impl Bound {
    /// Whether `ratio` satisfies the bound (NaN satisfies none).
    pub fn holds(self, ratio: f64) -> bool {
        match self {
            Bound::AtLeast(t) => ratio >= t,
            Bound::Above(t) => ratio > t,
            Bound::AtMost(t) => ratio <= t,
        }
    }

    /// The threshold.
    pub fn threshold(self) -> f64 {
        match self {
            Bound::AtLeast(t) | Bound::Above(t) | Bound::AtMost(t) => t,
        }
    }

    /// How far inside the bound `ratio` is, as a factor: ≥ 1 where it holds (> 1 for
    /// [`Bound::Above`]), the smaller the worse; NaN for a NaN ratio.
    pub fn margin(self, ratio: f64) -> f64 {
        match self {
            Bound::AtLeast(t) | Bound::Above(t) => ratio / t,
            Bound::AtMost(t) => t / ratio,
        }
    }
}

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (op, t) = match *self {
            Bound::AtLeast(t) => ("≥", t),
            Bound::Above(t) => (">", t),
            Bound::AtMost(t) => ("≤", t),
        };
        if t < 1.0 && t > 0.0 && (1.0 / t).fract() == 0.0 {
            write!(f, "{op} 1/{}", 1.0 / t)
        } else {
            write!(f, "{op} {t}")
        }
    }
}

/// One condition of a claim: `quantity` of `numerator` ÷ that of `denominator`, within `bound`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// The law above the fraction bar.
    pub numerator: LawKind,
    /// The law below it.
    pub denominator: LawKind,
    /// The figure of merit compared.
    pub quantity: Quantity,
    /// Where the ratio must lie.
    pub bound: Bound,
}

impl Condition {
    /// "ch2/ch3 steady max‖e‖".
    pub fn label(&self) -> String {
        format!(
            "{}/{} {}",
            self.numerator,
            self.denominator,
            self.quantity.label()
        )
    }

    /// A machine name: "ch2/ch3 ss_max_norm_e".
    pub fn key(&self) -> String {
        format!(
            "{}/{} {}",
            self.numerator,
            self.denominator,
            self.quantity.key()
        )
    }

    /// The ratio on one scenario; NaN where a law has no figures (it did not run, or
    /// diverged: the caller leaves it out) or its figure is NaN.
    pub fn ratio<'a>(
        &self,
        figures: &dyn Fn(LawKind) -> Option<&'a LawFigures>,
    ) -> Result<f64, MissingFigure> {
        let value = |law| figures(law).map_or(Ok(f64::NAN), |f| self.quantity.of(f));
        Ok(value(self.numerator)? / value(self.denominator)?)
    }
}

/// A claim of the dissertation, as the project shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Claim {
    /// The claim's number (1–6).
    pub number: u8,
    /// The dissertation's words.
    pub name: &'static str,
    /// All must hold.
    pub conditions: &'static [Condition],
}

/// A claim on one scenario: each condition's ratio, and whether all hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The claim.
    pub claim: Claim,
    /// Each condition's ratio, in the claim's order.
    pub ratios: Vec<f64>,
}

impl Outcome {
    /// Whether every condition's ratio lies within its bound.
    pub fn holds(&self) -> bool {
        self.claim
            .conditions
            .iter()
            .zip(&self.ratios)
            .all(|(c, &r)| c.bound.holds(r))
    }

    /// The smallest margin over the conditions ([`Bound::margin`]); NaN if any ratio is NaN.
    pub fn margin(&self) -> f64 {
        self.claim
            .conditions
            .iter()
            .zip(&self.ratios)
            .map(|(c, &r)| c.bound.margin(r))
            .fold(f64::INFINITY, |m, x| if x.is_nan() { x } else { m.min(x) })
    }
}

impl fmt::Display for Outcome {
    /// "claim 2 (ch. 3 is more accurate than ch. 2): ch2/ch3 steady max‖e‖ = 57.1 (≥ 10, holds)".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "claim {} ({}):", self.claim.number, self.claim.name)?;
        for (i, (c, &r)) in self.claim.conditions.iter().zip(&self.ratios).enumerate() {
            let verdict = if c.bound.holds(r) { "holds" } else { "fails" };
            let sep = if i == 0 { "" } else { ";" };
            write!(f, "{sep} {} = {r:.4} ({}, {verdict})", c.label(), c.bound)?;
        }
        Ok(())
    }
}

impl Claim {
    /// The claim on one scenario, from each law's figures (`None` for a law that did not run
    /// or diverged: a claim on it does not hold).
    pub fn evaluate<'a>(
        &self,
        figures: &dyn Fn(LawKind) -> Option<&'a LawFigures>,
    ) -> Result<Outcome, MissingFigure> {
        let ratios = self
            .conditions
            .iter()
            .map(|c| c.ratio(figures))
            .collect::<Result<_, _>>()?;
        Ok(Outcome {
            claim: *self,
            ratios,
        })
    }
}

use LawKind::{Baseline, Ch2, Ch3, Ch3Bl, Ch4};
use Quantity::{PeakInitialTorque, SteadyMaxAbsS, SteadyMaxNormE, SteadyTvTau};

const fn condition(
    numerator: LawKind,
    denominator: LawKind,
    quantity: Quantity,
    bound: Bound,
) -> Condition {
    Condition {
        numerator,
        denominator,
        quantity,
        bound,
    }
}

/// The six claims, in the order of `shared/spec/reference-scenario.md`.
pub const CLAIMS: [Claim; 6] = [
    Claim {
        number: 1,
        name: "ch. 2 compensates slip where the baseline cannot",
        conditions: &[condition(
            Baseline,
            Ch2,
            SteadyMaxNormE,
            Bound::AtLeast(3.0),
        )],
    },
    Claim {
        number: 2,
        name: "ch. 3 is more accurate than ch. 2",
        conditions: &[condition(Ch2, Ch3, SteadyMaxNormE, Bound::AtLeast(10.0))],
    },
    Claim {
        number: 3,
        name: "ch. 3 asks for large initial torques",
        conditions: &[condition(Ch3, Ch2, PeakInitialTorque, Bound::Above(1.0))],
    },
    Claim {
        number: 4,
        name: "ch. 4 removes the initial torque peak",
        conditions: &[condition(
            Ch4,
            Ch3,
            PeakInitialTorque,
            Bound::AtMost(1.0 / 3.0),
        )],
    },
    Claim {
        number: 5,
        name: "ch. 4 is more accurate at the dynamic level",
        conditions: &[
            condition(Ch4, Ch3, SteadyMaxAbsS, Bound::AtMost(1.0 / 3.0)),
            condition(Ch4, Ch3, SteadyMaxNormE, Bound::AtMost(1.0)),
        ],
    },
    Claim {
        number: 6,
        name: "the anti-chattering version smooths torque",
        conditions: &[
            condition(Ch3, Ch3Bl, SteadyTvTau, Bound::AtLeast(5.0)),
            condition(Ch3Bl, Ch3, SteadyMaxNormE, Bound::AtMost(2.0)),
        ],
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn figures(e: f64, tau: [f64; 2], s: Option<f64>, tv: f64) -> LawFigures {
        LawFigures::from_json(&json!({
            "ss_max_norm_e_m": e,
            "peak_demand_r_nm": tau[0],
            "peak_demand_l_nm": tau[1],
            "ss_max_abs_s1_rad_s": s,
            "ss_max_abs_s2_rad_s": s,
            "ss_tv_tau_nm": tv,
        }))
        .unwrap()
    }

    #[test]
    fn bounds_and_margins() {
        assert!(Bound::AtLeast(3.0).holds(3.0) && !Bound::Above(1.0).holds(1.0));
        assert!(Bound::AtMost(1.0 / 3.0).holds(1.0 / 3.0) && !Bound::AtMost(1.0).holds(f64::NAN));
        assert_eq!(Bound::AtLeast(3.0).margin(6.0), 2.0);
        assert_eq!(Bound::AtMost(0.5).margin(0.25), 2.0);
        assert_eq!(Bound::AtMost(1.0 / 3.0).to_string(), "≤ 1/3");
        assert_eq!(Bound::AtLeast(10.0).to_string(), "≥ 10");
    }

    #[test]
    fn claims_read_ratios_and_a_missing_law_fails_them() {
        let base = figures(0.6, [36.0, 53.0], Some(0.014), 12.7);
        let ch2 = figures(0.048, [9.7, 15.6], None, 12.9);
        let table = [(Baseline, &base), (Ch2, &ch2)];
        let lookup = |law| table.iter().find(|(l, _)| *l == law).map(|(_, f)| *f);
        let claim1 = CLAIMS[0].evaluate(&lookup).unwrap();
        assert!((claim1.ratios[0] - 12.5).abs() < 1e-12 && claim1.holds());
        assert!((claim1.margin() - 12.5 / 3.0).abs() < 1e-12);
        // ch3 has no figures here: claim 2 cannot hold, and its margin says so.
        let claim2 = CLAIMS[1].evaluate(&lookup).unwrap();
        assert!(claim2.ratios[0].is_nan() && !claim2.holds() && claim2.margin().is_nan());
    }

    #[test]
    fn a_non_applicable_or_nan_figure_makes_the_quantity_nan() {
        let ch2 = figures(0.048, [9.7, 15.6], None, 12.9);
        assert!(SteadyMaxAbsS.of(&ch2).unwrap().is_nan());
        let blown = LawFigures::from_json(&json!({
            "peak_demand_r_nm": "NaN", "peak_demand_l_nm": 3.0
        }))
        .unwrap();
        assert!(PeakInitialTorque.of(&blown).unwrap().is_nan());
        assert_eq!(
            SteadyTvTau.of(&blown).unwrap_err(),
            MissingFigure("ss_tv_tau_nm".into())
        );
        let named = LawFigures::from_json(&json!({ "law": "ch2", "x": 1.0 })).unwrap();
        assert_eq!(named.get("law"), Err(MissingFigure("law".into())));
        assert_eq!(named.get("x"), Ok(Some(1.0)));
        assert!(LawFigures::from_json(&json!([1.0])).is_err());
    }
}
