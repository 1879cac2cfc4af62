//! `wmr claims`: the six claims ([`super::claims::CLAIMS`]) on one scenario as a table, one
//! row per condition, in text or in markdown (the README's headline table) from the same
//! rows. A claim's figures are read the way `wmr compare --json` writes them, so the table
//! shows what `tests/claims.rs` and the campaign evaluate.

use std::collections::HashMap;
use std::fmt::Write;

use super::LawReport;
use super::claims::{CLAIMS, Condition, LawFigures, MissingFigure};
use super::json::{JsonError, to_value};
use crate::laws::LawKind;

/// One condition of a claim on one scenario: the two laws' values of its quantity (NaN for a
/// law that diverged or whose figure does not apply) and their ratio.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionRow {
    /// The claim's number.
    pub claim_number: u8,
    /// The claim's words.
    pub claim_name: &'static str,
    /// Whether the whole claim (every condition) holds.
    pub claim_holds: bool,
    /// The condition.
    pub condition: Condition,
    /// The numerator law's value of the quantity (its unit).
    pub numerator_value: f64,
    /// The denominator law's value.
    pub denominator_value: f64,
    /// Their ratio \[-\].
    pub ratio: f64,
}

/// Why the claims could not be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum ClaimsError {
    /// A law's report could not be read as JSON.
    #[error("a law's report as JSON: {0}")]
    Json(#[from] JsonError),
    /// A law's figures are not a JSON object.
    #[error("a law's figures: {0}")]
    Figures(#[from] super::claims::NotAnObject),
    /// A claim reads a figure the report does not have.
    #[error("a claim reads {0}")]
    Missing(#[from] MissingFigure),
}

/// The rows of every claim, from the reports of the laws that ran (a diverged law has no
/// figures: the claims that compare it do not hold).
pub fn claim_rows(reports: &[LawReport]) -> Result<Vec<ConditionRow>, ClaimsError> {
    let mut figures = HashMap::new();
    for r in reports.iter().filter(|r| r.figures.is_some()) {
        figures.insert(r.law, LawFigures::from_json(&to_value(r)?)?);
    }
    let lookup = |law: LawKind| figures.get(&law);
    let mut rows = Vec::new();
    for claim in &CLAIMS {
        let outcome = claim.evaluate(&lookup)?;
        for (condition, &ratio) in claim.conditions.iter().zip(&outcome.ratios) {
            let of = |law| lookup(law).map_or(Ok(f64::NAN), |f| condition.quantity.of(f));
            rows.push(ConditionRow {
                claim_number: claim.number,
                claim_name: claim.name,
                claim_holds: outcome.holds(),
                condition: *condition,
                numerator_value: of(condition.numerator)?,
                denominator_value: of(condition.denominator)?,
                ratio,
            });
        }
    }
    Ok(rows)
}

/// The table as aligned text.
pub fn claims_text(rows: &[ConditionRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<52} {:<31} {:>26} {:>7} {:>6} {:>5}",
        "claim", "condition", "values", "ratio", "bound", "holds"
    );
    for (i, row) in rows.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:<52} {:<31} {:>26} {:>7} {:>6} {:>5}",
            claim_cell(rows, i),
            row.condition.label(),
            values(row),
            ratio(row.ratio),
            row.condition.bound.to_string(),
            verdict(row),
        );
    }
    out
}

/// The table in markdown (GitHub's), `|` in labels escaped.
pub fn claims_markdown(rows: &[ConditionRow]) -> String {
    let mut out = String::from("| claim | condition | values | ratio | bound | holds |\n");
    out.push_str("|---|---|---|---|---|---|\n");
    for (i, row) in rows.iter().enumerate() {
        let cells = [
            claim_cell(rows, i),
            row.condition.label(),
            values(row),
            ratio(row.ratio),
            row.condition.bound.to_string(),
            match verdict(row) {
                "yes" => "yes".to_string(),
                no => format!("**{no}**"),
            },
        ];
        let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(out, "| {} |", cells.join(" | "));
    }
    out
}

/// "2 ch. 3 is more accurate than ch. 2" on a claim's first condition, empty on the others.
fn claim_cell(rows: &[ConditionRow], i: usize) -> String {
    let row = &rows[i];
    if i > 0 && rows[i - 1].claim_number == row.claim_number {
        String::new()
    } else {
        format!("{} {}", row.claim_number, row.claim_name)
    }
}

/// "4.718e-2 / 1.568e-3 m".
fn values(row: &ConditionRow) -> String {
    format!(
        "{:.3e} / {:.3e} {}",
        row.numerator_value,
        row.denominator_value,
        row.condition.quantity.unit()
    )
}

/// Three significant digits, in plain notation.
fn ratio(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{x:.decimals$}")
}

/// Whether the condition holds: "yes" or "no" (a claim holds where all its conditions do).
fn verdict(row: &ConditionRow) -> &'static str {
    if row.condition.bound.holds(row.ratio) {
        "yes"
    } else {
        "no"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratios_keep_three_significant_digits() {
        assert_eq!(ratio(12.7734), "12.8");
        assert_eq!(ratio(0.045871), "0.0459");
        assert_eq!(ratio(3906.2), "3906");
        assert_eq!(ratio(1.0), "1.00");
        assert_eq!(ratio(f64::NAN), "NaN");
    }

    fn row(claim: usize, condition: usize, ratio: f64) -> ConditionRow {
        ConditionRow {
            claim_number: CLAIMS[claim].number,
            claim_name: CLAIMS[claim].name,
            claim_holds: false,
            condition: CLAIMS[claim].conditions[condition],
            numerator_value: 2.0 * ratio,
            denominator_value: 2.0,
            ratio,
        }
    }

    #[test]
    fn markdown_escapes_bars_names_a_claim_once_and_marks_what_fails() {
        // Claim 5: max|s| holds (0.05 ≤ 1/3), max‖e‖ fails (1.5 > 1).
        let md = claims_markdown(&[row(4, 0, 0.05), row(4, 1, 1.5)]);
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines.len(), 4, "{md}");
        assert!(
            lines[2].starts_with(
                "| 5 ch. 4 is more accurate at the dynamic level | ch4/ch3 steady max\\|s\\| |"
            ),
            "{md}"
        );
        assert!(lines[2].ends_with("| 0.0500 | ≤ 1/3 | yes |"), "{md}");
        assert!(
            lines[3].starts_with("|  | ch4/ch3 steady max‖e‖ | 3.000e0 / 2.000e0 m | 1.50 |"),
            "{md}"
        );
        assert!(lines[3].ends_with("| **no** |"), "{md}");
        let text = claims_text(&[row(4, 0, 0.05), row(4, 1, 1.5)]);
        assert!(
            text.lines().nth(2).unwrap().trim_end().ends_with("no"),
            "{text}"
        );
    }
}
