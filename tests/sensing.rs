//! The laws on the sensors a robot has (`scenarios/realistic-sensing.toml`: 4096-count
//! encoders with the drive's PLL, a biased noisy gyro, a 100 Hz pose 10 ms late with 1 mm /
//! 1 mrad noise), fed by the estimator: the sensing issue's targets, as ratios to the same
//! scenario sensed exactly where the issue states them so, and the mechanism of the one it
//! does not meet (TV(τ)).

use std::path::Path;

use wmr::config::Scenario;
use wmr::laws::LawKind;
use wmr::sim::{Figures, Run, RunStatus, simulate, write_csv};

mod common;
use common::allocations;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The same scenario with exact sensing: the plant's state at every instant, no estimator.
fn exact_twin(sc: &Scenario) -> Scenario {
    let mut exact = sc.clone();
    exact.sensors = None;
    exact.estimator = None;
    exact
}

fn run(sc: &Scenario, law: LawKind) -> (Run, Figures) {
    let run = simulate(sc, law).unwrap();
    assert_eq!(run.status, RunStatus::Completed, "{law} on {}", sc.name);
    let f = run.figures(&sc.metrics);
    (run, f)
}

/// The scenario run for 300 s (steady from 40 s): the growth targets are over its last 100 s.
fn long(sc: &Scenario) -> Scenario {
    let mut s = sc.clone();
    s.duration_s = 300.0;
    s.metrics.steady_to_s = 300.0;
    s
}

#[test]
fn the_backstepping_laws_meet_the_targets_on_realistic_sensing() {
    let sc = long(&scenario("realistic-sensing"));
    for law in [LawKind::Ch3Bl, LawKind::Ch4] {
        let (_, f) = run(&sc, law);
        assert!(
            f.ss_max_norm_e_m <= 3e-3,
            "{law}: max‖e‖ {}",
            f.ss_max_norm_e_m
        );
        assert!(
            f.ss_max_abs_tau_nm <= 3.0,
            "{law}: max|τ| {}",
            f.ss_max_abs_tau_nm
        );
        let learned = f.ss_learning_fraction.unwrap();
        assert!(
            learned >= 0.8,
            "{law}: learns in {learned} of the steady steps"
        );
        // Settled: nothing grows by 1 % over the last third (the weight norms shrink slowly,
        // as with exact sensing, where they lose 2–3 % over it).
        for (what, g) in [
            ("Γ̂", f.gamma_hat_growth),
            ("ϒ̂", f.upsilon_hat_growth),
            ("‖W‖", f.weight_norm_growth),
        ] {
            if let Some(g) = g {
                assert!(g < 0.01, "{law}: {what} grows {g} over the last 100 s");
            }
        }
        let e = f.estimator.expect("an estimator runs");
        assert!(e.est_position_rms_m <= 0.5e-3, "{law}: {e:?}");
        assert!(e.est_heading_rms_rad <= 0.5e-3, "{law}: {e:?}");
        assert!(e.est_slip_nrmse <= 0.3, "{law}: {e:?}");
    }
    // ch4's adaptive gains do not integrate the noise: ϒ̂ ends where exact sensing leaves it,
    // not at the 35–220 the laws reached before their dead zones covered the noise.
    let (_, ch4) = run(&sc, LawKind::Ch4);
    let (_, ch4_exact) = run(&exact_twin(&sc), LawKind::Ch4);
    let (u, u0) = (
        ch4.max_upsilon_hat_nm.unwrap(),
        ch4_exact.max_upsilon_hat_nm.unwrap(),
    );
    assert!(u <= 2.0 * u0, "ch4 ϒ̂ {u} against {u0} with exact sensing");
}

#[test]
fn ch2_on_the_estimators_motion_stays_within_half_again_its_exact_error() {
    let sc = scenario("realistic-sensing");
    let (_, f) = run(&sc, LawKind::Ch2);
    let (_, f0) = run(&exact_twin(&sc), LawKind::Ch2);
    let ratio = f.ss_max_norm_e_m / f0.ss_max_norm_e_m;
    assert!(
        ratio <= 1.5,
        "ch2 max‖e‖ {} vs {} exact",
        f.ss_max_norm_e_m,
        f0.ss_max_norm_e_m
    );
}

/// The target TV(τ) ≤ 3× exact sensing is not met: TV(τ) is the dynamic level's gain times the
/// total variation of the wheel-speed estimate, which the encoders' quantization sets through
/// the wheel filter's bandwidth. The mechanism, measured: a quieter (narrower) wheel filter
/// lowers TV(τ) and pays in tracking error, as its speed estimate lags what the nominal model
/// misses (τ_d above all).
#[test]
fn torque_variation_is_set_by_the_wheel_speed_estimate_and_trades_against_tracking() {
    let sc = scenario("realistic-sensing");
    let (_, exact) = run(&exact_twin(&sc), LawKind::Ch3Bl);
    let (_, wide) = run(&sc, LawKind::Ch3Bl);
    assert!(
        wide.ss_tv_tau_nm > 3.0 * exact.ss_tv_tau_nm,
        "TV {} vs {} exact: the negative is gone, update docs/sensing.md",
        wide.ss_tv_tau_nm,
        exact.ss_tv_tau_nm
    );
    let mut quiet = sc.clone();
    let mut est = quiet.estimator_config();
    est.wheel_acceleration_walk_rad_s3_sqrt_hz /= 10.0;
    quiet.estimator = Some(est);
    let (_, narrow) = run(&quiet, LawKind::Ch3Bl);
    assert!(
        narrow.ss_tv_tau_nm < 0.5 * wide.ss_tv_tau_nm,
        "TV {} with the narrower wheel filter vs {}",
        narrow.ss_tv_tau_nm,
        wide.ss_tv_tau_nm
    );
    assert!(
        narrow.ss_max_norm_e_m > 1.5 * wide.ss_max_norm_e_m,
        "max‖e‖ {} with the narrower wheel filter vs {}",
        narrow.ss_max_norm_e_m,
        wide.ss_max_norm_e_m
    );
}

/// The same seed gives the same bits; another seed gives other bits (and the same figures to
/// within what noise moves them).
#[test]
fn noise_is_deterministic_in_its_seed() {
    let mut sc = scenario("realistic-sensing");
    sc.duration_s = 10.0;
    sc.metrics.steady_from_s = 5.0;
    sc.metrics.steady_to_s = 10.0;
    let csv = |r: &Run| {
        let mut bytes = Vec::new();
        write_csv(r, &mut bytes).unwrap();
        bytes
    };
    let (a, _) = run(&sc, LawKind::Ch4);
    let (b, _) = run(&sc, LawKind::Ch4);
    assert!(csv(&a) == csv(&b), "same seed, other bits");
    let mut other = sc.clone();
    other.sensors.as_mut().unwrap().seed += 1;
    let (c, _) = run(&other, LawKind::Ch4);
    let differ = a
        .samples
        .iter()
        .zip(&c.samples)
        .filter(|(x, y)| x.torque_nm != y.torque_nm)
        .count();
    assert!(
        differ > a.samples.len() / 2,
        "another seed moved {differ} torques"
    );
}

/// Told the slip estimate (`estimator.slip_to_laws`), the baseline, which assumes pure rolling,
/// cancels the estimated χ̂: its error falls from the slip's bias to a few millimetres.
#[test]
fn the_slip_estimate_told_to_the_baseline_compensates_its_slip() {
    let sc = scenario("realistic-sensing");
    let (_, blind) = run(&sc, LawKind::Baseline);
    let mut told = sc.clone();
    let mut est = told.estimator_config();
    est.slip_to_laws = true;
    told.estimator = Some(est);
    let (_, f) = run(&told, LawKind::Baseline);
    assert!(
        f.ss_max_norm_e_m < blind.ss_max_norm_e_m / 20.0,
        "baseline max‖e‖ {} told the slip, {} not",
        f.ss_max_norm_e_m,
        blind.ss_max_norm_e_m
    );
}

/// A scenario that declares no sensors measures the plant exactly: no estimator, and the
/// estimator's figures do not apply.
#[test]
fn without_sensors_no_estimator_runs() {
    let sc = exact_twin(&scenario("realistic-sensing"));
    let (run, f) = run(&sc, LawKind::Ch4);
    assert!(f.estimator.is_none());
    assert!(run.samples.iter().all(|s| s.estimate.is_none()));
}

/// The sensors' sampling and the controller's step (estimator, late poses re-filtered, law)
/// make no heap allocation, for every law, over the start (the estimator waiting for its
/// first pose, then starting) and two seconds of closed loop.
#[test]
fn sensing_and_the_estimated_controller_make_no_heap_allocation() {
    let sc = scenario("realistic-sensing");
    for law in LawKind::ALL {
        let mut controller = sc.controller(law, &sc.laws).unwrap();
        let mut sensors = sc.sensors();
        let mut plant = sc.plant();
        let mut counted = 0;
        for _ in 0..2000 {
            let truth = plant.measure();
            let target = sc.target.at(truth.t_s);
            let before = allocations();
            let frame = sensors.sample(&truth);
            let step = controller.step(&frame, &target).unwrap();
            counted += allocations() - before;
            plant.step(sc.control_period_s, &step.torque_nm());
        }
        assert_eq!(counted, 0, "{law}: {counted} allocations in 2000 steps");
        let before = allocations();
        controller.reset();
        assert_eq!(allocations(), before, "{law}: reset allocates");
    }
}

/// The wet patch (slip doubling over 1 s) sensed as on a robot: the blind laws lose most of
/// their exact-sensing accuracy there. Mechanism, measured: the kinematic robust term, its gain
/// capped by the pose noise, cannot take the slip change out at once, and the estimator lags
/// the change (its slip walk fits a slowly varying floor; the innovation-based scaling shortens
/// the lag). Told the slip estimate, the law cancels χ̂ and recovers most of it.
#[test]
fn a_wet_patch_sensed_as_on_a_robot_costs_accuracy_the_slip_estimate_wins_back() {
    let realistic = scenario("realistic-sensing");
    let mut sc = scenario("wet-patch");
    sc.sensors = realistic.sensors;
    let (_, exact) = run(&exact_twin(&sc), LawKind::Ch4);
    let (_, blind) = run(&sc, LawKind::Ch4);
    let mut told = sc.clone();
    let mut est = told.estimator_config();
    est.slip_to_laws = true;
    told.estimator = Some(est);
    let (_, f) = run(&told, LawKind::Ch4);
    let (e0, e_blind, e_told) = (
        exact.ss_max_norm_e_m,
        blind.ss_max_norm_e_m,
        f.ss_max_norm_e_m,
    );
    assert!(e_blind > 5.0 * e0, "blind {e_blind} vs exact {e0}");
    assert!(e_told < e_blind / 4.0, "told {e_told} vs blind {e_blind}");
}
