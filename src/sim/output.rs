//! What a run leaves behind: a CSV time series, the dissertation's figure types as SVG, and a
//! plain-text table of the figures of merit.

use std::fmt::Write as _;
use std::io::{self, Write};

use super::plot::{Figure, Panel, Series, render_svg};
use super::{LawReport, Run};
use crate::record::columns::{self, Cell};
use crate::record::{EstimateSample, Sample};

/// Writes the run as CSV, one row per control instant, units in the header (the columns of
/// `record::columns`). Beside the trajectory: the network's output f̂, the function it stands for
/// f_true and the disturbance's term in the same error equation f_tau_d (N·m, m/s² for ch2;
/// empty where there is none), the adaptive gains Γ̂ [m/s] and ϒ̂ [N·m] (ch4) and whether the
/// command was saturated and whether an adapted quantity sat on a bound (0/1); with an
/// estimator, its estimate beside the truth and the sensor readings it was fed.
pub fn write_csv(run: &Run, out: &mut impl Write) -> io::Result<()> {
    let columns = columns::of(&run.samples);
    let mut sep = "";
    for c in columns.clone() {
        write!(out, "{sep}{}", c.name)?;
        sep = ",";
    }
    writeln!(out)?;
    for s in &run.samples {
        let mut sep = "";
        for c in columns.clone() {
            match (c.read)(s) {
                Cell::Value(v) => write!(out, "{sep}{v}")?,
                Cell::Blank => write!(out, "{sep}")?,
            }
            sep = ",";
        }
        writeln!(out)?;
    }
    Ok(())
}

/// Columns of a run, for plotting.
struct Columns {
    t: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    xd: Vec<f64>,
    yd: Vec<f64>,
    e: [Vec<f64>; 2],
    s: [Vec<f64>; 2],
    tau: [Vec<f64>; 2],
}

impl Columns {
    fn of(run: &Run) -> Columns {
        let col = |f: &dyn Fn(&Sample) -> f64| run.samples.iter().map(f).collect::<Vec<_>>();
        Columns {
            t: col(&|s| s.t_s),
            x: col(&|s| s.pose.x_m),
            y: col(&|s| s.pose.y_m),
            xd: col(&|s| s.target_m[0]),
            yd: col(&|s| s.target_m[1]),
            e: [col(&|s| s.e_m[0]), col(&|s| s.e_m[1])],
            s: [col(&|s| s.s_rad_s[0]), col(&|s| s.s_rad_s[1])],
            tau: [col(&|s| s.torque_nm[0]), col(&|s| s.torque_nm[1])],
        }
    }
}

/// One law on one scenario: path against target, e1/e2 and the wheel torques over the whole
/// run and after the transient (t ≥ T/3, where the dissertation's figures zoom in), and
/// s1/s2 after the transient for the laws that have s.
pub fn run_figure(scenario: &str, run: &Run) -> String {
    let c = Columns::of(run);
    let name = run.law.name();
    let title = format!("{scenario}: {name} (reference robot, not the dissertation's)");
    let from =
        c.t.partition_point(|&t| t < c.t.last().copied().unwrap_or(0.0) / 3.0);
    fn two<'a>(
        t: &'a [f64],
        label: [&'a str; 2],
        ys: &'a [Vec<f64>; 2],
        from: usize,
    ) -> Vec<Series<'a>> {
        vec![
            Series {
                label: label[0],
                x: &t[from..],
                y: &ys[0][from..],
            },
            Series {
                label: label[1],
                x: &t[from..],
                y: &ys[1][from..],
            },
        ]
    }
    let pair = |label, ys, from| two(&c.t, label, ys, from);
    let panel = time_panel;
    let mut panels = vec![
        Panel {
            title: "path of M against the target D",
            x_label: "x [m]",
            y_label: "y [m]",
            series: vec![
                Series {
                    label: "target D",
                    x: &c.xd,
                    y: &c.yd,
                },
                Series {
                    label: "robot M",
                    x: &c.x,
                    y: &c.y,
                },
            ],
            equal_aspect: true,
            dashed_first: true,
            ..Panel::default()
        },
        panel(
            "tracking error e = ζ − ζ_d",
            "e [m]",
            pair(["e1", "e2"], &c.e, 0),
        ),
        panel(
            "tracking error after the transient",
            "e [m]",
            pair(["e1", "e2"], &c.e, from),
        ),
    ];
    if run.law.has_velocity_error() {
        panels.push(panel(
            "velocity error s = v − v_c after the transient",
            "s [rad/s]",
            pair(["s1", "s2"], &c.s, from),
        ));
    }
    panels.push(panel(
        "wheel torques",
        "τ [N·m]",
        pair(["τ_R", "τ_L"], &c.tau, 0),
    ));
    panels.push(panel(
        "wheel torques after the transient",
        "τ [N·m]",
        pair(["τ_R", "τ_L"], &c.tau, from),
    ));
    let est = EstimateColumns::of(run);
    if let Some(est) = &est {
        est.panels(&c.t, &mut panels);
    }
    render_svg(&Figure {
        title: &title,
        panels,
        columns: 2,
    })
}

/// A panel of `series` against time.
fn time_panel<'a>(title: &'a str, y_label: &'a str, series: Vec<Series<'a>>) -> Panel<'a> {
    Panel {
        title,
        x_label: "t [s]",
        y_label,
        series,
        ..Panel::default()
    }
}

/// The estimator against the truth, for the runs where one ran (NaN before its first pose).
struct EstimateColumns {
    /// x̂ − x, ŷ − y \[m\]; θ̂ − θ \[rad\].
    position_error: [Vec<f64>; 2],
    heading_error: Vec<f64>,
    /// φ̂̇ − φ̇ of both wheels [rad/s].
    speed_error: [Vec<f64>; 2],
    /// Estimated and true γ̇_R, γ̇_L, η̇ [m/s].
    slip: [Vec<f64>; 6],
    /// Two seconds from 2/3 of the run, where the wheel speeds' noise shows.
    zoom: std::ops::Range<usize>,
}

impl EstimateColumns {
    fn of(run: &Run) -> Option<EstimateColumns> {
        if run.samples.iter().all(|s| s.estimate.is_none()) {
            return None;
        }
        let col = |f: &dyn Fn(&Sample, &EstimateSample) -> f64| {
            run.samples
                .iter()
                .map(|s| s.estimate.as_ref().map_or(f64::NAN, |e| f(s, e)))
                .collect::<Vec<_>>()
        };
        let t_end = run.samples.last().map_or(0.0, |s| s.t_s);
        let a = run.samples.partition_point(|s| s.t_s < t_end * 2.0 / 3.0);
        let b = run
            .samples
            .partition_point(|s| s.t_s < t_end * 2.0 / 3.0 + 2.0);
        Some(EstimateColumns {
            position_error: [
                col(&|s, e| e.pose.x_m - s.pose.x_m),
                col(&|s, e| e.pose.y_m - s.pose.y_m),
            ],
            heading_error: col(&|s, e| {
                crate::sensors::wrap_angle(e.pose.theta_rad - s.pose.theta_rad)
            }),
            speed_error: [
                col(&|s, e| e.wheel_speed_rad_s[0] - s.wheel_speed_rad_s[0]),
                col(&|s, e| e.wheel_speed_rad_s[1] - s.wheel_speed_rad_s[1]),
            ],
            slip: [
                col(&|_, e| e.slip_m_s[0]),
                col(&|_, e| e.true_slip_m_s[0]),
                col(&|_, e| e.slip_m_s[1]),
                col(&|_, e| e.true_slip_m_s[1]),
                col(&|_, e| e.slip_m_s[2]),
                col(&|_, e| e.true_slip_m_s[2]),
            ],
            zoom: a..b,
        })
    }

    /// Position, heading and wheel-speed errors (the last over two seconds) and the slip
    /// velocities, each estimate beside its truth.
    fn panels<'a>(&'a self, t: &'a [f64], panels: &mut Vec<Panel<'a>>) {
        let series = |label, y: &'a [f64], range: std::ops::Range<usize>| Series {
            label,
            x: &t[range.clone()],
            y: &y[range],
        };
        let all = 0..t.len();
        let z = self.zoom.clone();
        let panel = time_panel;
        panels.push(panel(
            "estimator: position error (estimate − truth)",
            "error [m]",
            vec![
                series("x̂ − x", &self.position_error[0], all.clone()),
                series("ŷ − y", &self.position_error[1], all.clone()),
            ],
        ));
        panels.push(panel(
            "estimator: heading error (estimate − truth)",
            "error [rad]",
            vec![series("θ̂ − θ", &self.heading_error, all.clone())],
        ));
        panels.push(panel(
            "estimator: wheel-speed error (estimate − truth), two seconds",
            "error [rad/s]",
            vec![
                series("right", &self.speed_error[0], z.clone()),
                series("left", &self.speed_error[1], z),
            ],
        ));
        panels.push(panel(
            "estimator: slip velocities, estimate against truth",
            "slip [m/s]",
            vec![
                series("γ̇_R estimate", &self.slip[0], all.clone()),
                series("γ̇_R", &self.slip[1], all.clone()),
                series("γ̇_L estimate", &self.slip[2], all.clone()),
                series("γ̇_L", &self.slip[3], all.clone()),
                series("η̇ estimate", &self.slip[4], all.clone()),
                series("η̇", &self.slip[5], all),
            ],
        ));
    }
}

/// Several laws on one scenario, on shared axes: path, |e1|, |e2| and ‖s‖ (log), the wheel
/// torques over the whole run and over two steady-state seconds (where chattering shows).
/// Each law keeps its colour in every panel.
pub fn compare_figure(scenario: &str, runs: &[Run]) -> String {
    let cols: Vec<Columns> = runs.iter().map(Columns::of).collect();
    let names: Vec<&str> = runs.iter().map(|r| r.law.name()).collect();
    let abs = |v: &[f64]| v.iter().map(|x| x.abs()).collect::<Vec<_>>();
    let abs_e: Vec<[Vec<f64>; 2]> = cols.iter().map(|c| [abs(&c.e[0]), abs(&c.e[1])]).collect();
    let s_norm: Vec<Vec<f64>> = cols
        .iter()
        .map(|c| {
            c.s[0]
                .iter()
                .zip(&c.s[1])
                .map(|(a, b)| a.hypot(*b))
                .collect()
        })
        .collect();
    // Two seconds of steady state, from 2/3 of the run.
    let zoom: Vec<std::ops::Range<usize>> = cols
        .iter()
        .map(|c| {
            let t0 = c.t.last().copied().unwrap_or(0.0) * 2.0 / 3.0;
            let a = c.t.partition_point(|&t| t < t0);
            a..c.t.partition_point(|&t| t < t0 + 2.0)
        })
        .collect();
    // Slot 0 (black) is the target; law i is slot i + 1 everywhere.
    let all_slots: Vec<usize> = (0..=runs.len()).collect();
    let law_slots = &all_slots[1..];
    let with_s: Vec<usize> = (0..runs.len())
        .filter(|&i| runs[i].law.has_velocity_error())
        .collect();
    let s_slots: Vec<usize> = with_s.iter().map(|&i| i + 1).collect();

    let mut path = vec![Series {
        label: "target D",
        x: &cols[0].xd,
        y: &cols[0].yd,
    }];
    path.extend(cols.iter().zip(&names).map(|(c, n)| Series {
        label: n,
        x: &c.x,
        y: &c.y,
    }));
    fn per_law<'a>(
        names: &[&'a str],
        pick: impl Fn(usize) -> (&'a [f64], &'a [f64]),
    ) -> Vec<Series<'a>> {
        (0..names.len())
            .map(|i| {
                let (x, y) = pick(i);
                Series {
                    label: names[i],
                    x,
                    y,
                }
            })
            .collect()
    }
    let panel = |title, y_label, series, y_log| Panel {
        title,
        x_label: "t [s]",
        y_label,
        series,
        y_log,
        colour_slots: law_slots,
        ..Panel::default()
    };
    let panels = vec![
        Panel {
            title: "path of M against the target D",
            x_label: "x [m]",
            y_label: "y [m]",
            series: path,
            equal_aspect: true,
            dashed_first: true,
            colour_slots: &all_slots,
            ..Panel::default()
        },
        panel(
            "|e1|",
            "|e1| [m]",
            per_law(&names, |i| (cols[i].t.as_slice(), abs_e[i][0].as_slice())),
            true,
        ),
        panel(
            "|e2|",
            "|e2| [m]",
            per_law(&names, |i| (cols[i].t.as_slice(), abs_e[i][1].as_slice())),
            true,
        ),
        Panel {
            colour_slots: &s_slots,
            ..panel(
                "‖s‖ = ‖v − v_c‖",
                "‖s‖ [rad/s]",
                with_s
                    .iter()
                    .map(|&i| Series {
                        label: names[i],
                        x: &cols[i].t,
                        y: &s_norm[i],
                    })
                    .collect(),
                true,
            )
        },
        panel(
            "right wheel torque",
            "τ_R [N·m]",
            per_law(&names, |i| {
                (cols[i].t.as_slice(), cols[i].tau[0].as_slice())
            }),
            false,
        ),
        panel(
            "left wheel torque",
            "τ_L [N·m]",
            per_law(&names, |i| {
                (cols[i].t.as_slice(), cols[i].tau[1].as_slice())
            }),
            false,
        ),
        panel(
            "right wheel torque, two steady-state seconds",
            "τ_R [N·m]",
            per_law(&names, |i| {
                (
                    &cols[i].t[zoom[i].clone()],
                    &cols[i].tau[0][zoom[i].clone()],
                )
            }),
            false,
        ),
        panel(
            "left wheel torque, two steady-state seconds",
            "τ_L [N·m]",
            per_law(&names, |i| {
                (
                    &cols[i].t[zoom[i].clone()],
                    &cols[i].tau[1][zoom[i].clone()],
                )
            }),
            false,
        ),
    ];
    let title = format!("{scenario}: laws compared (reference robot, not the dissertation's)");
    render_svg(&Figure {
        title: &title,
        panels,
        columns: 2,
    })
}

/// The figures of several laws as one aligned text table.
pub fn figures_table(rows: &[LawReport]) -> String {
    let mut out = String::new();
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.3e}"));
    let _ = writeln!(
        out,
        "{:<9} {:>11} {:>11} {:>11} {:>11} {:>10} {:>10} {:>11} {:>11} {:>11}",
        "law",
        "max|e1| m",
        "max|e2| m",
        "max‖e‖ m",
        "rms‖e‖ m",
        "τR0 N·m",
        "τL0 N·m",
        "max|s1|",
        "max|s2|",
        "TV(τ) N·m"
    );
    for r in rows {
        let name = r.law.name();
        let Some(f) = &r.figures else {
            let why = r
                .divergence
                .as_ref()
                .map_or(String::new(), |d| d.to_string());
            let _ = writeln!(out, "{name:<9} {why}");
            continue;
        };
        let _ = writeln!(
            out,
            "{:<9} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>10.2} {:>10.2} {:>11} {:>11} {:>11.3e}",
            name,
            f.ss_max_abs_e1_m,
            f.ss_max_abs_e2_m,
            f.ss_max_norm_e_m,
            f.ss_rms_e_m,
            f.peak_tau_r_nm,
            f.peak_tau_l_nm,
            opt(f.ss_max_abs_s1_rad_s),
            opt(f.ss_max_abs_s2_rad_s),
            f.ss_tv_tau_nm
        );
    }
    out
}

/// Whether the learning and adaptation settled: the steady peak torque, the fraction of the
/// steady steps in which the network learned (it learns only on its compact set, unsaturated;
/// noise can take it out), and the growth over the last third of the run of Γ̂, ϒ̂ and the
/// network's weight norm (≈ 0 once settled; an adaptation integrating noise keeps growing).
/// Empty when no law completed.
pub fn settling_table(rows: &[LawReport]) -> String {
    let mut out = String::new();
    if rows.iter().all(|r| r.figures.is_none()) {
        return out;
    }
    let pct = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{:.1} %", 100.0 * x));
    let growth = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{:+.2} %", 100.0 * x));
    let _ = writeln!(
        out,
        "{:<9} {:>12} {:>10} {:>14} {:>14} {:>14}",
        "law", "max|τ| N·m", "learns", "Γ̂ last third", "ϒ̂ last third", "‖W‖ last third"
    );
    for r in rows {
        let Some(f) = &r.figures else { continue };
        let _ = writeln!(
            out,
            "{:<9} {:>12.3} {:>10} {:>14} {:>14} {:>14}",
            r.law.name(),
            f.ss_max_abs_tau_nm,
            pct(f.ss_learning_fraction),
            growth(f.gamma_hat_growth),
            growth(f.upsilon_hat_growth),
            growth(f.weight_norm_growth),
        );
    }
    out
}

/// The estimator against the plant's truth over the steady window, for the laws it ran under
/// (each law's run is its own trajectory); empty without an estimator.
pub fn estimator_table(rows: &[LawReport]) -> String {
    let mut out = String::new();
    let with: Vec<_> = rows
        .iter()
        .filter_map(|r| Some((r.law, r.figures.as_ref()?.estimator?)))
        .collect();
    if with.is_empty() {
        return out;
    }
    let _ = writeln!(
        out,
        "{:<9} {:>13} {:>13} {:>15} {:>11} {:>14} {:>10}",
        "estimator",
        "position m",
        "heading rad",
        "wheel rad/s",
        "slip nrmse",
        "gyro bias",
        "mean NEES"
    );
    for (law, e) in with {
        let _ = writeln!(
            out,
            "{:<9} {:>13.2e} {:>13.2e} {:>15.2e} {:>11.2e} {:>14.2e} {:>10.2}",
            law.name(),
            e.est_position_rms_m,
            e.est_heading_rms_rad,
            e.est_wheel_speed_rms_rad_s,
            e.est_slip_nrmse,
            e.est_gyro_bias_rms_rad_s,
            e.est_mean_nees,
        );
    }
    let _ = writeln!(
        out,
        "(rms errors against the truth; NEES of the 7-state pose filter, 7 if its covariance is honest)"
    );
    out
}

/// What the networks learned and what the adaptive gains did: the network's nrmse against the
/// function it stands for (and against it with the disturbance's term), the ablation ratios (learning off ÷ on) and the largest ϒ̂.
/// Empty when no law completed (a diverged law has no figures to show).
pub fn learning_table(rows: &[LawReport]) -> String {
    let mut out = String::new();
    if rows.iter().all(|r| r.figures.is_none()) {
        return out;
    }
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.3}"));
    let _ = writeln!(
        out,
        "{:<9} {:>11} {:>11} {:>12} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10}",
        "law",
        "net nrmse",
        "with τ_d",
        "off/on ‖e‖",
        "off/on |s|",
        "off/on TV",
        "off/on ϒ̂",
        "max Γ̂",
        "max ϒ̂",
        "at bound"
    );
    for r in rows {
        let Some(f) = &r.figures else { continue };
        let a = r.ablation.as_ref();
        let _ = writeln!(
            out,
            "{:<9} {:>11} {:>11} {:>12} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10}",
            r.law.name(),
            opt(f.ss_net_nrmse),
            opt(f.ss_net_nrmse_with_disturbance),
            opt(a.and_then(|a| a.ablation_ratio)),
            opt(a.and_then(|a| a.ss_max_abs_s_ratio)),
            opt(a.and_then(|a| a.ss_tv_tau_ratio)),
            opt(a.and_then(|a| a.robust_gain_ratio)),
            opt(f.max_gamma_hat_m_s),
            opt(f.max_upsilon_hat_nm),
            format!("{:.1} %", 100.0 * f.at_bound_fraction),
        );
    }
    out
}
