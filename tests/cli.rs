//! The command line as a user meets it: the README's main job, its outputs, its errors.

use std::path::PathBuf;
use std::process::{Command, Output};

fn wmr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wmr"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run wmr")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("wmr-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn simulate_with_defaults_runs_the_circle_and_writes_csv_and_svg() {
    let out = scratch("default");
    let o = wmr(&["simulate", "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("scenario circle") && stdout.contains("ch4"),
        "{stdout}"
    );
    assert!(
        stdout.contains("not the dissertation's"),
        "figures must be labelled: {stdout}"
    );
    let csv = std::fs::read_to_string(out.join("circle-ch4.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "t_s,x_m,y_m,theta_rad,x_d_m,y_d_m,e1_m,e2_m,s1_rad_s,s2_rad_s,tau_r_nm,tau_l_nm"
    ));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 60_000);
    let cols = header.split(',').count();
    assert!(rows.iter().all(|r| r.split(',').count() == cols));
    // Empty cells are "none" (f_true of the last instant, which has no next period).
    let last: Vec<f64> = rows[rows.len() - 1]
        .split(',')
        .map(|v| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.parse().unwrap()
            }
        })
        .collect();
    assert!(
        (last[0] - 59.999).abs() < 1e-6,
        "last sample at t = {}",
        last[0]
    );
    let svg = std::fs::read_to_string(out.join("circle-ch4.svg")).unwrap();
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    for title in [
        "path of M",
        "tracking error",
        "velocity error",
        "wheel torques",
    ] {
        assert!(svg.contains(title), "figure lacks `{title}`");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn compare_prints_one_table_and_draws_shared_axes() {
    let out = scratch("compare");
    let o = wmr(&[
        "compare",
        "--laws",
        "ch2,ch3",
        "--scenario",
        "scenarios/saturated.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    // The figures table comes first; the learning table follows after a blank line.
    let table: Vec<&str> = stdout
        .split("\n\n")
        .find(|block| block.starts_with("law "))
        .unwrap_or("")
        .lines()
        .filter(|l| l.starts_with("ch2 ") || l.starts_with("ch3 "))
        .collect();
    assert_eq!(table.len(), 2, "{stdout}");
    // The saturated scenario: the peak torques are the 20 N·m limit at most.
    let peaks: Vec<f64> = table[1]
        .split_whitespace()
        .skip(5)
        .take(2)
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(peaks.iter().all(|&p| p <= 20.0 + 1e-9), "{peaks:?}");
    assert!(out.join("saturated-compare.svg").exists());
    assert!(out.join("saturated-ch3.csv").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_missing_scenario_is_a_clear_error() {
    let o = wmr(&[
        "simulate",
        "--scenario",
        "scenarios/nope.toml",
        "--out",
        "/tmp/unused",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nope.toml"), "{err}");
}

#[test]
fn an_unknown_law_is_a_clear_error() {
    let o = wmr(&["simulate", "--law", "ch7"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("ch7") && err.contains("ch3-bl"), "{err}");
}

/// A law that loses the target says so, still writes its outputs, and exits with code 3 (what
/// a script or CI checks); the JSON carries the status, not a figure that looks ordinary.
#[test]
fn a_diverged_run_says_so_and_exits_with_code_3() {
    let out = scratch("diverged");
    std::fs::create_dir_all(&out).unwrap();
    let circle = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/circle.toml");
    let scenario = out.join("weak.toml");
    std::fs::write(
        &scenario,
        format!(
            "base = {:?}\nname = \"weak\"\ndescription = \"circle, ±1 N·m wheels\"\n\
             [actuator]\ntorque_limit_nm = 1.0\n",
            circle.to_str().unwrap()
        ),
    )
    .unwrap();
    let (scenario, dir) = (scenario.to_str().unwrap(), out.to_str().unwrap());

    let o = wmr(&[
        "simulate",
        "--scenario",
        scenario,
        "--law",
        "ch3",
        "--out",
        dir,
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(3), "{stdout}");
    assert!(stdout.contains("ch3       diverged at t = "), "{stdout}");
    assert!(stdout.contains("target lost"), "{stdout}");
    assert!(out.join("weak-ch3.csv").exists() && out.join("weak-ch3.svg").exists());

    // ch4 keeps the target with the same wheels: the run completes and exits 0.
    let o = wmr(&[
        "simulate",
        "--scenario",
        scenario,
        "--law",
        "ch4",
        "--out",
        dir,
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );

    let o = wmr(&["compare", "--scenario", scenario, "--out", dir, "--json"]);
    assert_eq!(o.status.code(), Some(3));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let ch3 = &doc["laws"]["ch3"];
    assert_eq!(ch3["status"], "diverged", "{ch3}");
    assert_eq!(ch3["divergence"]["reason"]["kind"], "lost-target", "{ch3}");
    assert!(
        ch3["divergence"]["reason"]["error_m"].as_f64().unwrap() > 2.0,
        "{ch3}"
    );
    assert_eq!(doc["laws"]["ch4"]["status"], "completed");
}

/// `compare --json` never writes a non-finite figure as null (which means "does not apply"):
/// a run shorter than its steady window has NaN steady figures, written "NaN".
#[test]
fn compare_json_writes_nan_as_a_string_not_null() {
    let out = scratch("nan");
    std::fs::create_dir_all(&out).unwrap();
    let circle = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/circle.toml");
    let scenario = out.join("short.toml");
    std::fs::write(
        &scenario,
        format!(
            "base = {:?}\nname = \"short\"\ndescription = \"10 s of the circle\"\n\
             duration_s = 10.0\n",
            circle.to_str().unwrap()
        ),
    )
    .unwrap();
    let o = wmr(&[
        "compare",
        "--scenario",
        scenario.to_str().unwrap(),
        "--laws",
        "ch2,ch4",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let ch4 = &doc["laws"]["ch4"];
    assert_eq!(ch4["ss_max_norm_e_m"], "NaN", "{ch4}");
    assert!(ch4["peak_tau_r_nm"].as_f64().unwrap() > 1.0, "{ch4}");
    // ch2 has no velocity error: that figure does not apply, and stays null.
    assert!(doc["laws"]["ch2"]["ss_max_abs_s1_rad_s"].is_null());
}

/// What ch4's network stands for, re-computed from the CSV by an implementation written from
/// the spec alone (`tests/independent/network_truth.py`, Python standard library): the
/// recorded f_true agrees to rounding, and so do the nrmse figures `compare --json` reports.
#[test]
fn an_independent_recomputation_of_f_true_agrees_with_the_csv_and_the_json() {
    let out = scratch("truth");
    let o = wmr(&[
        "compare",
        "--laws",
        "ch4",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ours: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/independent/network_truth.py"
    );
    let py = Command::new("python3")
        .arg(script)
        .arg(out.join("circle-ch4.csv"))
        .output()
        .expect("python3 (on every machine this project runs on) runs the re-computation");
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let theirs: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    let get = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    assert!(get(&theirs, "max_abs_diff_rel") < 1e-9, "{theirs}");
    for key in ["ss_net_nrmse", "ss_net_nrmse_with_disturbance"] {
        let (a, b) = (get(&ours["laws"]["ch4"], key), get(&theirs, key));
        assert!(
            (a - b).abs() <= 1e-9 * b.abs(),
            "{key}: ours {a}, independent {b}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn simulate_reports_the_retimed_target() {
    let dir = scratch("wheel-limits");
    let out = wmr(&[
        "simulate",
        "--scenario",
        "scenarios/waypoints-slow-drives.toml",
        "--law",
        "ch4",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let line = stdout
        .lines()
        .find(|l| l.starts_with("wheels: "))
        .expect("a wheels line");
    // The factor is the acceleration's: √(3.424 / 2); docs/targets.md shows the whole output
    // (scripts/docs --check keeps it current).
    assert!(line.contains("re-timed ×1.3084"), "{line}");
    assert!(line.contains("now 4.684 rad/s"), "{line}");
    let _ = std::fs::remove_dir_all(&dir);
}
