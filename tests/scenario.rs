//! Scenario files: every shipped one loads; bad ones are rejected with the field named.

use std::path::{Path, PathBuf};

use wmr::config::Scenario;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn circle_text() -> String {
    std::fs::read_to_string(dir().join("circle.toml")).unwrap()
}

/// The circle with one line replaced; the error must mention `expect`.
fn rejects(replace: &str, with: &str, expect: &[&str]) {
    let text = circle_text();
    assert!(
        text.contains(replace),
        "fixture line `{replace}` not in circle.toml"
    );
    let bad = text.replacen(replace, with, 1);
    let err = Scenario::from_toml_str(&bad, &dir().join("bad.toml"))
        .unwrap_err()
        .to_string();
    for e in expect {
        assert!(
            err.contains(e),
            "error for `{with}` does not name `{e}`: {err}"
        );
    }
}

#[test]
fn every_shipped_scenario_loads() {
    for name in [
        "circle",
        "figure-eight",
        "wet-patch",
        "payload",
        "saturated",
    ] {
        let sc =
            Scenario::load(&dir().join(format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(sc.name, name);
        assert_eq!(sc.steps(), 60_000);
    }
}

#[test]
fn variants_change_only_what_they_say() {
    let circle = Scenario::load(&dir().join("circle.toml")).unwrap();
    let wet = Scenario::load(&dir().join("wet-patch.toml")).unwrap();
    let payload = Scenario::load(&dir().join("payload.toml")).unwrap();
    let saturated = Scenario::load(&dir().join("saturated.toml")).unwrap();
    // Same gains everywhere but the saturated command limit.
    assert_eq!(wet.laws, circle.laws);
    assert_eq!(payload.laws, circle.laws);
    assert_eq!(saturated.laws.ch4, circle.laws.ch4);
    assert_eq!(saturated.actuator.unwrap().torque_limit_nm, 20.0);
    assert_eq!(wet.slip.patch.unwrap().gain, 2.0);
    assert_eq!(payload.payload.unwrap().mass_factor, 1.5);
    assert_eq!(wet.robot, circle.robot);
    assert!(circle.payload.is_none() && circle.actuator.is_none() && circle.slip.patch.is_none());
}

#[test]
fn the_circle_is_the_reference_setting() {
    let sc = Scenario::load(&dir().join("circle.toml")).unwrap();
    assert_eq!(sc.robot, wmr::model::RobotParams::REFERENCE);
    assert_eq!(sc.target, wmr::model::Trajectory::CIRCLE);
    assert_eq!(sc.control_period_s, 1e-3);
    let nominal = sc.nominal_robot();
    assert!((nominal.mass_kg - 0.8 * 12.0).abs() < 1e-12);
    assert!((nominal.yaw_inertia_kg_m2 - 0.8 * 0.6).abs() < 1e-12);
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    rejects(
        "rise_time_s = 1.0",
        "rise_time_s = 1.0\nrise_tme_s = 2.0",
        &["rise_tme_s"],
    );
    rejects("[laws.ch4]\n", "[laws.ch4]\nrhoo = 0.3\n", &["rhoo"]);
    rejects(
        "name = \"circle\"",
        "name = \"circle\"\ncolour = \"red\"",
        &["colour"],
    );
}

#[test]
fn missing_fields_are_rejected_by_name() {
    rejects("mass_kg = 12.0\n", "", &["mass_kg"]);
    rejects("gamma_m_s = 1.0\n", "", &["gamma_m_s"]);
    rejects("duration_s = 60.0\n", "", &["duration_s"]);
}

#[test]
fn non_physical_values_are_rejected_by_name() {
    rejects("mass_kg = 12.0", "mass_kg = -12.0", &["mass_kg", "-12"]);
    rejects(
        "wheel_radius_m = 0.10",
        "wheel_radius_m = 0.0",
        &["wheel_radius_m"],
    );
    rejects(
        "half_track_m = 0.20",
        "half_track_m = nan",
        &["half_track_m"],
    );
    rejects("duration_s = 60.0", "duration_s = inf", &["duration_s"]);
    rejects(
        "control_period_s = 0.001",
        "control_period_s = -0.001",
        &["control_period_s"],
    );
    rejects("rho = 0.5", "rho = 1.5", &["laws.ch4.rho"]);
    rejects(
        "desired_distance_m = 1.0",
        "desired_distance_m = 0.0",
        &["laws.common.desired_distance_m"],
    );
    rejects(
        "lambda_per_s = [1.0, 1.0]",
        "lambda_per_s = [1.0, -1.0]",
        &["laws.common.lambda_per_s"],
    );
    rejects(
        "rise_time_s = 1.0",
        "rise_time_s = 0.0",
        &["slip.rise_time_s"],
    );
    rejects(
        "mass_factor = 0.8",
        "mass_factor = 0.0",
        &["uncertainty.mass_factor"],
    );
    rejects("x_m = -4.0", "x_m = nan", &["initial.pose.x_m"]);
    rejects(
        "right_amplitude_nm = 0.5",
        "right_amplitude_nm = inf",
        &["disturbance.right_amplitude_nm"],
    );
    rejects("hidden = 10", "hidden = 0", &["hidden"]);
    rejects(
        "lost_target_m = 2.0",
        "lost_target_m = -1.0",
        &["divergence.lost_target_m"],
    );
    rejects(
        "nodes_per_input = 2, gain_w = 1000.0",
        "nodes_per_input = 5, gain_w = 1000.0",
        &["nodes_per_input"],
    );
}

#[test]
fn a_wrong_type_names_the_field() {
    rejects(
        "plant_substeps = 1",
        "plant_substeps = \"one\"",
        &["plant_substeps"],
    );
    rejects("default_law = \"ch4\"", "default_law = \"ch9\"", &["ch9"]);
}

#[test]
fn a_missing_base_names_the_file() {
    let text = "base = \"no-such-file.toml\"\nname = \"x\"\n";
    let err = Scenario::from_toml_str(text, &dir().join("x.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("no-such-file.toml"), "{err}");
}

#[test]
fn the_builtin_circle_is_the_shipped_file() {
    let shipped = Scenario::load(&dir().join("circle.toml")).unwrap();
    assert_eq!(Scenario::builtin_circle(), shipped);
}

/// A drive speed estimate of another `method` over a base's replaces its table whole (the two
/// methods have different keys), as a target of another `shape` does; bad sensor values are
/// refused with the field named.
#[test]
fn sensor_tables_override_and_are_checked() {
    let base = dir().join("realistic-sensing.toml");
    let text = format!(
        "base = \"{}\"\n[sensors.encoders]\nspeed = {{ method = \"window\", window_s = 0.004 }}\n",
        base.display()
    );
    let sc = Scenario::from_toml_str(&text, &dir().join("window.toml")).unwrap();
    let e = sc.sensors.unwrap().encoders.unwrap();
    assert_eq!(
        e.speed,
        wmr::sensors::SpeedEstimate::Window { window_s: 0.004 }
    );
    assert_eq!(
        e.counts_per_rev, 4096,
        "the rest of the base's table is kept"
    );
    for (over, expect) in [
        ("[sensors.gyro]\nrate_hz = 2000.0\n", "sensors.gyro.rate_hz"),
        (
            "[sensors.pose]\nnoise_xy_m = -1.0\n",
            "sensors.pose.noise_xy_m",
        ),
        (
            "[sensors.pose]\ndropout_probability = 1.0\n",
            "sensors.pose.dropout_probability",
        ),
        (
            "[sensors.encoders]\nspeed = { method = \"pll\", bandwidth_rad_s = 900.0 }\n",
            "sensors.encoders.speed.bandwidth_rad_s",
        ),
        ("[estimator]\nhistory_s = 0.005\n", "estimator.history_s"),
    ] {
        let text = format!("base = \"{}\"\n{over}", base.display());
        let err = Scenario::from_toml_str(&text, &dir().join("bad.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(expect), "`{over}`: {err}");
    }
    let exact = format!(
        "base = \"{}\"\n[estimator]\nenabled = true\n",
        dir().join("circle.toml").display()
    );
    let err = Scenario::from_toml_str(&exact, &dir().join("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("needs `[sensors]`"), "{err}");
}

/// A scenario as data: a file's table with its `base` resolved runs as the file does, a
/// table with a `base` resolves it against its origin, and the error names the field.
#[test]
fn a_resolved_table_is_the_scenario_and_errors_name_their_field() {
    let wet = dir().join("wet-patch.toml");
    let table = Scenario::resolved_table(&wet).unwrap();
    assert!(!table.contains_key("base"));
    assert_eq!(
        Scenario::from_table_at(table.clone(), &wet).unwrap(),
        Scenario::load(&wet).unwrap()
    );
    let mut over: toml::Table = toml::from_str("base = \"circle.toml\"\nduration_s = 5.0").unwrap();
    let sc = Scenario::from_table_at(over.clone(), &dir().join("x.toml")).unwrap();
    assert_eq!(sc.duration_s, 5.0);
    over.insert("duration_s".into(), toml::Value::String("long".into()));
    let err = Scenario::from_table_at(over, &dir().join("x.toml")).unwrap_err();
    assert_eq!(err.field().as_deref(), Some("duration_s"));
    let mut bad = table;
    bad["laws"]["ch4"]
        .as_table_mut()
        .unwrap()
        .insert("rho".into(), toml::Value::Float(1.5));
    let err = Scenario::from_table_at(bad, &wet).unwrap_err();
    assert_eq!(err.field().as_deref(), Some("laws.ch4.rho"), "{err}");
    let err = Scenario::load(&dir().join("missing.toml")).unwrap_err();
    assert_eq!(err.field(), None);
}
