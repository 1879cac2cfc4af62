//! A campaign's summary as the markdown tables the docs show (`wmr campaign --markdown`, which
//! `scripts/docs` regenerates): per claim the fraction of samples where it holds and its worst
//! case, then per law the fraction of runs that diverged and the quantiles of its figures.

use std::fmt::Write as _;

use super::summary::{ClaimSummary, Quantiles, Report, Summary, percent};

impl Report {
    /// The summary as markdown tables (the docs').
    pub fn markdown(&self) -> String {
        render(&self.summary)
    }
}

/// The summary's two tables.
fn render(s: &Summary) -> String {
    let mut out = format!(
        "{} samples × {} laws, seed {}:\n\n| claim | holds | worst case |\n|---|---|---|\n",
        s.samples,
        s.laws.len(),
        s.seed
    );
    for c in &s.claims {
        let _ = writeln!(
            out,
            "| {} {} | {} | {} |",
            c.number,
            c.name,
            percent(c.holds_fraction),
            worst(c)
        );
    }
    let _ = writeln!(
        out,
        "| all six together | {} | |\n",
        percent(s.all_claims_hold_fraction)
    );
    out.push_str(
        "| law | diverged | steady max‖e‖ [m] p5 / p50 / p95 / max | peak initial \\|τ\\| [N·m] \
         p5 / p50 / p95 / max |\n|---|---|---|---|\n",
    );
    for l in &s.laws {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            l.law.name(),
            percent(l.diverged_fraction),
            quantiles(&l.ss_max_norm_e_m),
            quantiles(&l.peak_tau_nm)
        );
    }
    out
}

/// One condition: its ratio at the worst sample; several: each one's fraction, then the worst
/// sample and its margin (the factor inside the bound, < 1 outside, of the condition that
/// decides it).
fn worst(c: &ClaimSummary) -> String {
    let Some(w) = &c.worst else {
        return "—".into();
    };
    if let ([only], [ratio]) = (c.conditions.as_slice(), w.ratios.as_slice()) {
        return format!("{} {ratio:.2} (sample {})", cell(&only.ratio), w.sample);
    }
    let parts: Vec<String> = c
        .conditions
        .iter()
        .map(|d| format!("{} {}", cell(&d.ratio), percent(d.holds_fraction)))
        .collect();
    format!(
        "{}; sample {} (margin {:.2})",
        parts.join(", "),
        w.sample,
        w.margin
    )
}

fn quantiles(q: &Option<Quantiles>) -> String {
    q.map_or("—".into(), |q| {
        format!(
            "{:.2e} / {:.2e} / {:.2e} / {:.2e}",
            q.p5, q.p50, q.p95, q.max
        )
    })
}

/// Markdown table cells: a `|` in the text escaped.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}
