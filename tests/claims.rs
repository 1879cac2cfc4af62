//! The six claims of the dissertation (`shared/spec/reference-scenario.md`, "What the
//! dissertation claims"), each asserted as its ratio on the circle scenario, through the
//! `wmr compare --json` the README shows.

use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;

const KEYS: [&str; 8] = [
    "ss_max_abs_e1_m",
    "ss_max_abs_e2_m",
    "ss_rms_e_m",
    "peak_tau_r_nm",
    "peak_tau_l_nm",
    "ss_max_abs_s1_rad_s",
    "ss_max_abs_s2_rad_s",
    "ss_tv_tau_nm",
];

fn compare() -> &'static Value {
    static DOC: OnceLock<Value> = OnceLock::new();
    DOC.get_or_init(|| {
        let root = env!("CARGO_MANIFEST_DIR");
        let out = std::env::temp_dir().join(format!("wmr-claims-{}", std::process::id()));
        let output = Command::new(env!("CARGO_BIN_EXE_wmr"))
            .args([
                "compare",
                "--scenario",
                &format!("{root}/scenarios/circle.toml"),
                "--json",
                "--out",
            ])
            .arg(&out)
            .output()
            .expect("run wmr");
        assert!(
            output.status.success(),
            "wmr compare failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        let _ = std::fs::remove_dir_all(&out);
        serde_json::from_slice(&output.stdout).expect("one JSON object on stdout")
    })
}

fn figure(law: &str, key: &str) -> f64 {
    compare()["laws"][law][key]
        .as_f64()
        .unwrap_or_else(|| panic!("{law}.{key} is not a number"))
}

/// Steady-state max ‖e‖ [m].
fn e_max(law: &str) -> f64 {
    figure(law, "ss_max_norm_e_m")
}

/// Peak initial torque over both wheels [N·m].
fn tau0(law: &str) -> f64 {
    figure(law, "peak_tau_r_nm").max(figure(law, "peak_tau_l_nm"))
}

/// Steady-state max |s| over both wheels [rad/s].
fn s_max(law: &str) -> f64 {
    figure(law, "ss_max_abs_s1_rad_s").max(figure(law, "ss_max_abs_s2_rad_s"))
}

#[test]
fn json_has_the_documented_shape() {
    let doc = compare();
    assert_eq!(doc["scenario"], "circle");
    for law in ["baseline", "ch2", "ch3", "ch3-bl", "ch4"] {
        for key in KEYS {
            let v = &doc["laws"][law][key];
            let expect_null = law == "ch2" && key.starts_with("ss_max_abs_s");
            assert_eq!(v.is_null(), expect_null, "{law}.{key} = {v}");
            if !expect_null {
                assert!(v.as_f64().unwrap().is_finite(), "{law}.{key} = {v}");
            }
        }
    }
}

#[test]
fn claim_1_ch2_compensates_slip_where_the_baseline_cannot() {
    let ratio = e_max("baseline") / e_max("ch2");
    assert!(
        ratio >= 3.0,
        "baseline/ch2 steady-state max ‖e‖ = {ratio:.2}, claim: ≥ 3"
    );
}

#[test]
fn claim_2_ch3_is_more_accurate_than_ch2() {
    let ratio = e_max("ch2") / e_max("ch3");
    assert!(
        ratio >= 10.0,
        "ch2/ch3 steady-state max ‖e‖ = {ratio:.2}, claim: ≥ 10"
    );
}

#[test]
fn claim_3_ch3_asks_for_large_initial_torques() {
    let (ch2, ch3) = (tau0("ch2"), tau0("ch3"));
    assert!(
        ch3 > ch2,
        "peak initial |τ|: ch3 {ch3:.1} N·m vs ch2 {ch2:.1} N·m, claim: ch3 above"
    );
}

#[test]
fn claim_4_ch4_removes_the_initial_torque_peak() {
    let ratio = tau0("ch4") / tau0("ch3");
    assert!(
        ratio <= 1.0 / 3.0,
        "ch4/ch3 peak initial |τ| = {ratio:.3}, claim: ≤ 1/3"
    );
}

#[test]
fn claim_5_ch4_is_more_accurate_at_the_dynamic_level() {
    let ratio = s_max("ch4") / s_max("ch3");
    assert!(
        ratio <= 1.0 / 3.0,
        "ch4/ch3 steady-state max |s| = {ratio:.3}, claim: ≤ 1/3"
    );
    let (e3, e4) = (e_max("ch3"), e_max("ch4"));
    assert!(
        e4 <= e3,
        "steady-state max ‖e‖: ch4 {e4:.3e} m vs ch3 {e3:.3e} m, claim: no worse"
    );
}

#[test]
fn claim_6_the_anti_chattering_version_smooths_torque() {
    let ratio = figure("ch3", "ss_tv_tau_nm") / figure("ch3-bl", "ss_tv_tau_nm");
    assert!(
        ratio >= 5.0,
        "ch3/ch3-bl total variation of τ = {ratio:.1}, claim: ≥ 5"
    );
    let e_ratio = e_max("ch3-bl") / e_max("ch3");
    assert!(
        e_ratio <= 2.0,
        "ch3-bl/ch3 steady-state max ‖e‖ = {e_ratio:.2}, claim: ≤ 2"
    );
}
