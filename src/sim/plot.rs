//! Line charts rendered to standalone SVG text (std only, no fonts, no scripts).
//!
//! A [`Figure`] is a grid of [`Panel`]s; each panel is a line chart with "nice"
//! ticks, a light grid, axis labels, a title and (for more than one series) a
//! legend. Long series are reduced to a few points per pixel column with
//! min/max buckets, so spikes and the envelope of chattering signals survive
//! while a 60 000-sample series costs only ~3000 points in the file.

use std::fmt::{self, Write as _};

/// One line: the points `(x[i], y[i])` for `i < min(x.len(), y.len())`.
/// Non-finite samples (and magnitudes beyond 1e300) are skipped and break the line.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// One chart of the figure grid.
#[derive(Debug, Clone, Default)]
pub(crate) struct Panel<'a> {
    pub title: &'a str,
    /// With units, e.g. "t \[s\]".
    pub x_label: &'a str,
    /// With units, e.g. "e1 \[m\]".
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
    /// Same px per unit on both axes (x–y path plot). Ignored when `y_log` is set.
    pub equal_aspect: bool,
    /// Draw the first series dashed (the reference / target path).
    pub dashed_first: bool,
    /// Plot |y| on a log10 axis; samples with y == 0 are skipped.
    pub y_log: bool,
    /// Palette slot of each series, so one law keeps its colour across panels that show
    /// different subsets; empty (or too short) means series order.
    pub colour_slots: &'a [usize],
}

/// The colour of series `k` of a panel.
fn colour_of(slots: &[usize], k: usize) -> &'static str {
    PALETTE[slots.get(k).copied().unwrap_or(k) % PALETTE.len()]
}

/// A titled grid of panels, `columns` per row (0 is treated as 1).
#[derive(Debug, Clone, Default)]
pub(crate) struct Figure<'a> {
    pub title: &'a str,
    pub panels: Vec<Panel<'a>>,
    pub columns: usize,
}

// Layout in px.
const PANEL_W: f64 = 520.0;
const PANEL_H: f64 = 320.0;
const TITLE_H: f64 = 36.0;
const PLOT_LEFT: f64 = 72.0; // room for y tick labels and the rotated y label
const PLOT_RIGHT: f64 = 16.0;
const PLOT_TOP: f64 = 30.0; // panel title
const PLOT_BOTTOM: f64 = 50.0; // x tick labels and x label
const PLOT_W: f64 = PANEL_W - PLOT_LEFT - PLOT_RIGHT;
const PLOT_H: f64 = PANEL_H - PLOT_TOP - PLOT_BOTTOM;

/// Average advance of an 11 px sans-serif glyph; without a font there are no metrics.
const CHAR_W: f64 = 6.5;
/// At most this many ticks per axis; with steps 1/2/5 this also guarantees at least 4
/// on an extended (non equal-aspect) axis.
const MAX_TICKS: usize = 9;
/// Buckets (pixel columns, ~3.5 per px) per series for the min/max decimation.
const MAX_BUCKETS: usize = 1500;
/// Larger magnitudes are treated like non-finite values: their differences overflow.
const MAX_ABS: f64 = 1e300;

/// Okabe–Ito, in series order; yellow last because it is faint on white.
const PALETTE: [&str; 8] = [
    "#000000", "#E69F00", "#56B4E9", "#009E73", "#D55E00", "#0072B2", "#CC79A7", "#F0E442",
];

/// Renders the figure as a standalone SVG document.
pub(crate) fn render_svg(fig: &Figure) -> String {
    let n = fig.panels.len();
    let cols = fig.columns.clamp(1, n.max(1));
    let rows = n.div_ceil(cols).max(1);
    let top = if fig.title.is_empty() { 0.0 } else { TITLE_H };
    let (w, h) = (cols as f64 * PANEL_W, top + rows as f64 * PANEL_H);

    let mut out = String::with_capacity(256 * 1024);
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" \
         viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\">",
        N(w),
        N(h)
    );
    out.push_str("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    if !fig.title.is_empty() {
        text(
            &mut out,
            w / 2.0,
            24.0,
            " text-anchor=\"middle\" font-size=\"16\" font-weight=\"bold\"",
            fig.title,
        );
    }
    for (i, p) in fig.panels.iter().enumerate() {
        let ox = (i % cols) as f64 * PANEL_W;
        let oy = top + (i / cols) as f64 * PANEL_H;
        render_panel(&mut out, p, ox, oy);
    }
    out.push_str("</svg>\n");
    out
}

/// A number with at most 2 decimals, trailing zeros dropped, never "-0".
struct N(f64);

impl fmt::Display for N {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let c = (self.0 * 100.0).round();
        if !c.is_finite() {
            // Not reachable for drawn values (all finite and inside the figure); keeps the XML valid.
            return f.write_str("0");
        }
        let c = c as i64;
        let a = c.unsigned_abs();
        let (int, frac) = (a / 100, a % 100);
        if c < 0 {
            f.write_str("-")?;
        }
        write!(f, "{int}")?;
        match frac {
            0 => Ok(()),
            _ if frac.is_multiple_of(10) => write!(f, ".{}", frac / 10),
            _ => write!(f, ".{frac:02}"),
        }
    }
}

/// Appends `s` with XML escaping; characters XML 1.0 forbids become U+FFFD.
fn push_escaped(out: &mut String, s: &str) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
}

/// A `<text>` element; `attrs` are extra attributes written verbatim (constants only).
fn text(out: &mut String, x: f64, y: f64, attrs: &str, content: &str) {
    let _ = write!(out, "<text x=\"{}\" y=\"{}\"{attrs}>", N(x), N(y));
    push_escaped(out, content);
    out.push_str("</text>\n");
}

fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS
}

// ---------------------------------------------------------------- ticks

#[derive(Debug, Clone)]
struct Tick {
    v: f64,
    label: String,
}

/// A tick step m·10^e with m in {1, 2, 5}, kept as integers so labels are exact.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    m: i64,
    e: i32,
}

impl Step {
    fn value(self) -> f64 {
        scaled(self.m, self.e)
    }

    fn next(self) -> Step {
        match self.m {
            1 => Step { m: 2, e: self.e },
            2 => Step { m: 5, e: self.e },
            _ => Step {
                m: 1,
                e: self.e + 1,
            },
        }
    }
}

/// q·10^e; dividing by an exact power of ten gives correctly rounded decimals (0.3, not 0.30000000000000004).
fn scaled(q: i64, e: i32) -> f64 {
    if e >= 0 {
        q as f64 * 10f64.powi(e)
    } else {
        q as f64 / 10f64.powi(-e)
    }
}

/// Widens a zero (or numerically zero) range so it can be scaled and ticked.
fn pad_if_flat(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > lo.abs().max(hi.abs()) * 1e-9 && span > 1e-200 {
        return (lo, hi);
    }
    let c = (lo + hi) / 2.0;
    let d = if c.abs() < 1e-200 { 1.0 } else { c.abs() * 0.1 };
    (c - d, c + d)
}

/// First and last index i of the ticks i·step that cover [lo, hi] (`extend`) or lie inside it.
/// The tolerance keeps 0.3/0.1 = 2.9999999999999996 from adding or losing a tick.
fn tick_range(lo: f64, hi: f64, step: f64, extend: bool) -> (i64, i64) {
    const EPS: f64 = 1e-9;
    let (a, b) = (lo / step, hi / step);
    if extend {
        ((a + EPS).floor() as i64, (b - EPS).ceil() as i64)
    } else {
        ((a - EPS).ceil() as i64, (b + EPS).floor() as i64)
    }
}

/// The smallest 1/2/5 step that gives at most `max_ticks` ticks.
fn choose_step(lo: f64, hi: f64, max_ticks: usize, extend: bool) -> Step {
    let raw = (hi - lo) / (max_ticks - 1) as f64;
    // Start one decade below the raw step and walk up: a handful of iterations.
    let mut step = Step {
        m: 1,
        e: raw.log10().floor() as i32 - 1,
    };
    loop {
        let (i0, i1) = tick_range(lo, hi, step.value(), extend);
        if i1 - i0 < max_ticks as i64 {
            return step;
        }
        step = step.next();
    }
}

/// Ticks of `step` covering (`extend`, axis limits move to the outer ticks) or inside [lo, hi].
fn make_ticks(lo: f64, hi: f64, step: Step, extend: bool) -> (f64, f64, Vec<Tick>) {
    let (i0, i1) = tick_range(lo, hi, step.value(), extend);
    let qs: Vec<i64> = (i0..=i1).map(|i| i * step.m).collect();
    let max_abs = scaled(qs.iter().map(|q| q.abs()).max().unwrap_or(0), step.e);
    // Fixed notation for "ordinary" magnitudes, scientific (2e-3) for small and large ones.
    let sci = max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-2);
    let ticks = qs
        .iter()
        .map(|&q| Tick {
            v: scaled(q, step.e),
            label: tick_label(q, step.e, sci),
        })
        .collect();
    if extend {
        (
            scaled(i0 * step.m, step.e),
            scaled(i1 * step.m, step.e),
            ticks,
        )
    } else {
        (lo, hi, ticks)
    }
}

/// Nice ticks for a linear axis whose limits are extended to the outer ticks.
fn linear_ticks(lo: f64, hi: f64) -> (f64, f64, Vec<Tick>) {
    let (lo, hi) = pad_if_flat(lo, hi);
    make_ticks(lo, hi, choose_step(lo, hi, MAX_TICKS, true), true)
}

/// Label for q·10^e, built from the integers so there is no float noise. Fixed notation
/// keeps the step's decimals on the whole axis ("0.010"); scientific drops trailing zeros ("1.5e-5").
fn tick_label(q: i64, e: i32, sci: bool) -> String {
    if q == 0 {
        return "0".to_string();
    }
    let sign = if q < 0 { "-" } else { "" };
    let digits = q.unsigned_abs().to_string();
    if sci {
        let exp = e as i64 + digits.len() as i64 - 1;
        let (first, rest) = digits.trim_end_matches('0').split_at(1);
        if rest.is_empty() {
            format!("{sign}{first}e{exp}")
        } else {
            format!("{sign}{first}.{rest}e{exp}")
        }
    } else if e >= 0 {
        format!("{sign}{digits}{}", "0".repeat(e as usize))
    } else {
        let dec = (-e) as usize;
        let padded = format!("{digits:0>width$}", width = dec + 1);
        let (int, frac) = padded.split_at(padded.len() - dec);
        format!("{sign}{int}.{frac}")
    }
}

/// Decade ticks for a log axis, in log10 units: (lo, hi, ticks, minor grid lines).
fn log_ticks(lmin: f64, lmax: f64) -> (f64, f64, Vec<Tick>, Vec<f64>) {
    let lo = lmin.floor() as i64;
    let mut hi = lmax.ceil() as i64;
    if hi <= lo {
        hi = lo + 1;
    }
    // Decades per tick: 1, 2, 5, 10, ... so that many decades still give few labels.
    let mut step = Step { m: 1, e: 0 };
    let (a, b, s) = loop {
        let s = step.m * 10i64.pow(step.e as u32);
        let (a, b) = (lo.div_euclid(s), -((-hi).div_euclid(s)));
        if b - a < MAX_TICKS as i64 {
            break (a, b, s);
        }
        step = step.next();
    };
    // One notation per axis: "0.01 0.1 1 10" when all fit, else "1e-3 1e-2 ... 1e0".
    let fixed = (-2..=2).contains(&(a * s)) && (-2..=2).contains(&(b * s));
    let ticks = (a..=b)
        .map(|k| {
            let p = k * s;
            let label = if fixed {
                tick_label(1, p as i32, false)
            } else {
                format!("1e{p}")
            };
            Tick { v: p as f64, label }
        })
        .collect();
    // Minor lines at 2..9 × 10^k help reading values when only a few decades are shown.
    let mut minor = Vec::new();
    if s == 1 && b - a <= 6 {
        for k in a..b {
            for d in 2..=9 {
                minor.push(k as f64 + (d as f64).log10());
            }
        }
    }
    ((a * s) as f64, (b * s) as f64, ticks, minor)
}

// ---------------------------------------------------------------- layout

#[derive(Debug, Clone, Copy)]
struct Rect {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
}

fn plot_rect(ox: f64, oy: f64) -> Rect {
    Rect {
        x: ox + PLOT_LEFT,
        y: oy + PLOT_TOP,
        w: PLOT_W,
        h: PLOT_H,
    }
}

/// Maps data values `lo..hi` linearly to pixels `p0..p1`.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    p0: f64,
    p1: f64,
    ticks: Vec<Tick>,
    minor: Vec<f64>,
}

impl Axis {
    fn px(&self, v: f64) -> f64 {
        self.p0 + (v - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0)
    }
}

/// A series cut to its common length, with y already on the plotted scale
/// (log10|y| for log panels) and NaN wherever a sample cannot be drawn.
struct Prepared<'a> {
    label: &'a str,
    x: &'a [f64],
    y: Vec<f64>,
}

impl<'a> Prepared<'a> {
    fn new(s: &Series<'a>, y_log: bool) -> Self {
        let n = s.x.len().min(s.y.len());
        let y = s.y[..n]
            .iter()
            .map(|&v| {
                let a = v.abs();
                match (y_log, plottable(v)) {
                    (false, true) => v,
                    (true, true) if a > 0.0 => a.log10(),
                    _ => f64::NAN,
                }
            })
            .collect();
        Prepared {
            label: s.label,
            x: &s.x[..n],
            y,
        }
    }

    fn point(&self, i: usize) -> Option<(f64, f64)> {
        let (x, y) = (self.x[i], self.y[i]);
        (plottable(x) && y.is_finite()).then_some((x, y))
    }
}

fn axes_for<'a>(p: &Panel<'a>, plot: Rect) -> (Vec<Prepared<'a>>, Axis, Axis) {
    let data: Vec<Prepared> = p.series.iter().map(|s| Prepared::new(s, p.y_log)).collect();
    let (ax, ay) = layout_axes(&data, plot, p.equal_aspect && !p.y_log, p.y_log);
    (data, ax, ay)
}

fn layout_axes(data: &[Prepared], plot: Rect, equal_aspect: bool, y_log: bool) -> (Axis, Axis) {
    let mut xr: Option<(f64, f64)> = None;
    let mut yr: Option<(f64, f64)> = None;
    let grow =
        |r: Option<(f64, f64)>, v: f64| Some(r.map_or((v, v), |(a, b)| (a.min(v), b.max(v))));
    for s in data {
        for i in 0..s.x.len() {
            if let Some((x, y)) = s.point(i) {
                xr = grow(xr, x);
                yr = grow(yr, y);
            }
        }
    }
    // No drawable data: show an empty unit box.
    let (x_lo, x_hi) = xr.unwrap_or((0.0, 1.0));
    let (y_lo, y_hi) = yr.unwrap_or((0.0, 1.0));
    let axis = |lo, hi, p0, p1, ticks, minor| Axis {
        lo,
        hi,
        p0,
        p1,
        ticks,
        minor,
    };
    let (x0, x1) = (plot.x, plot.x + plot.w);
    let (y0, y1) = (plot.y + plot.h, plot.y); // pixel y grows downwards

    if equal_aspect {
        let (x_lo, x_hi) = pad_if_flat(x_lo, x_hi);
        let (y_lo, y_hi) = pad_if_flat(y_lo, y_hi);
        // 5% margin so the path does not run along the frame.
        let (xs, ys) = ((x_hi - x_lo) * 1.1, (y_hi - y_lo) * 1.1);
        let scale = (plot.w / xs).min(plot.h / ys); // px per unit, the same on both axes
        let (xs, ys) = (plot.w / scale, plot.h / scale);
        let (xc, yc) = ((x_lo + x_hi) / 2.0, (y_lo + y_hi) / 2.0);
        let (x_lo, x_hi, y_lo, y_hi) = (xc - xs / 2.0, xc + xs / 2.0, yc - ys / 2.0, yc + ys / 2.0);
        // One step on both axes so the grid cells are square; the coarser one keeps labels apart.
        let sx = choose_step(x_lo, x_hi, MAX_TICKS, false);
        let sy = choose_step(y_lo, y_hi, MAX_TICKS, false);
        let step = if sx.value() >= sy.value() { sx } else { sy };
        let (_, _, xt) = make_ticks(x_lo, x_hi, step, false);
        let (_, _, yt) = make_ticks(y_lo, y_hi, step, false);
        return (
            axis(x_lo, x_hi, x0, x1, xt, vec![]),
            axis(y_lo, y_hi, y0, y1, yt, vec![]),
        );
    }

    let (lo, hi, xt) = linear_ticks(x_lo, x_hi);
    let ax = axis(lo, hi, x0, x1, xt, vec![]);
    let ay = if y_log {
        let (lo, hi, yt, minor) = log_ticks(y_lo, y_hi);
        axis(lo, hi, y0, y1, yt, minor)
    } else {
        let (lo, hi, yt) = linear_ticks(y_lo, y_hi);
        axis(lo, hi, y0, y1, yt, vec![])
    };
    (ax, ay)
}

// ---------------------------------------------------------------- decimation

/// Reduces a series to the points worth drawing, split into unbroken runs.
///
/// When x is non-decreasing (a time axis) the buckets are `MAX_BUCKETS` equal columns of the
/// x axis `x_lo..x_hi` and each keeps its samples of smallest and largest y. Otherwise (an x–y
/// path) the buckets are runs of consecutive samples and keep the extremes of x and of y.
/// Kept samples stay in their original order, and every run keeps its first and last sample.
/// Unlike every-Nth sampling this keeps spikes and the envelope of chattering signals.
///
/// A non-finite sample breaks the line, except inside one bucket, where the gap is narrower
/// than a pixel column; this bounds the output even for data riddled with NaNs.
fn decimate(s: &Prepared, x_lo: f64, x_hi: f64) -> Vec<Vec<(f64, f64)>> {
    let n = s.x.len();
    let mut monotone = true;
    let mut prev = f64::NEG_INFINITY;
    for (x, _) in (0..n).filter_map(|i| s.point(i)) {
        if x < prev {
            monotone = false;
            break;
        }
        prev = x;
    }
    let chunk = n.div_ceil(MAX_BUCKETS / 2).max(1); // up to 4 points each: same bound as columns
    let key = |i: usize, x: f64| -> usize {
        if monotone {
            let t = (x - x_lo) / (x_hi - x_lo) * MAX_BUCKETS as f64;
            (t.max(0.0) as usize).min(MAX_BUCKETS - 1)
        } else {
            i / chunk
        }
    };

    /// Indices of the extreme samples of the current bucket.
    struct Bucket {
        key: usize,
        lo_y: usize,
        hi_y: usize,
        lo_x: usize,
        hi_x: usize,
    }
    let flush = |b: &Bucket, run: &mut Vec<usize>| {
        let mut idx = [b.lo_y, b.hi_y, b.lo_x, b.hi_x];
        let kept = if monotone {
            &mut idx[..2]
        } else {
            &mut idx[..]
        };
        kept.sort_unstable();
        for &i in kept.iter() {
            if run.last().is_none_or(|&l| i > l) {
                run.push(i);
            }
        }
    };

    let mut runs: Vec<Vec<usize>> = Vec::new();
    let mut run: Vec<usize> = Vec::new();
    let mut bucket: Option<Bucket> = None;
    let mut gap = false; // a non-finite sample since the last finite one
    let mut last = 0; // the last finite sample seen
    for i in 0..n {
        let Some((x, y)) = s.point(i) else {
            gap = true;
            continue;
        };
        let k = key(i, x);
        match &mut bucket {
            Some(b) if b.key == k => {
                if y < s.y[b.lo_y] {
                    b.lo_y = i;
                }
                if y > s.y[b.hi_y] {
                    b.hi_y = i;
                }
                if x < s.x[b.lo_x] {
                    b.lo_x = i;
                }
                if x > s.x[b.hi_x] {
                    b.hi_x = i;
                }
            }
            _ => {
                if let Some(b) = bucket.take() {
                    flush(&b, &mut run);
                }
                if gap && !run.is_empty() {
                    if run.last() != Some(&last) {
                        run.push(last);
                    }
                    runs.push(std::mem::take(&mut run));
                }
                if run.is_empty() {
                    run.push(i);
                }
                bucket = Some(Bucket {
                    key: k,
                    lo_y: i,
                    hi_y: i,
                    lo_x: i,
                    hi_x: i,
                });
            }
        }
        gap = false;
        last = i;
    }
    if let Some(b) = bucket {
        flush(&b, &mut run);
    }
    if !run.is_empty() {
        if run.last() != Some(&last) {
            run.push(last);
        }
        runs.push(run);
    }
    runs.into_iter()
        .map(|r| r.into_iter().map(|i| (s.x[i], s.y[i])).collect())
        .collect()
}

// ---------------------------------------------------------------- drawing

fn render_panel(out: &mut String, p: &Panel, ox: f64, oy: f64) {
    let plot = plot_rect(ox, oy);
    let (data, ax, ay) = axes_for(p, plot);
    let (left, right, top, bottom) = (plot.x, plot.x + plot.w, plot.y, plot.y + plot.h);

    // Grid first, so the data is drawn over it.
    let mut d = String::new();
    for &v in &ay.minor {
        let _ = write!(d, "M{} {}H{}", N(left), N(ay.px(v)), N(right));
    }
    if !d.is_empty() {
        let _ = writeln!(out, "<path d=\"{d}\" stroke=\"#f0f0f0\" fill=\"none\"/>");
    }
    d.clear();
    for t in &ax.ticks {
        let _ = write!(d, "M{} {}V{}", N(ax.px(t.v)), N(top), N(bottom));
    }
    for t in &ay.ticks {
        let _ = write!(d, "M{} {}H{}", N(left), N(ay.px(t.v)), N(right));
    }
    if !d.is_empty() {
        let _ = writeln!(out, "<path d=\"{d}\" stroke=\"#dddddd\" fill=\"none\"/>");
    }

    // Data. The pixel runs are kept for placing the legend.
    let mut drawn: Vec<Vec<(f64, f64)>> = Vec::new();
    for (k, s) in data.iter().enumerate() {
        let colour = colour_of(p.colour_slots, k);
        let dash = if p.dashed_first && k == 0 {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "<g fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.3\" stroke-linejoin=\"round\"{dash}>"
        );
        for run in decimate(s, ax.lo, ax.hi) {
            let pts: Vec<(f64, f64)> = run.iter().map(|&(x, y)| (ax.px(x), ay.px(y))).collect();
            if let [(x, y)] = pts[..] {
                // A lone sample has no line to draw: mark it with a dot.
                let _ = writeln!(
                    out,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"1.5\" fill=\"{colour}\" stroke=\"none\"/>",
                    N(x),
                    N(y)
                );
            } else {
                out.push_str("<polyline points=\"");
                for (j, &(x, y)) in pts.iter().enumerate() {
                    if j > 0 {
                        out.push(' ');
                    }
                    let _ = write!(out, "{},{}", N(x), N(y));
                }
                out.push_str("\"/>\n");
            }
            drawn.push(pts);
        }
        out.push_str("</g>\n");
    }

    // Frame and outward tick marks.
    let _ = writeln!(
        out,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444444\"/>",
        N(left),
        N(top),
        N(plot.w),
        N(plot.h)
    );
    d.clear();
    for t in &ax.ticks {
        let _ = write!(d, "M{} {}v4", N(ax.px(t.v)), N(bottom));
    }
    for t in &ay.ticks {
        let _ = write!(d, "M{} {}h-4", N(left), N(ay.px(t.v)));
    }
    if !d.is_empty() {
        let _ = writeln!(out, "<path d=\"{d}\" stroke=\"#444444\" fill=\"none\"/>");
    }

    // Tick labels, axis labels, title.
    out.push_str("<g font-size=\"11\" fill=\"#222222\" text-anchor=\"middle\">\n");
    for t in &ax.ticks {
        text(out, ax.px(t.v), bottom + 16.0, "", &t.label);
    }
    out.push_str("</g>\n<g font-size=\"11\" fill=\"#222222\" text-anchor=\"end\">\n");
    for t in &ay.ticks {
        // +4 centres the digits on the tick without relying on dominant-baseline support.
        text(out, left - 6.0, ay.px(t.v) + 4.0, "", &t.label);
    }
    out.push_str("</g>\n");
    let mid_x = left + plot.w / 2.0;
    let mid_y = top + plot.h / 2.0;
    text(
        out,
        mid_x,
        oy + PANEL_H - 10.0,
        " text-anchor=\"middle\" font-size=\"12\"",
        p.x_label,
    );
    // Keep the rotated y label clear of the widest y tick label (it spans ~9 px left of x).
    let widest = ay.ticks.iter().map(|t| t.label.len()).max().unwrap_or(0) as f64;
    let y_lab_x = ox + (PLOT_LEFT - 12.0 - widest * CHAR_W).clamp(10.0, 16.0);
    let rot = format!(
        " text-anchor=\"middle\" font-size=\"12\" transform=\"rotate(-90 {} {})\"",
        N(y_lab_x),
        N(mid_y)
    );
    text(out, y_lab_x, mid_y, &rot, p.y_label);
    text(
        out,
        mid_x,
        oy + 20.0,
        " text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\"",
        p.title,
    );

    if data.len() > 1 {
        legend(out, &data, plot, p.dashed_first, p.colour_slots, &drawn);
    }
}

/// Legend box in the plot corner that covers the fewest drawn line pieces.
fn legend(
    out: &mut String,
    data: &[Prepared],
    plot: Rect,
    dashed_first: bool,
    colour_slots: &[usize],
    drawn: &[Vec<(f64, f64)>],
) {
    const ROW: f64 = 15.0;
    const PAD: f64 = 6.0;
    let chars = data
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let w = PAD + 22.0 + 5.0 + chars as f64 * CHAR_W + PAD;
    let h = PAD + data.len() as f64 * ROW + PAD / 2.0;
    let (l, r, t, b) = (
        plot.x + PAD,
        plot.x + plot.w - PAD - w,
        plot.y + PAD,
        plot.y + plot.h - PAD - h,
    );
    // Preference order on ties: top right, top left, bottom right, bottom left.
    let corners = [(r, t), (l, t), (r, b), (l, b)];
    let covered = |&(cx, cy): &(f64, f64)| {
        let area = Rect { x: cx, y: cy, w, h };
        let pieces = drawn.iter().map(|run| match run.as_slice() {
            [p] => usize::from(crosses(area, *p, *p)),
            run => run.windows(2).filter(|s| crosses(area, s[0], s[1])).count(),
        });
        pieces.sum::<usize>()
    };
    let mut best = corners[0];
    let mut best_count = covered(&best);
    for c in &corners[1..] {
        let n = covered(c);
        if n < best_count {
            best = *c;
            best_count = n;
        }
    }
    let (x, y) = best;
    let _ = writeln!(
        out,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"white\" fill-opacity=\"0.85\" \
         stroke=\"#999999\" stroke-width=\"0.8\"/>",
        N(x),
        N(y),
        N(w),
        N(h)
    );
    for (k, s) in data.iter().enumerate() {
        let colour = colour_of(colour_slots, k);
        let dash = if dashed_first && k == 0 {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        let row_y = y + PAD + k as f64 * ROW + ROW / 2.0;
        let _ = writeln!(
            out,
            "<path d=\"M{} {}h22\" stroke=\"{colour}\" stroke-width=\"2\"{dash}/>",
            N(x + PAD),
            N(row_y)
        );
        text(
            out,
            x + PAD + 27.0,
            row_y + 4.0,
            " font-size=\"11\" fill=\"#222222\"",
            s.label,
        );
    }
}

/// Whether the segment a–b touches the rectangle (Liang–Barsky clipping).
fn crosses(r: Rect, a: (f64, f64), b: (f64, f64)) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.x),
        (dx, r.x + r.w - a.0),
        (-dy, a.1 - r.y),
        (dy, r.y + r.h - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false; // parallel to this edge and outside it
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 <= t1
}

#[cfg(test)]
mod tests {
    use super::*;

    // ------------------------------------------------------------ helpers

    /// A small, strict well-formedness check: one root element, balanced and matching tags,
    /// quoted unique attributes, no raw '<', '>' or stray '&' in text or attribute values,
    /// only characters XML 1.0 allows.
    fn check_xml(s: &str) -> Result<(), String> {
        fn check_text(t: &str) -> Result<(), String> {
            if let Some(c) = t.chars().find(|&c| {
                let u = c as u32;
                (u < 0x20 && !matches!(c, '\t' | '\n' | '\r')) || c == '\u{FFFE}' || c == '\u{FFFF}'
            }) {
                return Err(format!("invalid XML char U+{:04X}", c as u32));
            }
            if t.contains('<') || t.contains('>') {
                return Err(format!("raw '<' or '>' in {t:?}"));
            }
            for (i, _) in t.match_indices('&') {
                let rest = &t[i..];
                let named = ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                    .iter()
                    .any(|e| rest.starts_with(e));
                let numeric = rest.starts_with("&#")
                    && rest[2..].find(';').is_some_and(|k| {
                        let body = &rest[2..2 + k];
                        match body.strip_prefix('x') {
                            Some(hex) => {
                                !hex.is_empty() && hex.chars().all(|c| c.is_ascii_hexdigit())
                            }
                            None => !body.is_empty() && body.chars().all(|c| c.is_ascii_digit()),
                        }
                    });
                if !named && !numeric {
                    return Err(format!("raw '&' in {t:?}"));
                }
            }
            Ok(())
        }
        let is_name = |c: char| c.is_ascii_alphanumeric() || matches!(c, ':' | '_' | '-' | '.');
        let mut i = 0;
        if s.starts_with("<?xml") {
            i = s.find("?>").ok_or("unterminated prolog")? + 2;
        }
        let mut stack: Vec<&str> = Vec::new();
        let mut roots = 0;
        while i < s.len() {
            let rest = &s[i..];
            if let Some(close) = rest.strip_prefix("</") {
                let end = close.find('>').ok_or("unterminated end tag")?;
                let name = close[..end].trim_end();
                match stack.pop() {
                    Some(open) if open == name => {}
                    other => return Err(format!("</{name}> closes {other:?}")),
                }
                i += 2 + end + 1;
            } else if let Some(tag) = rest.strip_prefix('<') {
                let name_len = tag.find(|c: char| !is_name(c)).unwrap_or(tag.len());
                let name = &tag[..name_len];
                if name.is_empty() || !name.starts_with(|c: char| c.is_ascii_alphabetic()) {
                    return Err(format!("bad tag name at byte {i}"));
                }
                if stack.is_empty() {
                    roots += 1;
                    if roots > 1 {
                        return Err("more than one root element".into());
                    }
                }
                let mut j = 1 + name_len; // offset in rest
                let mut attrs: Vec<&str> = Vec::new();
                loop {
                    let before = j;
                    while rest[j..].starts_with(|c: char| c.is_ascii_whitespace()) {
                        j += 1;
                    }
                    let r = &rest[j..];
                    if r.starts_with("/>") {
                        j += 2;
                        break;
                    }
                    if r.starts_with('>') {
                        stack.push(name);
                        j += 1;
                        break;
                    }
                    if j == before {
                        return Err(format!("missing space before attribute in <{name}>"));
                    }
                    let an_len = r.find(|c: char| !is_name(c)).unwrap_or(r.len());
                    let an = &r[..an_len];
                    if an.is_empty() {
                        return Err(format!(
                            "bad attribute in <{name}>: {:?}",
                            &r[..r.len().min(20)]
                        ));
                    }
                    if attrs.contains(&an) {
                        return Err(format!("duplicate attribute {an} in <{name}>"));
                    }
                    attrs.push(an);
                    let r = &r[an_len..];
                    let q = r
                        .strip_prefix('=')
                        .ok_or(format!("attribute {an} without '='"))?;
                    let quote = q.chars().next().filter(|&c| c == '"' || c == '\'');
                    let quote = quote.ok_or(format!("attribute {an} not quoted"))?;
                    let end = q[1..]
                        .find(quote)
                        .ok_or(format!("attribute {an} unterminated"))?;
                    let value = &q[1..1 + end];
                    if value.contains('<') {
                        return Err(format!("'<' in attribute {an}"));
                    }
                    check_text(&value.replace('>', ""))?;
                    j += an_len + 1 + 1 + end + 1;
                }
                i += j;
            } else {
                let end = rest.find('<').unwrap_or(rest.len());
                let t = &rest[..end];
                if stack.is_empty() && !t.trim().is_empty() {
                    return Err(format!("text outside the root: {t:?}"));
                }
                check_text(t)?;
                i += end;
            }
        }
        if !stack.is_empty() {
            return Err(format!("unclosed elements {stack:?}"));
        }
        if roots != 1 {
            return Err("no root element".into());
        }
        Ok(())
    }

    fn assert_valid(svg: &str) {
        if let Err(e) = check_xml(svg) {
            panic!("not well-formed: {e}");
        }
        assert!(svg.contains("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        for bad in ["NaN", "inf", "e+"] {
            assert!(!svg.contains(bad), "output contains {bad:?}");
        }
    }

    /// All numbers inside the coordinate-like attributes of the document.
    fn coordinate_numbers(svg: &str) -> Vec<String> {
        let mut nums = Vec::new();
        for attr in ["points=\"", " d=\"", " x=\"", " y=\"", " cx=\"", " cy=\""] {
            for part in svg.split(attr).skip(1) {
                let value = &part[..part.find('"').unwrap()];
                for tok in value.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-')) {
                    if !tok.is_empty() {
                        nums.push(tok.to_string());
                    }
                }
            }
        }
        nums
    }

    /// The polylines of the series drawn in `colour` (one group per series).
    fn polylines(svg: &str, colour: &str) -> Vec<Vec<(f64, f64)>> {
        let start = svg
            .find(&format!("<g fill=\"none\" stroke=\"{colour}\""))
            .expect("series group");
        let end = start + svg[start..].find("</g>").unwrap();
        svg[start..end]
            .split("points=\"")
            .skip(1)
            .map(|p| {
                p[..p.find('"').unwrap()]
                    .split(' ')
                    .map(|xy| {
                        let (a, b) = xy.split_once(',').unwrap();
                        (a.parse().unwrap(), b.parse().unwrap())
                    })
                    .collect()
            })
            .collect()
    }

    fn one_panel<'a>(series: Vec<Series<'a>>) -> Figure<'a> {
        Figure {
            title: "",
            panels: vec![Panel {
                title: "p",
                x_label: "t [s]",
                y_label: "y [m]",
                series,
                ..Default::default()
            }],
            columns: 1,
        }
    }

    fn time(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 / 1000.0).collect()
    }

    /// 0.5 Hz sine with ±0.05 chatter at 1 kHz and two spikes.
    fn chattering(n: usize) -> (Vec<f64>, Vec<f64>) {
        let t = time(n);
        let mut y: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                (std::f64::consts::PI * t).sin() + if i.is_multiple_of(2) { 0.05 } else { -0.05 }
            })
            .collect();
        y[12_345] = 7.5;
        y[40_001] = -6.25;
        (t, y)
    }

    // ------------------------------------------------------------ the checker itself

    #[test]
    fn checker_rejects_broken_xml() {
        assert!(check_xml("<a><b/></a>").is_ok());
        assert!(check_xml("<a x=\"1\" y='&amp;'>t &lt; &#955; &#x3bb;</a>").is_ok());
        for bad in [
            "<a><b></a>",
            "<a>",
            "<a></a><b/>",
            "<a x=1/>",
            "<a x=\"1/>",
            "<a x=\"1\" x=\"2\"/>",
            "<a x=\"1\"y=\"2\"/>",
            "<a>a & b</a>",
            "<a>a < b</a>",
            "<a>a > b</a>",
            "<a t=\"a<b\"/>",
            "<a>&nbsp;</a>",
            "<a>\u{1}</a>",
            "text<a/>",
        ] {
            assert!(check_xml(bad).is_err(), "accepted {bad:?}");
        }
    }

    // ------------------------------------------------------------ ticks

    fn is_nice_step(step: f64) -> bool {
        let e = step.log10().floor();
        let m = step / 10f64.powf(e);
        [1.0, 2.0, 5.0, 10.0].iter().any(|&n| (m - n).abs() < 1e-9)
    }

    #[test]
    fn ticks_are_nice_cover_the_range_and_have_clean_labels() {
        for (lo, hi) in [
            (0.0, 1.0),
            (-0.013, 0.021),
            (1e-5, 3e-5),
            (0.0, 60.0),
            (-3.2, 3.2),
            (0.1, 0.3),
            (0.0, 0.004),
        ] {
            let (a, b, ticks) = linear_ticks(lo, hi);
            let n = ticks.len();
            assert!((4..=10).contains(&n), "{lo}..{hi}: {n} ticks");
            assert!(a <= lo && b >= hi, "{lo}..{hi}: axis {a}..{b}");
            assert_eq!((ticks[0].v, ticks[n - 1].v), (a, b));
            let step = ticks[1].v - ticks[0].v;
            assert!(is_nice_step(step), "{lo}..{hi}: step {step}");
            for t in &ticks {
                let k = t.v / step;
                assert!(
                    (k - k.round()).abs() < 1e-6,
                    "{lo}..{hi}: {} is not a multiple of {step}",
                    t.v
                );
                // The label reads back as the tick value and has no float noise.
                let back: f64 = t.label.parse().unwrap();
                assert!(
                    (back - t.v).abs() <= step * 1e-9,
                    "{lo}..{hi}: label {} for {}",
                    t.label,
                    t.v
                );
                assert!(t.label.len() <= 8, "long label {}", t.label);
                assert!(
                    !t.label.contains("0000") && !t.label.contains("9999"),
                    "noisy label {}",
                    t.label
                );
            }
        }
    }

    fn labels(lo: f64, hi: f64) -> Vec<String> {
        linear_ticks(lo, hi)
            .2
            .into_iter()
            .map(|t| t.label)
            .collect()
    }

    #[test]
    fn tick_labels_exact() {
        assert_eq!(labels(0.0, 1.0), ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        assert_eq!(labels(0.0, 60.0), ["0", "10", "20", "30", "40", "50", "60"]);
        assert_eq!(
            labels(1e-5, 3e-5),
            ["1e-5", "1.5e-5", "2e-5", "2.5e-5", "3e-5"]
        );
        assert_eq!(
            labels(-3.2, 3.2),
            ["-4", "-3", "-2", "-1", "0", "1", "2", "3", "4"]
        );
        assert_eq!(
            labels(-0.013, 0.021),
            [
                "-0.015", "-0.010", "-0.005", "0", "0.005", "0.010", "0.015", "0.020", "0.025"
            ]
        );
        assert_eq!(
            labels(0.0, 0.004),
            [
                "0", "5e-4", "1e-3", "1.5e-3", "2e-3", "2.5e-3", "3e-3", "3.5e-3", "4e-3"
            ]
        );
        assert_eq!(
            labels(0.0, 250_000.0),
            ["0", "5e4", "1e5", "1.5e5", "2e5", "2.5e5"]
        );
        assert_eq!(tick_label(3, -1, false), "0.3");
        assert_eq!(tick_label(-25, -4, true), "-2.5e-3");
        assert_eq!(tick_label(120, 0, false), "120");
    }

    #[test]
    fn flat_and_extreme_ranges_still_tick() {
        for (lo, hi) in [
            (0.0, 0.0),
            (5.0, 5.0),
            (-2e-7, -2e-7),
            (1.0, 1.0 + 1e-15),
            (-1e300, 1e300),
            (1e-250, 1e-250),
        ] {
            let (a, b, ticks) = linear_ticks(lo, hi);
            assert!(a < b && a <= lo && b >= hi, "{lo}..{hi}: {a}..{b}");
            assert!(
                (2..=10).contains(&ticks.len()),
                "{lo}..{hi}: {} ticks",
                ticks.len()
            );
            assert!(ticks.iter().all(|t| t.v.is_finite()));
        }
    }

    #[test]
    fn log_ticks_are_decades() {
        let (lo, hi, ticks, minor) = log_ticks(-5.3, -1.2);
        assert_eq!((lo, hi), (-6.0, -1.0));
        let l: Vec<&str> = ticks.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(l, ["1e-6", "1e-5", "1e-4", "1e-3", "1e-2", "1e-1"]);
        let l: Vec<String> = log_ticks(-1.5, 1.2)
            .2
            .into_iter()
            .map(|t| t.label)
            .collect();
        assert_eq!(l, ["0.01", "0.1", "1", "10", "100"]);
        assert_eq!(minor.len(), 5 * 8);
        // Many decades: labels every few decades, still at most MAX_TICKS.
        let (lo, hi, ticks, _) = log_ticks(-300.0, 12.5);
        assert!(lo <= -300.0 && hi >= 12.5 && ticks.len() <= MAX_TICKS && ticks.len() >= 4);
        // Less than a decade: one full decade.
        let (lo, hi, ticks, _) = log_ticks(0.2, 0.25);
        assert_eq!((lo, hi, ticks.len()), (0.0, 1.0, 2));
    }

    // ------------------------------------------------------------ decimation

    #[test]
    fn decimation_keeps_envelope_spikes_and_ends() {
        let (t, y) = chattering(60_000);
        let s = Prepared::new(
            &Series {
                label: "e",
                x: &t,
                y: &y,
            },
            false,
        );
        let (lo, hi) = (0.0, 60.0);
        let runs = decimate(&s, lo, hi);
        assert_eq!(runs.len(), 1);
        let d = &runs[0];
        assert!(d.len() <= 2 * MAX_BUCKETS + 2, "{} points", d.len());
        assert!(d.len() >= MAX_BUCKETS, "{} points: over-decimated", d.len());
        assert_eq!(d[0], (t[0], y[0]));
        assert_eq!(*d.last().unwrap(), (t[59_999], y[59_999]));
        assert!(d.contains(&(t[12_345], 7.5)) && d.contains(&(t[40_001], -6.25)));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "order lost");
        // Per pixel column, the decimated min and max equal the true ones.
        let col =
            |x: f64| (((x - lo) / (hi - lo) * MAX_BUCKETS as f64) as usize).min(MAX_BUCKETS - 1);
        let mut truth = vec![(f64::INFINITY, f64::NEG_INFINITY); MAX_BUCKETS];
        let mut kept = truth.clone();
        for (&x, &v) in t.iter().zip(&y) {
            let c = &mut truth[col(x)];
            *c = (c.0.min(v), c.1.max(v));
        }
        for &(x, v) in d {
            let c = &mut kept[col(x)];
            *c = (c.0.min(v), c.1.max(v));
        }
        assert_eq!(truth, kept);
    }

    #[test]
    fn decimation_of_a_path_keeps_x_and_y_extremes() {
        // A chattering circle traversed 3 times: x goes back and forth, so buckets are sample runs.
        let n = 60_000;
        let a: Vec<f64> = (0..n)
            .map(|i| i as f64 / n as f64 * 6.0 * std::f64::consts::PI)
            .collect();
        let chat = |i: usize| if i.is_multiple_of(2) { 0.01 } else { -0.01 };
        let mut x: Vec<f64> = a
            .iter()
            .enumerate()
            .map(|(i, a)| a.cos() + chat(i))
            .collect();
        let y: Vec<f64> = a
            .iter()
            .enumerate()
            .map(|(i, a)| a.sin() - chat(i))
            .collect();
        x[777] = 3.0;
        let s = Prepared::new(
            &Series {
                label: "path",
                x: &x,
                y: &y,
            },
            false,
        );
        let d = &decimate(&s, -2.0, 4.0)[0];
        assert!(d.len() <= 2 * MAX_BUCKETS + 2, "{} points", d.len());
        let ext = |f: fn(&(f64, f64)) -> f64, pts: &[(f64, f64)]| {
            pts.iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                })
        };
        let all: Vec<(f64, f64)> = x.iter().copied().zip(y.iter().copied()).collect();
        assert_eq!(ext(|p| p.0, d), ext(|p| p.0, &all));
        assert_eq!(ext(|p| p.1, d), ext(|p| p.1, &all));
        assert!(d.contains(&(3.0, y[777])));
    }

    #[test]
    fn decimation_output_in_svg_spans_the_spikes() {
        let (t, y) = chattering(60_000);
        let fig = one_panel(vec![Series {
            label: "e",
            x: &t,
            y: &y,
        }]);
        let svg = render_svg(&fig);
        assert_valid(&svg);
        let (_, _, ay) = axes_for(&fig.panels[0], plot_rect(0.0, 0.0));
        let lines = polylines(&svg, PALETTE[0]);
        assert_eq!(lines.len(), 1);
        let (lo, hi) = lines[0]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        // Pixel y is flipped: the top spike has the smallest pixel y.
        assert!((lo - ay.px(7.5)).abs() <= 0.006, "{lo} vs {}", ay.px(7.5));
        assert!(
            (hi - ay.px(-6.25)).abs() <= 0.006,
            "{hi} vs {}",
            ay.px(-6.25)
        );
        assert!(lines[0].len() <= 2 * MAX_BUCKETS + 2);
    }

    // ------------------------------------------------------------ robustness

    #[test]
    fn bad_inputs_render_valid_svg() {
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let with_nan = [1.0, 2.0, nan, 4.0, inf, 6.0];
        let constant = [3.0; 6];
        let zeros = [0.0; 6];
        let all_nan = [nan; 6];
        let huge = [1e308, -1e308, 1.0, f64::MAX, f64::MIN_POSITIVE, 2.0];
        let cases: Vec<Vec<Series>> = vec![
            vec![],
            vec![Series {
                label: "empty",
                x: &[],
                y: &[],
            }],
            vec![Series {
                label: "nan",
                x: &t,
                y: &with_nan,
            }],
            vec![Series {
                label: "all nan",
                x: &t,
                y: &all_nan,
            }],
            vec![Series {
                label: "nan x",
                x: &all_nan,
                y: &t,
            }],
            vec![Series {
                label: "const",
                x: &t,
                y: &constant,
            }],
            vec![Series {
                label: "zeros",
                x: &t,
                y: &zeros,
            }],
            vec![Series {
                label: "one",
                x: &[2.5],
                y: &[-1.0],
            }],
            vec![Series {
                label: "mismatch",
                x: &t,
                y: &t[..3],
            }],
            vec![Series {
                label: "mismatch",
                x: &t[..2],
                y: &t,
            }],
            vec![Series {
                label: "huge",
                x: &t,
                y: &huge,
            }],
            vec![Series {
                label: "const x",
                x: &constant,
                y: &t,
            }],
        ];
        for series in &cases {
            for (y_log, equal_aspect, dashed_first) in [
                (false, false, false),
                (true, false, true),
                (false, true, false),
                (true, true, true),
            ] {
                let mut all = series.clone();
                all.push(Series {
                    label: "ok",
                    x: &t,
                    y: &t,
                });
                for s in [series.clone(), all] {
                    let fig = Figure {
                        title: "robust",
                        panels: vec![Panel {
                            title: "p",
                            series: s,
                            y_log,
                            equal_aspect,
                            dashed_first,
                            ..Default::default()
                        }],
                        columns: 1,
                    };
                    assert_valid(&render_svg(&fig));
                }
            }
        }
        // An empty figure and a zero column count are fine too.
        assert_valid(&render_svg(&Figure::default()));
        let fig = Figure {
            title: "x",
            panels: vec![Panel::default(), Panel::default(), Panel::default()],
            columns: 0,
        };
        assert_valid(&render_svg(&fig));
    }

    #[test]
    fn nan_breaks_the_line_and_lone_points_are_dots() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let y = [1.0, 2.0, f64::NAN, 4.0, 5.0, f64::INFINITY, 7.0];
        let svg = render_svg(&one_panel(vec![Series {
            label: "a",
            x: &t,
            y: &y,
        }]));
        assert_valid(&svg);
        let lines = polylines(&svg, PALETTE[0]);
        assert_eq!(lines.iter().map(|l| l.len()).collect::<Vec<_>>(), [2, 2]);
        assert_eq!(
            svg.matches("<circle").count(),
            1,
            "the lone last sample is a dot"
        );
    }

    #[test]
    fn log_axis_plots_magnitudes() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [-1e-3, 0.0, 1e-1, -1e-5];
        let fig = Figure {
            title: "",
            panels: vec![Panel {
                series: vec![Series {
                    label: "e",
                    x: &t,
                    y: &y,
                }],
                y_log: true,
                ..Default::default()
            }],
            columns: 1,
        };
        let svg = render_svg(&fig);
        assert_valid(&svg);
        let (_, _, ay) = axes_for(&fig.panels[0], plot_rect(0.0, 0.0));
        assert_eq!((ay.lo, ay.hi), (-5.0, -1.0));
        let lines = polylines(&svg, PALETTE[0]);
        // The zero sample is skipped, splitting the line; the rest are at log10|y|.
        assert_eq!(svg.matches("<circle").count(), 1);
        assert_eq!(lines.len(), 1);
        assert!(
            (lines[0][0].1 - ay.px(-1.0)).abs() < 0.006
                && (lines[0][1].1 - ay.px(-5.0)).abs() < 0.006
        );
        assert!(svg.contains(">1e-5<") && svg.contains(">1e-1<"));
    }

    // ------------------------------------------------------------ layout

    #[test]
    fn equal_aspect_has_equal_scales() {
        let px_per_unit = |a: &Axis| ((a.p1 - a.p0) / (a.hi - a.lo)).abs();
        // Wide and tall paths exercise both limiting directions.
        for (w, h) in [(10.0, 1.0), (1.0, 10.0), (3.0, 2.0), (0.0, 5.0)] {
            let x = [0.0, w, w, 0.0, 0.0];
            let y = [0.0, 0.0, h, h, 0.0];
            let fig = Figure {
                title: "T",
                panels: vec![Panel {
                    series: vec![Series {
                        label: "box",
                        x: &x,
                        y: &y,
                    }],
                    equal_aspect: true,
                    ..Default::default()
                }],
                columns: 1,
            };
            let (_, ax, ay) = axes_for(&fig.panels[0], plot_rect(0.0, TITLE_H));
            let (sx, sy) = (px_per_unit(&ax), px_per_unit(&ay));
            assert!((sx - sy).abs() < 1e-9 * sx, "{w}x{h}: {sx} vs {sy}");
            assert!(ax.lo <= 0.0 && ax.hi >= w && ay.lo <= 0.0 && ay.hi >= h);
            assert!(ax.ticks.iter().all(|t| t.v >= ax.lo && t.v <= ax.hi));
            // The drawn box has the data's proportions in pixels.
            let svg = render_svg(&fig);
            assert_valid(&svg);
            let p = &polylines(&svg, PALETTE[0])[0];
            let ext = |f: fn(&(f64, f64)) -> f64| {
                let v: Vec<f64> = p.iter().map(f).collect();
                v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().cloned().fold(f64::INFINITY, f64::min)
            };
            assert!((ext(|p| p.0) - w * sx).abs() < 0.02 && (ext(|p| p.1) - h * sy).abs() < 0.02);
            if w > 0.0 {
                assert!(
                    (ext(|p| p.0) / ext(|p| p.1) / (w / h) - 1.0).abs() < 1e-3,
                    "{w}x{h}"
                );
            }
        }
    }

    #[test]
    fn grid_of_panels_and_legend() {
        let t = [0.0, 1.0];
        let s = |label| Series {
            label,
            x: &t,
            y: &t,
        };
        let p = |n: usize| Panel {
            title: "p",
            series: (0..n).map(|_| s("s")).collect(),
            ..Default::default()
        };
        let fig = Figure {
            title: "fig",
            panels: vec![p(1), p(2), p(3), p(1), p(1)],
            columns: 2,
        };
        let svg = render_svg(&fig);
        assert_valid(&svg);
        assert!(
            svg.contains("width=\"1040\" height=\"996\""),
            "2 columns × 3 rows + title"
        );
        // Legend swatches only in the panels with more than one series.
        assert_eq!(svg.matches("h22\"").count(), 2 + 3);
        assert_eq!(svg.matches("stroke-dasharray").count(), 0);
        let fig = Figure {
            title: "",
            panels: vec![Panel {
                dashed_first: true,
                ..p(2)
            }],
            columns: 3,
        };
        let svg = render_svg(&fig);
        assert!(svg.contains("width=\"520\" height=\"320\""));
        assert_eq!(
            svg.matches("stroke-dasharray").count(),
            2,
            "line and its legend swatch"
        );
    }

    #[test]
    fn legend_avoids_lines_not_just_vertices() {
        let r = Rect {
            x: 0.0,
            y: 0.0,
            w: 10.0,
            h: 10.0,
        };
        assert!(
            crosses(r, (-5.0, 5.0), (15.0, 5.0)),
            "passes through without a vertex inside"
        );
        assert!(crosses(r, (5.0, 5.0), (5.0, 5.0)));
        assert!(!crosses(r, (-5.0, 0.0), (0.0, -5.0)) && !crosses(r, (11.0, -1.0), (11.0, 20.0)));
        // Two vertices each: a rising diagonal through the top-right corner and a flat line.
        let t = [0.0, 6.0];
        let up = [0.0, 6.0];
        let flat = [3.0, 3.0];
        let svg = render_svg(&one_panel(vec![
            Series {
                label: "c",
                x: &t,
                y: &flat,
            },
            Series {
                label: "d",
                x: &t,
                y: &up,
            },
        ]));
        let at = svg.find("fill-opacity=\"0.85\"").unwrap();
        let rect = &svg[svg[..at].rfind("<rect").unwrap()..at];
        assert!(
            rect.contains(&format!(
                "x=\"{}\" y=\"{}\"",
                N(PLOT_LEFT + 6.0),
                N(PLOT_TOP + 6.0)
            )),
            "{rect}"
        );
    }

    // ------------------------------------------------------------ text and numbers

    #[test]
    fn text_is_escaped_and_unicode_passes() {
        let t = [0.0, 1.0];
        let fig = Figure {
            title: "Fig <1> & \"q\" 'a'",
            panels: vec![Panel {
                title: "a<b & c>d ζ",
                x_label: "τ [s]",
                y_label: "φ̇ [rad/s]",
                series: vec![
                    Series {
                        label: "a<b & c>d ζ",
                        x: &t,
                        y: &t,
                    },
                    Series {
                        label: "ctl\u{1}",
                        x: &t,
                        y: &t,
                    },
                ],
                ..Default::default()
            }],
            columns: 1,
        };
        let svg = render_svg(&fig);
        assert_valid(&svg);
        assert_eq!(
            svg.matches("a&lt;b &amp; c&gt;d ζ").count(),
            2,
            "title and legend"
        );
        assert!(svg.contains("Fig &lt;1&gt; &amp; &quot;q&quot; &apos;a&apos;"));
        assert!(svg.contains(">τ [s]<") && svg.contains(">φ\u{307} [rad/s]<"));
        assert!(svg.contains("ctl\u{FFFD}"));
        assert!(!svg.contains("a<b"));
    }

    #[test]
    fn numbers_have_at_most_two_decimals() {
        assert_eq!(N(1.0).to_string(), "1");
        assert_eq!(N(-0.001).to_string(), "0");
        assert_eq!(N(12.345_678).to_string(), "12.35");
        assert_eq!(N(-3.1).to_string(), "-3.1");
        assert_eq!(N(0.05).to_string(), "0.05");
        assert_eq!(N(f64::NAN).to_string(), "0");
        let (t, y) = chattering(60_000);
        let svg = render_svg(&one_panel(vec![Series {
            label: "e",
            x: &t,
            y: &y,
        }]));
        let nums = coordinate_numbers(&svg);
        assert!(nums.len() > 2 * MAX_BUCKETS);
        for n in &nums {
            let decimals = n.split_once('.').map_or(0, |(_, f)| f.len());
            assert!(
                decimals <= 2 && n.parse::<f64>().is_ok(),
                "bad coordinate {n:?}"
            );
        }
    }

    #[test]
    fn output_is_deterministic() {
        let (t, y) = chattering(60_000);
        let fig = one_panel(vec![
            Series {
                label: "a",
                x: &t,
                y: &y,
            },
            Series {
                label: "b",
                x: &y,
                y: &t,
            },
        ]);
        assert_eq!(render_svg(&fig), render_svg(&fig));
    }

    /// The size budget for the dissertation's biggest figure: 4 panels × 5 chattering
    /// series × 60 000 samples.
    #[test]
    fn big_figure_stays_small() {
        let n = 60_000;
        let t = time(n);
        let ys: Vec<Vec<f64>> = (0..5)
            .map(|k| {
                (0..n)
                    .map(|i| {
                        let chat = if (i + k).is_multiple_of(2) {
                            0.02
                        } else {
                            -0.02
                        };
                        (t[i] * (k + 1) as f64 * 0.7).sin() * 0.1
                            + chat * (1.0 + k as f64)
                            + (i % 997) as f64 * 1e-6
                    })
                    .collect()
            })
            .collect();
        let labels = ["ref", "e1", "e2", "e3", "u"];
        let panel = |y_log| Panel {
            title: "errors",
            x_label: "t [s]",
            y_label: "e [m]",
            series: (0..5)
                .map(|k| Series {
                    label: labels[k],
                    x: &t,
                    y: &ys[k],
                })
                .collect(),
            dashed_first: true,
            y_log,
            ..Default::default()
        };
        let fig = Figure {
            title: "big",
            panels: vec![panel(false), panel(true), panel(false), panel(false)],
            columns: 2,
        };
        let svg = render_svg(&fig);
        assert_valid(&svg);
        assert!(svg.len() < 1_500_000, "{} bytes", svg.len());
    }
}
