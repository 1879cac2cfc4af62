//! The campaign's SVG, drawn with the simulator's plot module: the CDF of each law's steady
//! max‖e‖ and peak initial |τ| (completed runs; a law's curve tops out below 1 by its diverged
//! fraction), and for each condition of each claim a histogram of its ratio with the threshold
//! marked. Both axes of a ratio or figure span decades, so they are drawn on log10 scales.

use crate::laws::LawKind;
use crate::sim::claims::Bound;
use crate::sim::plot::{Figure, Panel, Series, render_svg};

use super::summary::Report;

/// Histogram bins per ratio.
const BINS: usize = 24;

/// The staircase of an empirical CDF over `runs` runs: (log10 x, fraction ≤ x).
fn cdf(values: &[f64], runs: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v: Vec<f64> = values
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    v.sort_by(f64::total_cmp);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let n = runs.max(1) as f64;
    for (i, x) in v.iter().enumerate() {
        let lx = x.log10();
        xs.extend([lx, lx]);
        ys.extend([i as f64 / n, (i + 1) as f64 / n]);
    }
    (xs, ys)
}

/// A histogram of log10 of the positive `values` as a step outline, over a range that also
/// shows `threshold`; and the threshold's vertical line up to the tallest bin.
fn histogram(values: &[f64], threshold: f64) -> ([Vec<f64>; 2], [Vec<f64>; 2]) {
    let logs: Vec<f64> = values
        .iter()
        .filter(|x| x.is_finite() && **x > 0.0)
        .map(|x| x.log10())
        .collect();
    let lt = threshold.log10();
    let lo = logs.iter().copied().fold(lt, f64::min);
    let hi = logs.iter().copied().fold(lt, f64::max);
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    };
    let width = (hi - lo) / BINS as f64;
    let mut counts = [0usize; BINS];
    for l in &logs {
        counts[(((l - lo) / width) as usize).min(BINS - 1)] += 1;
    }
    let (mut xs, mut ys) = (vec![lo], vec![0.0]);
    for (k, &c) in counts.iter().enumerate() {
        let (a, b) = (lo + k as f64 * width, lo + (k + 1) as f64 * width);
        xs.extend([a, b]);
        ys.extend([c as f64, c as f64]);
    }
    xs.push(hi);
    ys.push(0.0);
    let tallest = counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    ([xs, vec![lt, lt]], [ys, vec![0.0, tallest]])
}

/// One CDF panel's parts: a staircase per law.
struct CdfPanel<'a> {
    title: &'a str,
    x_label: &'a str,
    data: &'a [(Vec<f64>, Vec<f64>)],
    labels: &'a [String],
    slots: &'a [usize],
}

impl<'a> CdfPanel<'a> {
    fn panel(&self) -> Panel<'a> {
        Panel {
            title: self.title,
            x_label: self.x_label,
            y_label: "fraction of runs",
            series: self
                .data
                .iter()
                .zip(self.labels)
                .map(|((x, y), label)| Series { label, x, y })
                .collect(),
            colour_slots: self.slots,
            ..Panel::default()
        }
    }
}

fn slot(law: LawKind) -> usize {
    LawKind::ALL.iter().position(|&l| l == law).unwrap_or(0)
}

impl Report {
    /// The SVG: CDFs of the laws' figures, a histogram of each claim's ratios.
    pub fn svg(&self) -> String {
        render(self)
    }
}

fn render(report: &Report) -> String {
    let laws = &report.laws;
    let labels: Vec<String> = laws
        .iter()
        .map(|v| match v.diverged {
            0 => v.law.name().to_owned(),
            d => format!("{} ({d} diverged)", v.law.name()),
        })
        .collect();
    let e_cdf: Vec<_> = laws
        .iter()
        .map(|v| cdf(&v.ss_max_norm_e_m, v.runs()))
        .collect();
    let tau_cdf: Vec<_> = laws.iter().map(|v| cdf(&v.peak_tau_nm, v.runs())).collect();
    let slots: Vec<usize> = laws.iter().map(|v| slot(v.law)).collect();
    let cdf_panel = |title, x_label, data| CdfPanel {
        title,
        x_label,
        data,
        labels: &labels,
        slots: &slots,
    };
    let mut panels = vec![
        cdf_panel("CDF of steady max‖e‖", "log10 steady max‖e‖ [m]", &e_cdf).panel(),
        cdf_panel(
            "CDF of peak initial |τ|",
            "log10 peak initial |τ| [N·m]",
            &tau_cdf,
        )
        .panel(),
    ];
    let hists: Vec<_> = report
        .ratios
        .iter()
        .map(|r| histogram(&r.values, r.condition.bound.threshold()))
        .collect();
    let texts: Vec<[String; 3]> = report
        .ratios
        .iter()
        .map(|r| {
            let c = &r.condition;
            let side = match c.bound {
                Bound::AtMost(_) => "holds ←",
                Bound::AtLeast(_) | Bound::Above(_) => "holds →",
            };
            let title = match r.not_evaluated {
                0 => format!("claim {}: {}", r.claim, c.label()),
                m => format!("claim {}: {} ({m} not evaluated)", r.claim, c.label()),
            };
            [
                title,
                format!("log10 {}", c.label()),
                format!("threshold {} ({side})", c.bound),
            ]
        })
        .collect();
    for ((xs, ys), [title, x_label, threshold]) in hists.iter().zip(&texts) {
        panels.push(Panel {
            title,
            x_label,
            y_label: "samples",
            series: vec![
                Series {
                    label: "samples",
                    x: &xs[0],
                    y: &ys[0],
                },
                Series {
                    label: threshold,
                    x: &xs[1],
                    y: &ys[1],
                },
            ],
            colour_slots: &[0, 4],
            ..Panel::default()
        });
    }
    let title = format!(
        "campaign {}: {} samples, seed {} (reference robot, not the dissertation's)",
        report.summary.campaign, report.summary.samples, report.summary.seed
    );
    render_svg(&Figure {
        title: &title,
        panels,
        columns: 2,
    })
}
