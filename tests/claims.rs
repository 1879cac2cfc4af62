//! The six claims of the dissertation (`shared/spec/reference-scenario.md`, "What the
//! dissertation claims"), each asserted as its ratio on the circle scenario, through the
//! `wmr compare --json` the README shows. The claims themselves (ratios, thresholds) are
//! defined once, in `wmr::sim::claims`.

use std::collections::HashMap;
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;
use wmr::laws::LawKind;
use wmr::sim::claims::{CLAIMS, LawFigures};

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
        let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("wmr-claims-{}", std::process::id()));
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

/// The figures of every law that did not diverge, as `wmr compare --json` gives them.
fn laws() -> &'static HashMap<LawKind, LawFigures> {
    static LAWS: OnceLock<HashMap<LawKind, LawFigures>> = OnceLock::new();
    LAWS.get_or_init(|| {
        LawKind::ALL
            .iter()
            .filter(|law| compare()["laws"][law.name()]["status"] != "diverged")
            .map(|&law| {
                let figures = LawFigures::from_json(&compare()["laws"][law.name()])
                    .unwrap_or_else(|e| panic!("{law}: {e}"));
                (law, figures)
            })
            .collect()
    })
}

/// Claim `number` (one definition, `wmr::sim::claims::CLAIMS`, shared with `wmr campaign`)
/// holds on the circle.
fn assert_claim(number: u8) {
    let claim = CLAIMS
        .iter()
        .find(|c| c.number == number)
        .expect("claims 1 to 6");
    let outcome = claim
        .evaluate(&|law| laws().get(&law))
        .expect("every figure a claim reads");
    let diverged: Vec<&str> = LawKind::ALL
        .iter()
        .filter(|law| !laws().contains_key(law))
        .map(|law| law.name())
        .collect();
    assert!(outcome.holds(), "{outcome} (diverged: {diverged:?})");
}

#[test]
fn json_has_the_documented_shape() {
    let doc = compare();
    assert_eq!(doc["scenario"], "circle");
    for law in ["baseline", "ch2", "ch3", "ch3-bl", "ch4"] {
        assert_eq!(doc["laws"][law]["status"], "completed", "{law}");
        assert_eq!(doc["laws"][law]["law"], law);
        let ablation = &doc["laws"][law]["ablation"];
        assert!(
            ablation["ablation_ratio"]
                .as_f64()
                .is_some_and(f64::is_finite),
            "{law}: ablation {ablation}"
        );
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
    assert_claim(1);
}

#[test]
fn claim_2_ch3_is_more_accurate_than_ch2() {
    assert_claim(2);
}

#[test]
fn claim_3_ch3_asks_for_large_initial_torques() {
    assert_claim(3);
}

#[test]
fn claim_4_ch4_removes_the_initial_torque_peak() {
    assert_claim(4);
}

#[test]
fn claim_5_ch4_is_more_accurate_at_the_dynamic_level() {
    assert_claim(5);
}

#[test]
fn claim_6_the_anti_chattering_version_smooths_torque() {
    assert_claim(6);
}
