//! `wmr campaign` as a user runs it: the same lines on 1 and 2 threads, a resumed or merged
//! run equal to one run, the summary's documented shape (and its figures re-computed here from
//! the lines, independently of `wmr::sim::claims`), and bad campaign files refused with the
//! field named.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;
use wmr::campaign::{Campaign, CampaignError};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn wmr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wmr"))
        .current_dir(ROOT)
        .args(args)
        .output()
        .expect("run wmr")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "wmr failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("wmr-campaign-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A campaign over every kind of range on an 8 s circle (fast enough to run several times).
fn short_campaign(dir: &Path) -> PathBuf {
    std::fs::write(
        dir.join("short.toml"),
        format!(
            "base = \"{ROOT}/scenarios/circle.toml\"\nname = \"short\"\nduration_s = 8.0\n\
             [metrics]\nsteady_from_s = 4.0\nsteady_to_s = 8.0\ninitial_to_s = 2.0\n"
        ),
    )
    .unwrap();
    let path = dir.join("test.toml");
    std::fs::write(
        &path,
        r#"
name = "test"
description = "every kind of range, short runs"
base = "short.toml"
samples = 6
seed = 7
[slip]
scale = { min = 0.25, max = 2.0 }
[disturbance]
scale = { min = 0.0, max = 3.0 }
[start]
x_offset_m = { min = -1.0, max = 1.0 }
y_offset_m = { min = -1.0, max = 1.0 }
heading_offset_rad = { min = -1.5, max = 1.5 }
[model]
mass_factor = { min = 0.6, max = 1.0 }
inertia_factor = { min = 0.6, max = 1.0 }
[control]
period_s = { min = 0.0005, max = 0.005 }
[actuator]
torque_limit_nm = ["none", 20]
[target]
radius_m = { min = 2.5, max = 3.5 }
rate_rad_s = { min = 0.15, max = 0.25 }
"#,
    )
    .unwrap();
    path
}

fn run_campaign(config: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "campaign",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let stdout = ok(&wmr(&args));
    assert!(
        !out.join("test.jsonl.part").exists(),
        "the .part file is renamed when complete"
    );
    stdout
}

fn lines_of(out: &Path, name: &str) -> String {
    std::fs::read_to_string(out.join(format!("{name}.jsonl"))).unwrap()
}

#[test]
fn one_and_two_threads_write_identical_lines() {
    let dir = scratch("threads");
    let config = short_campaign(&dir);
    let (one, two) = (dir.join("one"), dir.join("two"));
    run_campaign(&config, &one, &["--threads", "1"]);
    run_campaign(&config, &two, &["--threads", "2"]);
    let lines = lines_of(&one, "test");
    assert_eq!(lines, lines_of(&two, "test"));
    assert_eq!(
        std::fs::read_to_string(one.join("test-summary.json")).unwrap(),
        std::fs::read_to_string(two.join("test-summary.json")).unwrap()
    );
    // 6 samples × 5 laws, in canonical order, each sample drawing its own values.
    let records: Vec<Value> = lines
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(records.len(), 30);
    let laws = ["baseline", "ch2", "ch3", "ch3-bl", "ch4"];
    for (i, r) in records.iter().enumerate() {
        assert_eq!(r["sample"], (i / 5) as u64, "{r}");
        assert_eq!(r["law"], laws[i % 5], "{r}");
        assert_eq!(r["seed"], 7);
        assert_eq!(r["overrides"], records[i / 5 * 5]["overrides"]);
        let o = &r["overrides"];
        for key in [
            "slip_scale",
            "disturbance_scale",
            "start_x_offset_m",
            "start_y_offset_m",
            "start_heading_offset_rad",
            "mass_factor",
            "inertia_factor",
            "control_period_s",
            "target_radius_m",
            "target_rate_rad_s",
        ] {
            assert!(o[key].is_f64(), "{key} in {o}");
        }
        let dt = o["control_period_s"].as_f64().unwrap();
        assert!((0.0005..=0.005).contains(&dt), "{o}");
        // The plant's RK4 step stays at most the base's 1 ms.
        let substeps = o["plant_substeps"].as_u64().unwrap() as f64;
        assert!(dt / substeps <= 1e-3 + 1e-12, "{o}");
        assert!(
            o["torque_limit_nm"] == "none" || o["torque_limit_nm"] == 20.0,
            "{o}"
        );
    }
    let overrides: Vec<&Value> = records.iter().step_by(5).map(|r| &r["overrides"]).collect();
    for (a, b) in overrides.iter().zip(&overrides[1..]) {
        assert_ne!(a, b, "samples draw different values");
    }
    // A new seed draws new samples.
    let other = dir.join("other");
    run_campaign(&config, &other, &["--seed", "8"]);
    assert_ne!(lines, lines_of(&other, "test"));
}

#[test]
fn resumed_and_merged_runs_write_the_lines_of_one_run() {
    let dir = scratch("resume");
    let config = short_campaign(&dir);
    let full = dir.join("full");
    run_campaign(&config, &full, &[]);
    let lines = lines_of(&full, "test");

    // Interrupted in the middle of a line: the torn line is dropped, the rest rerun.
    let torn = dir.join("torn.jsonl.part");
    let cut = &lines[..lines.len() * 2 / 5];
    assert!(!cut.ends_with('\n'));
    std::fs::write(&torn, cut).unwrap();
    let resumed = dir.join("resumed");
    let stdout = run_campaign(&config, &resumed, &["--resume", torn.to_str().unwrap()]);
    assert_eq!(lines_of(&resumed, "test"), lines);
    let rerun = 30 - cut.matches('\n').count();
    assert!(stdout.contains(&format!("\n{rerun} runs")), "{stdout}");

    // Three samples first, then six resuming from them.
    let small = dir.join("small");
    run_campaign(&config, &small, &["--samples", "3"]);
    let first = small.join("test.jsonl");
    let grown = dir.join("grown");
    run_campaign(
        &config,
        &grown,
        &["--resume", first.to_str().unwrap(), "--samples", "6"],
    );
    assert_eq!(lines_of(&grown, "test"), lines);

    // Two halves merged, out of order: nothing left to run, the lines of one run.
    let all: Vec<&str> = lines.lines().collect();
    let (a, b) = (dir.join("a.jsonl"), dir.join("b.jsonl"));
    std::fs::write(&a, all[13..].join("\n") + "\n").unwrap();
    std::fs::write(&b, all[..15].join("\n") + "\n").unwrap();
    let merged = dir.join("merged");
    let stdout = run_campaign(
        &config,
        &merged,
        &[
            "--resume",
            a.to_str().unwrap(),
            "--resume",
            b.to_str().unwrap(),
        ],
    );
    assert_eq!(lines_of(&merged, "test"), lines);
    assert!(stdout.contains("\n0 runs"), "{stdout}");
    // The output itself can be resumed in place.
    let own = merged.join("test.jsonl");
    run_campaign(&config, &merged, &["--resume", own.to_str().unwrap()]);
    assert_eq!(lines_of(&merged, "test"), lines);
}

#[test]
fn resume_refuses_lines_of_another_seed_configuration_or_sample() {
    let dir = scratch("refuse");
    let config = short_campaign(&dir);
    let out = dir.join("out");
    run_campaign(&config, &out, &["--samples", "1"]);
    let lines = out.join("test.jsonl");
    let resume = |extra: &[&str]| {
        let mut args = vec![
            "campaign",
            "--config",
            config.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--samples",
            "1",
            "--resume",
            lines.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = wmr(&args);
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = resume(&["--seed", "9"]);
    assert!(
        err.contains("line 1") && err.contains("seed 7, not 9"),
        "{err}"
    );

    // Another range: the configuration fingerprint differs.
    let text = std::fs::read_to_string(&config).unwrap();
    std::fs::write(&config, text.replace("max = 3.0", "max = 2.0")).unwrap();
    let err = resume(&[]);
    assert!(
        err.contains("line 1") && err.contains("configuration"),
        "{err}"
    );
    std::fs::write(&config, &text).unwrap();

    // A line whose overrides are not what its sample draws.
    let original = std::fs::read_to_string(&lines).unwrap();
    let first = original.lines().next().unwrap();
    let v: Value = serde_json::from_str(first).unwrap();
    let slip = v["overrides"]["slip_scale"].to_string();
    let forged = first.replace(&slip, "1.0");
    std::fs::write(&lines, format!("{forged}\n")).unwrap();
    let err = resume(&[]);
    assert!(err.contains("overrides"), "{err}");
}

/// Quantiles must be numbers in order.
fn assert_quantiles(q: &Value, what: &str) {
    let get = |k: &str| {
        q[k].as_f64()
            .unwrap_or_else(|| panic!("{what}.{k} = {}", q[k]))
    };
    let (p5, p50, p95, max) = (get("p5"), get("p50"), get("p95"), get("max"));
    assert!(p5 <= p50 && p50 <= p95 && p95 <= max, "{what}: {q}");
}

fn fraction_in_unit(v: &Value, what: &str) -> f64 {
    let f = v.as_f64().unwrap_or_else(|| panic!("{what} = {v}"));
    assert!((0.0..=1.0).contains(&f), "{what} = {f}");
    f
}

#[test]
fn the_shipped_campaign_summarizes_in_its_documented_shape() {
    let out = scratch("shipped");
    let stdout = ok(&wmr(&[
        "campaign",
        "--config",
        "campaigns/robustness.toml",
        "--samples",
        "20",
        "--out",
        out.to_str().unwrap(),
    ]));
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("robustness-summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["campaign"], "robustness");
    assert_eq!(summary["samples"], 20);
    fraction_in_unit(&summary["all_claims_hold_fraction"], "all claims");
    let claims = summary["claims"].as_array().unwrap();
    assert_eq!(claims.len(), 6);
    for (i, c) in claims.iter().enumerate() {
        assert_eq!(c["number"], i as u64 + 1);
        let name = c["name"].as_str().unwrap();
        assert!(stdout.contains(name), "the table shows claim {name}");
        fraction_in_unit(&c["holds_fraction"], name);
        let conditions = c["conditions"].as_array().unwrap();
        assert!(!conditions.is_empty());
        for d in conditions {
            fraction_in_unit(&d["holds_fraction"], name);
            assert!(d["threshold"].as_f64().unwrap() > 0.0);
            assert!(d["worst"]["sample"].as_u64().unwrap() < 20, "{d}");
            assert!(d["worst"]["ratios"][0].is_f64(), "{d}");
            assert_quantiles(&d["quantiles"], name);
        }
    }
    let laws = summary["laws"].as_array().unwrap();
    let names: Vec<&str> = laws.iter().map(|l| l["law"].as_str().unwrap()).collect();
    assert_eq!(names, ["baseline", "ch2", "ch3", "ch3-bl", "ch4"]);
    for l in laws {
        let law = l["law"].as_str().unwrap();
        assert_eq!(l["runs"], 20);
        fraction_in_unit(&l["diverged_fraction"], law);
        if l["diverged"] != 20 {
            assert_quantiles(&l["ss_max_norm_e_m"], law);
            assert_quantiles(&l["peak_tau_nm"], law);
        }
    }

    // Re-computed from the lines here: claim 1 (baseline/ch2 steady max‖e‖ ≥ 3) and the
    // laws' diverged counts. No figure is null except where it does not apply (ch2 has no s).
    let text = std::fs::read_to_string(out.join("robustness.jsonl")).unwrap();
    let records: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(records.len(), 100);
    let e = |sample: usize, law: &str| -> Option<f64> {
        let r = records
            .iter()
            .find(|r| r["sample"] == sample as u64 && r["law"] == law)
            .unwrap();
        (r["status"] == "completed").then(|| r["figures"]["ss_max_norm_e_m"].as_f64().unwrap())
    };
    let ratios: Vec<Option<f64>> = (0..20)
        .map(|i| Some(e(i, "baseline")? / e(i, "ch2")?))
        .collect();
    let holds = ratios
        .iter()
        .filter(|r| r.is_some_and(|r| r >= 3.0))
        .count();
    let claim1 = &claims[0]["conditions"][0];
    assert_eq!(
        claim1["holds_fraction"].as_f64().unwrap(),
        holds as f64 / 20.0
    );
    let worst = ratios
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert_eq!(claim1["worst"]["ratios"][0].as_f64().unwrap(), worst);
    for l in laws {
        let diverged = records
            .iter()
            .filter(|r| r["law"] == l["law"] && r["status"] == "diverged")
            .count();
        assert_eq!(l["diverged"], diverged as u64);
        // The largest steady max‖e‖ of the completed runs, and the median between the 10th
        // and 11th of 20 when none diverged.
        let mut e: Vec<f64> = records
            .iter()
            .filter(|r| r["law"] == l["law"] && r["status"] == "completed")
            .map(|r| r["figures"]["ss_max_norm_e_m"].as_f64().unwrap())
            .collect();
        e.sort_by(f64::total_cmp);
        if let Some(&max) = e.last() {
            assert_eq!(l["ss_max_norm_e_m"]["max"].as_f64().unwrap(), max);
        }
        if e.len() == 20 {
            let p50 = l["ss_max_norm_e_m"]["p50"].as_f64().unwrap();
            assert!(e[9] <= p50 && p50 <= e[10], "{p50} vs {} {}", e[9], e[10]);
        }
    }
    for r in &records {
        assert!(
            r["status"] == "completed" || r["status"] == "diverged",
            "{r}"
        );
        if r["status"] == "diverged" {
            assert!(
                r["figures"].is_null(),
                "a diverged run reports no figures: {r}"
            );
            continue;
        }
        for (key, v) in r["figures"].as_object().unwrap() {
            let not_applicable = (r["law"] == "ch2" && key.starts_with("ss_max_abs_s"))
                || (r["law"] != "ch4" && key.ends_with("_hat_m_s"))
                || (r["law"] != "ch4" && key.ends_with("_hat_nm"))
                || (r["law"] != "ch4" && key.ends_with("_hat_growth"));
            assert_eq!(v.is_null(), not_applicable, "{key} = {v} in {r}");
        }
    }

    let svg = std::fs::read_to_string(out.join("robustness.svg")).unwrap();
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    for title in [
        "CDF of steady max‖e‖",
        "claim 1: baseline/ch2 steady max‖e‖",
        "claim 5: ch4/ch3 steady max|s|",
        "claim 6: ch3/ch3-bl steady TV(τ)",
    ] {
        assert!(svg.contains(title), "{title}");
    }
}

/// The error a campaign text gets, with `base` pointing at the circle.
/// The sensing campaign's ranges: the sensors' noise, the pose's rate and latency and every
/// sample's own noise seed are drawn and recorded; a sensor faster than a drawn control rate
/// is sampled at that rate, so every sample is a valid scenario.
#[test]
fn a_sensing_campaign_draws_the_sensors_and_runs_every_sample() {
    let dir = scratch("sensing");
    std::fs::write(
        dir.join("short.toml"),
        format!(
            "base = \"{ROOT}/scenarios/realistic-sensing.toml\"\nname = \"short\"\n\
             duration_s = 6.0\n[metrics]\nsteady_from_s = 3.0\nsteady_to_s = 6.0\n\
             initial_to_s = 2.0\n"
        ),
    )
    .unwrap();
    let config = dir.join("test.toml");
    std::fs::write(
        &config,
        "name = \"test\"\ndescription = \"sensors\"\nbase = \"short.toml\"\nsamples = 4\n\
         seed = 3\n[control]\nperiod_s = { min = 0.002, max = 0.005 }\n[sensors]\n\
         noise_scale = { min = 0.0, max = 3.0 }\npose_rate_hz = { min = 20.0, max = 200.0 }\n\
         pose_latency_s = { min = 0.0, max = 0.03 }\n",
    )
    .unwrap();
    let out = dir.join("out");
    run_campaign(&config, &out, &[]);
    let records: Vec<Value> = lines_of(&out, "test")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(records.len(), 20);
    let mut seeds = Vec::new();
    for r in &records {
        let o = &r["overrides"];
        let k = o["sensor_noise_scale"].as_f64().unwrap();
        let rate = o["pose_rate_hz"].as_f64().unwrap();
        let latency = o["pose_latency_s"].as_f64().unwrap();
        assert!(
            (0.0..=3.0).contains(&k) && (20.0..=200.0).contains(&rate),
            "{o}"
        );
        assert!((0.0..=0.03).contains(&latency), "{o}");
        seeds.push(o["sensor_seed"].as_u64().unwrap());
        assert!(
            r["status"] == "completed" || r["status"] == "diverged",
            "{r}"
        );
        if r["status"] == "completed" {
            assert!(r["figures"]["est_position_rms_m"].is_f64(), "{r}");
        }
    }
    seeds.dedup();
    assert_eq!(seeds.len(), 4, "each sample draws its own noise seed");
    let _ = std::fs::remove_dir_all(&dir);
}

fn error_of(text: &str) -> String {
    let origin = Path::new(ROOT).join("campaigns/x.toml");
    let head = "name = \"x\"\ndescription = \"x\"\nbase = \"../scenarios/circle.toml\"\n\
                samples = 10\nseed = 1\n";
    match Campaign::from_toml_str(&format!("{head}{text}"), &origin) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_campaign_files_are_refused_with_the_field_named() {
    for (text, expect) in [
        (
            "[slip]\nscal = { min = 1.0, max = 2.0 }\n",
            "unknown field `scal`",
        ),
        (
            "[slip]\nscale = { min = -1.0, max = 2.0 }\n",
            "`slip.scale.min` must be finite and ≥ 0, got -1",
        ),
        (
            "[disturbance]\nscale = { min = 2.0, max = 1.0 }\n",
            "`disturbance.scale` min 2 exceeds max 1",
        ),
        (
            "[model]\nmass_factor = { min = 0.0, max = 1.0 }\n",
            "`model.mass_factor.min` must be finite and > 0",
        ),
        (
            "[control]\nperiod_s = { min = 0.001, max = 100.0 }\n",
            "`control.period_s.max`",
        ),
        (
            "[control]\nperiod_s = { min = 0.001 }\n",
            "missing field `max`",
        ),
        (
            "[actuator]\ntorque_limit_nm = [\"none\", -5.0]\n",
            "`actuator.torque_limit_nm[1]` must be finite and > 0",
        ),
        (
            "[actuator]\ntorque_limit_nm = [\"unlimited\"]\n",
            "\"none\" or a torque limit",
        ),
        (
            "[actuator]\ntorque_limit_nm = []\n",
            "`actuator.torque_limit_nm` must name at least one choice",
        ),
        (
            "[sensors]\npose_rate_hz = { min = 20.0, max = 200.0 }\n",
            "`sensors` needs a base scenario that declares `[sensors]`",
        ),
        (
            "[start]\nheading_offset_rad = { min = -1.0, max = nan }\n",
            "`start.heading_offset_rad.max` must be finite",
        ),
        (
            "[target]\nradius = { min = 1.0, max = 2.0 }\n",
            "unknown field `radius`",
        ),
        ("colour = \"red\"\n", "unknown field `colour`"),
    ] {
        let err = error_of(text);
        assert!(err.contains(expect), "{text}: {err}");
    }
    let samples = Campaign::from_toml_str(
        "name = \"x\"\ndescription = \"x\"\nbase = \"../scenarios/circle.toml\"\nsamples = 0\nseed = 1\n",
        &Path::new(ROOT).join("campaigns/x.toml"),
    );
    assert!(matches!(samples, Err(CampaignError::Invalid { ref field, .. }) if field == "samples"));
    let missing = Campaign::from_toml_str(
        "name = \"x\"\ndescription = \"x\"\nbase = \"nowhere.toml\"\nsamples = 1\nseed = 1\n",
        &Path::new(ROOT).join("campaigns/x.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(missing.contains("nowhere.toml"), "{missing}");
    // Through the command line: a non-zero exit and the file and field on stderr.
    let dir = scratch("bad");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        format!(
            "name = \"x\"\ndescription = \"x\"\nbase = \"{ROOT}/scenarios/circle.toml\"\n\
             samples = 1\nseed = 1\n[slip]\nscale = {{ min = 3.0, max = 1.0 }}\n"
        ),
    )
    .unwrap();
    let o = wmr(&[
        "campaign",
        "--config",
        bad.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("bad.toml") && stderr.contains("`slip.scale` min 3 exceeds max 1"),
        "{stderr}"
    );
}

/// `batch_lines` (what the Python package's Dask tasks run) gives the runner's lines for its
/// samples, whatever the split; `Known::from_text` reads them back as `--resume` does.
#[test]
fn batches_give_the_runners_lines_and_resume_from_text() {
    use wmr::campaign::{Known, Options, batch_lines, run};
    let dir = scratch("batches");
    let config = short_campaign(&dir);
    let campaign = Campaign::load(&config).unwrap();
    let options = Options {
        samples: 3,
        seed: 11,
        threads: 2,
    };
    let mut sink = Vec::new();
    let all = run(
        &campaign,
        &options,
        &Known::default(),
        &mut sink,
        &mut |_| {},
    )
    .unwrap();
    let mut split = batch_lines(&campaign, 11, 0..2).unwrap();
    split.extend(batch_lines(&campaign, 11, 2..3).unwrap());
    assert_eq!(split, all);
    assert_eq!(
        batch_lines(&campaign, 11, 1..2).unwrap(),
        all[5..10].to_vec()
    );
    // Sample 1 lacks a law's line: it is the one incomplete sample.
    let mut kept: Vec<String> = all.clone();
    kept.remove(7);
    let known =
        Known::from_text(&campaign, &options, Path::new("<kept>"), &kept.join("\n")).unwrap();
    assert_eq!(known.len(), 14);
    assert_eq!(known.incomplete_samples(3), vec![1]);
    let other = Options {
        seed: 12,
        ..options
    };
    let err =
        Known::from_text(&campaign, &other, Path::new("<kept>"), &kept.join("\n")).unwrap_err();
    assert!(err.to_string().contains("seed 11, not 12"), "{err}");
}
