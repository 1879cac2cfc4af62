//! Targets from files: the spline through the knots (exact there, C² across them), every
//! validation error naming its file and line, a densely sampled circle tracking as the analytic
//! one, every law on the shipped waypoint loop (its table in docs/targets.md), and no allocation in `at`.
//! The agreement with scipy's `CubicSpline` is tests/independent/test_target_scipy.py.

use std::path::{Path, PathBuf};

use wmr::config::{Scenario, ScenarioError};
use wmr::laws::LawKind;
use wmr::model::{TargetFileError, Trajectory};
use wmr::sim::{LawReport, simulate};

mod common;
use common::allocations;

const LIMITS: &str = "[target.limits]
max_speed_m_s = 1.0
max_acceleration_m_s2 = 1.0
max_curvature_per_m = 1.5
";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A folder of its own per test under the cargo target's temp dir, removed when dropped.
struct Dir(PathBuf);

impl Dir {
    fn new(name: &str) -> Dir {
        let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("target-files-{name}"));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }

    /// A scenario on the circle whose target is `csv` (written to `file`), with `extra` keys
    /// in `[target]`.
    fn scenario(&self, file: &str, csv: &str, extra: &str) -> Result<Scenario, ScenarioError> {
        std::fs::write(self.0.join(file), csv).unwrap();
        let text = format!(
            "base = {:?}\nname = \"file-target\"\n[target]\nshape = \"file\"\npath = {file:?}\n\
             {extra}\n{LIMITS}",
            root().join("scenarios/circle.toml")
        );
        Scenario::from_toml_str(&text, &self.0.join("scenario.toml"))
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn file_target(sc: &Scenario) -> &wmr::model::FileTarget {
    match &sc.target {
        Trajectory::File(f) => f,
        other => panic!("not a file target: {other:?}"),
    }
}

/// A wavy planner's output: 0.4 m/s along x with a lateral swing, irregular time steps.
fn samples_csv() -> (String, Vec<[f64; 3]>) {
    let mut rows = Vec::new();
    let mut t: f64 = 0.0;
    for i in 0..40 {
        rows.push([t, 0.4 * t, 0.3 * (0.5 * t).sin()]);
        t += 0.2 + 0.1 * f64::from(i % 3);
    }
    let mut csv = String::from("t_s,x_m,y_m\n");
    for r in &rows {
        csv += &format!("{},{},{}\n", r[0], r[1], r[2]);
    }
    (csv, rows)
}

#[test]
fn the_spline_is_exact_at_the_knots_and_c2_across_them() {
    let dir = Dir::new("knots");
    let (csv, rows) = samples_csv();
    let sc = dir.scenario("samples.csv", &csv, "").unwrap();
    let f = file_target(&sc);
    for r in &rows {
        let d = f.at(r[0]);
        assert_eq!((d.pos_m.x, d.pos_m.y), (r[1], r[2]), "knot t = {}", r[0]);
    }
    // Waypoints too, at the times their profile gave them.
    let way = std::fs::read_to_string(root().join("scenarios/paths/aisle-loop.csv")).unwrap();
    let wsc = dir
        .scenario("way.csv", &way, "cruise_m_s = 0.6\naccel_m_s2 = 0.3")
        .unwrap();
    let w = file_target(&wsc);
    for (t, line) in w.knot_times_s().iter().zip(way.lines().skip(1)) {
        let (x, y) = line.split_once(',').unwrap();
        let d = w.at(*t);
        assert_eq!(
            (d.pos_m.x, d.pos_m.y),
            (x.parse().unwrap(), y.parse().unwrap())
        );
    }
    // Across every interior knot, position, velocity and acceleration have no jump: their
    // change over ±ε is what the next derivative makes of 2ε (a jump would be O(1)).
    let eps = 1e-7;
    // (Beside a knot of the waypoint loop the speed is ≤ 0.6 m/s, the acceleration ≤ 1 m/s²
    // and the jerk a few m/s³: the honest changes are below 2e-7, 2e-7 and 1e-6.)
    for target in [f, w] {
        let knots = target.knot_times_s();
        for &t in &knots[1..knots.len() - 1] {
            let (l, r) = (target.at(t - eps), target.at(t + eps));
            assert!((r.pos_m - l.pos_m).norm() < 1e-6, "position at {t}");
            assert!((r.vel_m_s - l.vel_m_s).norm() < 1e-6, "velocity at {t}");
            assert!(
                (r.acc_m_s2 - l.acc_m_s2).norm() < 1e-5,
                "acceleration at {t}"
            );
        }
    }
    // Natural ends: no acceleration at the first and last sample; after the last the target
    // holds the last point at rest, before the first the first.
    let (t0, tn) = (rows[0][0], rows[rows.len() - 1][0]);
    assert!(f.at(t0).acc_m_s2.norm() < 1e-12 && f.at(tn).acc_m_s2.norm() < 1e-12);
    let after = f.at(tn + 5.0);
    assert_eq!((after.pos_m.x, after.pos_m.y), (rows[39][1], rows[39][2]));
    assert_eq!(after.vel_m_s.norm() + after.acc_m_s2.norm(), 0.0);
    assert_eq!(f.at(-1.0).pos_m, f.at(t0).pos_m);
    // Waypoints start and end at rest (clamped ends), so the holds join with no velocity jump.
    let wn = *w.knot_times_s().last().unwrap();
    assert!(w.at(0.0).vel_m_s.norm() < 1e-12 && w.at(wn).vel_m_s.norm() < 1e-12);
    assert_eq!(w.at(wn + 1.0).pos_m, w.at(wn).pos_m);
}

/// The error loading `csv` as the target gives: its line, its field and its message.
fn error(dir: &Dir, csv: &str, extra: &str) -> (Option<usize>, Option<String>, String) {
    let e = dir.scenario("bad.csv", csv, extra).unwrap_err();
    let field = e.field();
    let msg = e.to_string();
    match e {
        ScenarioError::Target { source, .. } => {
            if let Some(l) = source.line() {
                assert!(msg.contains(&format!("bad.csv` line {l}:")), "{msg}");
            }
            (source.line(), field, msg)
        }
        other => panic!("not a target error: {other}"),
    }
}

#[test]
fn every_validation_error_names_its_line() {
    let dir = Dir::new("errors");
    let way = "cruise_m_s = 0.5\naccel_m_s2 = 0.3";
    let path = Some("target.path".to_string());
    let cases: [(&str, &str, &str, usize, &str); 12] = [
        (
            "time",
            "t_s,x_m,y_m\n0,0,0\n1,1,0\n\n1,2,0\n",
            "",
            5,
            "time must increase",
        ),
        (
            "time back",
            "t_s,x_m,y_m\n0,0,0\n2,1,0\n1.5,2,0\n",
            "",
            4,
            "after 2",
        ),
        (
            "nan",
            "t_s,x_m,y_m\n0,0,0\n1,NaN,0\n2,1,0\n",
            "",
            3,
            "must be finite",
        ),
        (
            "inf",
            "t_s,x_m,y_m\n0,0,0\n1,0,0\n2,0,inf\n",
            "",
            4,
            "`y_m` must be finite",
        ),
        (
            "text",
            "t_s,x_m,y_m\n0,0,0\n1,abc,0\n",
            "",
            3,
            "`abc` is not a number",
        ),
        (
            "width",
            "t_s,x_m,y_m\n0,0,0\n1,0\n",
            "",
            3,
            "2 fields, the header has 3",
        ),
        ("header", "\ntime,x,y\n0,0,0\n", "", 2, "header `time,x,y`"),
        (
            "few",
            "t_s,x_m,y_m\n0,0,0\n",
            "",
            2,
            "1 points, a samples file needs at least 2",
        ),
        (
            "few waypoints",
            "x_m,y_m\n0,0\n1,0\n",
            way,
            3,
            "needs at least 3",
        ),
        (
            "repeat",
            "x_m,y_m\n0,0\n1,0\n1,0\n2,0\n",
            way,
            4,
            "repeats the previous",
        ),
        // 0.2 m/s² past the 1 m/s² limit halfway: 1 m in 1 s, then back in 1 s.
        (
            "acceleration",
            "t_s,x_m,y_m\n0,0,0\n1,0.6,0\n2,0,0\n",
            "",
            3,
            "acceleration",
        ),
        // A 90° corner without rounding, at 0.5 m/s.
        (
            "curvature",
            "x_m,y_m\n0,0\n1,0\n2,0\n2,1\n2,2\n",
            way,
            4,
            "curvature",
        ),
    ];
    for (what, csv, extra, line, text) in cases {
        let (l, field, msg) = error(&dir, csv, extra);
        assert_eq!(l, Some(line), "{what}: {msg}");
        assert!(msg.contains(text), "{what}: {msg}");
        let expected = match what {
            "acceleration" => Some("target.limits.max_acceleration_m_s2".to_string()),
            "curvature" => Some("target.limits.max_curvature_per_m".to_string()),
            _ => path.clone(),
        };
        assert_eq!(field, expected, "{what}: {msg}");
    }
    // The declaration's own mistakes name their field.
    for (csv, extra, field) in [
        ("x_m,y_m\n0,0\n1,0\n2,0\n", "", "target.cruise_m_s"),
        ("t_s,x_m,y_m\n0,0,0\n1,1,0\n", way, "target.cruise_m_s"),
        (
            "x_m,y_m\n0,0\n1,0\n2,0\n",
            "cruise_m_s = 0.5",
            "target.accel_m_s2",
        ),
        (
            "x_m,y_m\n0,0\n1,0\n2,0\n",
            "cruise_m_s = 2.0\naccel_m_s2 = 0.3",
            "target.cruise_m_s",
        ),
        (
            "x_m,y_m\n0,0\n1,0\n2,0\n",
            "cruise_m_s = 0.5\naccel_m_s2 = 1.0",
            "target.accel_m_s2",
        ),
    ] {
        let (_, f, msg) = error(&dir, csv, extra);
        assert_eq!(f.as_deref(), Some(field), "{msg}");
    }
    // A missing file, an unknown key and a bad limit are named too.
    let text = |target: &str| {
        format!(
            "base = {:?}\nname = \"x\"\n[target]\nshape = \"file\"\n{target}\n",
            root().join("scenarios/circle.toml")
        )
    };
    let origin = dir.0.join("s.toml");
    let e = Scenario::from_toml_str(&text(&format!("path = \"none.csv\"\n{LIMITS}")), &origin)
        .unwrap_err();
    assert!(matches!(
        &e,
        ScenarioError::Target {
            source: TargetFileError::Read { .. },
            ..
        }
    ));
    assert!(e.to_string().contains("none.csv"), "{e}");
    let e = Scenario::from_toml_str(
        &text(&format!("path = \"a.csv\"\nspeed = 1\n{LIMITS}")),
        &origin,
    )
    .unwrap_err();
    assert_eq!(e.field().as_deref(), Some("target.speed"), "{e}");
    let bad = LIMITS.replace("max_speed_m_s = 1.0", "max_speed_m_s = -1.0");
    let e =
        Scenario::from_toml_str(&text(&format!("path = \"a.csv\"\n{bad}")), &origin).unwrap_err();
    assert_eq!(
        e.field().as_deref(),
        Some("target.limits.max_speed_m_s"),
        "{e}"
    );
}

#[test]
fn a_ros_path_export_reads_as_waypoints() {
    let dir = Dir::new("ros");
    let mut ros = String::from(
        "header.stamp.sec,header.stamp.nanosec,header.frame_id,pose.position.x,pose.position.y,\
         pose.position.z,pose.orientation.x,pose.orientation.y,pose.orientation.z,pose.orientation.w\n",
    );
    let mut plain = String::from("x_m,y_m\n");
    for i in 0..20 {
        let (x, y) = (0.5 * f64::from(i), 0.2 * (0.3 * f64::from(i)).sin());
        ros += &format!("0,0,\"map\",{x},{y},0,0,0,0,1\n");
        plain += &format!("{x},{y}\n");
    }
    let way = "cruise_m_s = 0.5\naccel_m_s2 = 0.3";
    let a = dir.scenario("ros.csv", &ros, way).unwrap();
    let b = dir.scenario("plain.csv", &plain, way).unwrap();
    for t in [0.0, 3.3, 7.0, 12.5, 30.0] {
        assert_eq!(a.target.at(t), b.target.at(t), "t = {t}");
    }
    // A row per message with every pose on it (rostopic echo -p) is not this form.
    let (l, _, msg) = error(
        &dir,
        "field.poses0.pose.position.x,field.poses0.pose.position.y,field.poses1.pose.position.x,field.poses1.pose.position.y\n0,0,1,0\n",
        way,
    );
    assert_eq!(l, Some(1), "{msg}");
}

#[test]
fn a_densely_sampled_circle_tracks_as_the_analytic_one() {
    let dir = Dir::new("circle");
    let circle = Scenario::load(&root().join("scenarios/circle.toml")).unwrap();
    let mut csv = String::from("t_s,x_m,y_m\n");
    for i in 0..=1300 {
        let t = 0.05 * f64::from(i);
        let d = circle.target.at(t);
        csv += &format!("{t},{},{}\n", d.pos_m.x, d.pos_m.y);
    }
    let sampled = dir.scenario("circle.csv", &csv, "").unwrap();
    // The spline between samples is within 1e-7 m and 1e-5 m/s of the circle (away from the
    // natural start, where the circle's acceleration is not 0).
    for k in 0..500 {
        let t = 2.0 + 0.1137 * f64::from(k);
        let (a, b) = (circle.target.at(t), sampled.target.at(t));
        assert!((a.pos_m - b.pos_m).norm() < 1e-7, "t = {t}");
        assert!((a.vel_m_s - b.vel_m_s).norm() < 1e-5, "t = {t}");
        assert!((a.acc_m_s2 - b.acc_m_s2).norm() < 1e-3, "t = {t}");
    }
    for law in [LawKind::Ch2, LawKind::Ch4] {
        let fa = LawReport::of(&simulate(&circle, law).unwrap(), &circle)
            .figures
            .unwrap();
        let fb = LawReport::of(&simulate(&sampled, law).unwrap(), &sampled)
            .figures
            .unwrap();
        let close = |a: f64, b: f64, what: &str| {
            assert!((a - b).abs() <= 0.02 * a.abs(), "{law} {what}: {a} vs {b}");
        };
        close(fa.ss_max_norm_e_m, fb.ss_max_norm_e_m, "max‖e‖");
        close(fa.ss_rms_e_m, fb.ss_rms_e_m, "rms‖e‖");
        close(fa.ss_tv_tau_nm, fb.ss_tv_tau_nm, "TV(τ)");
        close(fa.peak_tau_r_nm, fb.peak_tau_r_nm, "τR0");
    }
}

/// Every law on the shipped waypoint loop, as docs/targets.md shows it. Its table is the
/// output of `wmr compare --scenario scenarios/waypoints.toml`, regenerated and compared by
/// `scripts/docs --check` (so it is not run twice): here, what the table must say.
#[test]
fn every_law_tracks_the_waypoint_loop_as_the_docs_say() {
    let page = std::fs::read_to_string(root().join("docs/targets.md")).unwrap();
    let marker = "<!-- generated: compare --scenario scenarios/waypoints.toml -->\n";
    let (_, after) = page
        .split_once(marker)
        .expect("docs/targets.md has the waypoints block");
    let (block, _) = after
        .split_once("<!-- end generated -->")
        .expect("the block ends");
    let lines: Vec<&str> = block.lines().collect();
    let header = lines
        .iter()
        .position(|l| l.starts_with("law "))
        .expect("the figures table");
    let rows = &lines[header + 1..];
    for (i, law) in LawKind::ALL.iter().enumerate() {
        let row = rows.get(i).copied().unwrap_or_default();
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells.first(), Some(&law.name()), "row {i}: {row}");
        // A diverged law's row says so instead of its figures.
        let max_norm_e_m: f64 = cells
            .get(3)
            .and_then(|c| c.parse().ok())
            .unwrap_or_else(|| panic!("{law} did not complete: {row}"));
        // Every law but the baseline (which cannot compensate slip) holds the path within 5 cm.
        if *law != LawKind::Baseline {
            assert!(max_norm_e_m < 0.05, "{row}");
        }
    }
}

#[test]
fn evaluating_a_file_target_does_not_allocate() {
    let sc = Scenario::load(&root().join("scenarios/waypoints.toml")).unwrap();
    let before = allocations();
    let target = sc.target.clone();
    assert_eq!(allocations() - before, 0, "the clone allocated");
    let mut sum = 0.0;
    for i in 0..100_000 {
        sum += target.at(f64::from(i) * 1e-3).pos_m.x;
    }
    assert_eq!(allocations() - before, 0, "100 000 evaluations allocated");
    assert!(sum.is_finite());
}

#[test]
fn the_resolved_table_finds_the_file_from_anywhere_and_campaigns_refuse_its_ranges() {
    // What the Python package does: the table of a file (path made absolute), validated as if
    // it came from another folder.
    let path = root().join("scenarios/waypoints.toml");
    let sc = Scenario::load(&path).unwrap();
    let table = Scenario::resolved_table(&path).unwrap();
    let file = table["target"]["path"].as_str().unwrap();
    assert!(Path::new(file).is_absolute() && file.ends_with("scenarios/paths/aisle-loop.csv"));
    let elsewhere = Scenario::from_table_at(table, Path::new("/nonexistent/dict.toml")).unwrap();
    assert_eq!(elsewhere, sc);
    // A campaign drawing the (2.1) target parameters over a file target is refused.
    let text = "name = \"c\"\ndescription = \"d\"\nbase = \"../scenarios/waypoints.toml\"\n\
                samples = 2\nseed = 1\n[target]\nradius_m = { min = 2.0, max = 4.0 }\n";
    let e = wmr::campaign::Distribution::from_toml_str(text, &root().join("campaigns/x.toml"))
        .unwrap_err();
    assert!(
        matches!(&e, wmr::campaign::CampaignError::Invalid { field, .. } if field == "target"),
        "{e}"
    );
    assert!(e.to_string().contains("another shape"), "{e}");
}

/// The waypoint loop with its wheels limited by `limits` (a `[wheel_limits]` table's keys).
fn waypoints_with(dir: &Dir, limits: &str) -> Result<Scenario, ScenarioError> {
    let text = format!(
        "base = {:?}\n[wheel_limits]\n{limits}\n",
        root().join("scenarios/waypoints.toml")
    );
    Scenario::from_toml_str(&text, &dir.0.join("limited.toml"))
}

#[test]
fn a_file_target_beyond_the_wheel_limits_is_retimed_along_the_same_path() {
    let dir = Dir::new("wheel-limits");
    let free = Scenario::load(&root().join("scenarios/waypoints.toml")).unwrap();
    let asked = free.wheel_demand();
    // The loop at 0.6 m/s with 1 m turns: the outer wheel turns faster than 0.6/r = 6 rad/s.
    assert!(asked.max_speed_rad_s > 6.0, "{asked:?}");

    let speed_limit = 0.9 * asked.max_speed_rad_s;
    let limited = waypoints_with(
        &dir,
        &format!("max_speed_rad_s = {speed_limit}\nmax_accel_rad_s2 = 1000.0"),
    )
    .unwrap();
    let r = limited.retimed.expect("re-timed");
    assert_eq!(r.declared_scale, 1.0);
    assert!((r.scale - 1.0 / 0.9).abs() < 1e-12, "{r:?}");
    assert_eq!(r.declared_demand, asked);
    // Now at the limit, not beyond it (to the demand's sampling).
    let now = limited.wheel_demand();
    assert!(now.max_speed_rad_s <= speed_limit * (1.0 + 1e-6), "{now:?}");
    assert!(now.max_speed_rad_s >= speed_limit * (1.0 - 1e-3), "{now:?}");
    // The path kept: the re-timed target passes where the free one did, k times later, at
    // 1/k of its speed.
    for i in 0..=600 {
        let t = 0.1 * f64::from(i);
        let (a, b) = (free.target.at(t), limited.target.at(r.scale * t));
        assert!((a.pos_m - b.pos_m).norm() < 1e-9, "t = {t}: {a:?} vs {b:?}");
        assert!((a.vel_m_s / r.scale - b.vel_m_s).norm() < 1e-9, "t = {t}");
    }
    // Written back (as an FMU state is) and read again: the same timing, not stretched twice.
    let text = toml::to_string(&limited).unwrap();
    let again = Scenario::from_toml_str(&text, &dir.0.join("again.toml")).unwrap();
    assert_eq!(file_target(&again).time_scale(), r.scale);
    assert_eq!(again.retimed, None);
    assert_eq!(again.target, limited.target, "the same spline bit for bit");

    // The acceleration limit binds as the square root.
    let accel_limit = 0.25 * asked.max_accel_rad_s2;
    let limited = waypoints_with(
        &dir,
        &format!("max_speed_rad_s = 1000.0\nmax_accel_rad_s2 = {accel_limit}"),
    )
    .unwrap();
    assert!((limited.retimed.unwrap().scale - 2.0).abs() < 1e-12);

    // Within the limits: untouched.
    let within = waypoints_with(
        &dir,
        &format!(
            "max_speed_rad_s = {}\nmax_accel_rad_s2 = 1000.0",
            1.01 * asked.max_speed_rad_s
        ),
    )
    .unwrap();
    assert_eq!(within.retimed, None);
    assert_eq!(file_target(&within).time_scale(), 1.0);
}

#[test]
fn an_analytic_target_beyond_the_wheel_limits_is_refused_with_the_factor_that_fits() {
    let dir = Dir::new("wheel-limits-circle");
    let text = format!(
        "base = {:?}\n[wheel_limits]\nmax_speed_rad_s = 3.0\nmax_accel_rad_s2 = 100.0\n",
        root().join("scenarios/circle.toml")
    );
    let e = Scenario::from_toml_str(&text, &dir.0.join("c.toml")).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("wheel_limits"));
    let message = e.to_string();
    // The circle's outer wheel turns at (0.2·√8 + 0.2·0.2)/0.1 = 6.06 rad/s once settled.
    let asked = Scenario::builtin_circle().wheel_demand();
    assert!(asked.max_speed_rad_s >= 6.06, "{asked:?}");
    let factor = format!("×{:.4}", asked.max_speed_rad_s / 3.0);
    assert!(
        message.contains("drift-circle") && message.contains(&factor),
        "{message}"
    );
    let bad = format!(
        "base = {:?}\n[wheel_limits]\nmax_speed_rad_s = -1.0\nmax_accel_rad_s2 = 100.0\n",
        root().join("scenarios/circle.toml")
    );
    let e = Scenario::from_toml_str(&bad, &dir.0.join("c.toml")).unwrap_err();
    assert_eq!(e.field().as_deref(), Some("wheel_limits.max_speed_rad_s"));
}
