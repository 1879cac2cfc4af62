//! What the laws' learning and adaptation carry, and how they fail (issue 7): the networks
//! against the function they stand for (computed from the true plant), the ablation (learning
//! off), adaptive gains that settle without binding a bound, saturation without windup, and
//! runs that diverge saying when and why.

use std::path::Path;

use wmr::config::{Actuator, Scenario};
use wmr::laws::LawKind;
use wmr::sim::{DivergenceReason, LawReport, RunEnd, RunStatus, run_with_ablation, simulate};

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn report(sc: &Scenario, law: LawKind) -> LawReport {
    let (_, r) = run_with_ablation(sc, law).unwrap();
    assert_eq!(r.status, RunEnd::Completed, "{law} on {}: {r:?}", sc.name);
    r
}

fn nrmse(r: &LawReport) -> (f64, f64) {
    let f = r.figures.unwrap();
    (
        f.ss_net_nrmse.unwrap(),
        f.ss_net_nrmse_with_disturbance.unwrap(),
    )
}

#[test]
fn networks_learn_the_function_they_stand_for_on_the_figure_eight() {
    let sc = scenario("figure-eight");
    // rms(f̂ − f)/rms(f) over the steady window; 1 is a network that learned nothing. The
    // issue's target, ≤ 0.3 against f_true (τ_d excluded), is met by ch4 alone; against
    // f_true + τ_d's term, what the networks' error signals drive them toward, ch2, ch3-bl and
    // ch4 meet it (docs/figures.md, "What the networks learn"). Bounds keep what is measured.
    let (ch4, ch4_d) = nrmse(&report(&sc, LawKind::Ch4));
    assert!(ch4 <= 0.3 && ch4_d <= 0.1, "ch4 nrmse {ch4} / {ch4_d}");
    let (ch3, ch3_d) = nrmse(&report(&sc, LawKind::Ch3Bl));
    assert!(ch3 <= 0.35 && ch3_d <= 0.3, "ch3-bl nrmse {ch3} / {ch3_d}");
    let (ch2, ch2_d) = nrmse(&report(&sc, LawKind::Ch2));
    assert!(ch2 <= 0.7 && ch2_d <= 0.3, "ch2 nrmse {ch2} / {ch2_d}");
    // ch2 has no robust term: its network learns τ_d with f. Without τ_d the two truths are one
    // and it has learned f.
    let mut calm = sc.clone();
    calm.disturbance.right_amplitude_nm = 0.0;
    calm.disturbance.left_amplitude_nm = 0.0;
    let (ch2_calm, _) = nrmse(&report(&calm, LawKind::Ch2));
    assert!(ch2_calm <= 0.3, "ch2 without τ_d: nrmse {ch2_calm}");
}

/// Plain ch3's robust term ϒ s/‖s‖ is a sliding mode: with ϒ above what f̂ leaves, it drives s
/// to a chattering zero-mean signal, and the tuning law Ŵ̇ ∝ ψ sᵀ has nothing to learn from.
/// The same law with ϒ below the network's residual learns: the negative is the law's, not the
/// network's. (ϒ = 1 N·m is what the circle's τ_d needs; 0.05 does not bound it.)
#[test]
fn plain_ch3s_sliding_mode_starves_its_network() {
    let sc = scenario("figure-eight");
    let learned = |upsilon_nm: f64| {
        let mut sc = sc.clone();
        sc.laws.ch3.upsilon_nm = upsilon_nm;
        let run = simulate(&sc, LawKind::Ch3).unwrap();
        assert_eq!(run.status, RunStatus::Completed, "ϒ = {upsilon_nm}");
        run.figures(&sc.metrics)
            .ss_net_nrmse_with_disturbance
            .unwrap()
    };
    let (dominant, small) = (learned(1.0), learned(0.05));
    assert!(dominant > 0.5, "ϒ = 1 N·m: nrmse {dominant}");
    assert!(
        small < 0.5 * dominant,
        "ϒ = 0.05 N·m: nrmse {small} vs {dominant}"
    );
}

#[test]
fn with_learning_off_ch2_tracks_worse_and_ch3_ch4_lose_their_dynamic_level_accuracy() {
    for name in ["circle", "figure-eight"] {
        let sc = scenario(name);
        let ch2 = report(&sc, LawKind::Ch2).ablation.unwrap();
        let ratio = ch2.ablation_ratio.unwrap();
        assert!(ratio >= 3.0, "{name}: ch2 off/on steady max‖e‖ = {ratio}");
    }
    // Where a robust term stands in for the network, its share shows at the dynamic level.
    let sc = scenario("figure-eight");
    for (law, at_least) in [(LawKind::Ch4, 3.0), (LawKind::Ch3Bl, 3.0)] {
        let a = report(&sc, law).ablation.unwrap();
        let s = a.ss_max_abs_s_ratio.unwrap();
        assert!(s >= at_least, "{law}: off/on steady max|s| = {s}");
    }
}

#[test]
fn no_adapted_quantity_sits_on_a_bound_in_the_reference_scenarios() {
    for name in ["circle", "figure-eight"] {
        let sc = scenario(name);
        for law in LawKind::ALL {
            let run = simulate(&sc, law).unwrap();
            let f = run.figures(&sc.metrics);
            assert_eq!(f.at_bound_fraction, 0.0, "{law} on {name}");
        }
    }
}

/// Γ̂ and ϒ̂ of ch4 over a 300 s run: they settle, growing less than 1 % over the last 100 s.
#[test]
fn adaptive_gains_settle_over_300_s() {
    for name in ["circle", "figure-eight"] {
        let mut sc = scenario(name);
        sc.duration_s = 300.0;
        let run = simulate(&sc, LawKind::Ch4).unwrap();
        assert_eq!(run.status, RunStatus::Completed, "{name}");
        let at = |t: f64| {
            let s = run.samples.iter().rfind(|s| s.t_s <= t).unwrap();
            (
                s.adaptation.gamma_hat_m_s.unwrap(),
                s.adaptation.upsilon_hat_nm.unwrap(),
            )
        };
        let (g200, u200) = at(200.0);
        let (g300, u300) = at(300.0);
        assert!(g300 <= 1.01 * g200, "{name}: Γ̂ {g200} → {g300}");
        assert!(u300 <= 1.01 * u200, "{name}: ϒ̂ {u200} → {u300}");
        assert!(g200 > 0.0 && u200 > 0.0, "{name}: the gains adapted");
    }
}

#[test]
fn saturated_laws_do_not_wind_up() {
    let mut sc = scenario("circle");
    for (limit, bound) in [(10.0, 5e-3), (5.0, 2e-2)] {
        sc.actuator = Some(Actuator {
            torque_limit_nm: limit,
        });
        for law in [LawKind::Ch3, LawKind::Ch3Bl, LawKind::Ch4] {
            let run = simulate(&sc, law).unwrap();
            assert_eq!(run.status, RunStatus::Completed, "{law} at ±{limit} N·m");
            let f = run.figures(&sc.metrics);
            assert!(
                f.saturated_fraction > 0.0,
                "{law}: ±{limit} N·m never reached"
            );
            assert!(
                f.ss_max_norm_e_m <= bound,
                "{law} at ±{limit} N·m: steady max‖e‖ {}",
                f.ss_max_norm_e_m
            );
        }
        for law in [LawKind::Baseline, LawKind::Ch2] {
            let run = simulate(&sc, law).unwrap();
            assert_eq!(run.status, RunStatus::Completed, "{law} at ±{limit} N·m");
            assert!(run.figures(&sc.metrics).ss_max_norm_e_m < 1.0, "{law}");
        }
    }
}

#[test]
fn ch4_is_smooth_where_ch3_bl_is_and_keeps_its_dynamic_level_advantage() {
    let sc = scenario("circle");
    let f = |law| simulate(&sc, law).unwrap().figures(&sc.metrics);
    let (ch3, ch3bl, ch4) = (f(LawKind::Ch3), f(LawKind::Ch3Bl), f(LawKind::Ch4));
    assert!(
        ch4.ss_tv_tau_nm <= 10.0 * ch3bl.ss_tv_tau_nm,
        "TV(τ): ch4 {} vs ch3-bl {}",
        ch4.ss_tv_tau_nm,
        ch3bl.ss_tv_tau_nm
    );
    let ratio = ch4.ss_max_abs_s_rad_s().unwrap() / ch3.ss_max_abs_s_rad_s().unwrap();
    assert!(ratio <= 1.0 / 3.0, "claim 5: ch4/ch3 max|s| = {ratio}");
}

fn diverged(sc: &Scenario, law: LawKind) -> (f64, DivergenceReason) {
    let run = simulate(sc, law).unwrap();
    let RunStatus::Diverged(d) = run.status else {
        panic!("{law} did not diverge on {}", sc.name)
    };
    assert!(
        run.samples
            .iter()
            .all(|s| s.torque_nm.iter().all(|t| t.is_finite())),
        "no non-finite torque is ever recorded"
    );
    (d.t_s, d.reason)
}

#[test]
fn a_run_that_fails_says_when_and_why() {
    // The plant overflows (a slip of 1e200 m/s): the next input is refused as non-finite.
    let mut sc = scenario("circle");
    sc.slip.right_m_s = 1e200;
    let (t, why) = diverged(&sc, LawKind::Ch3);
    assert!(matches!(why, DivergenceReason::NotFinite { .. }), "{why:?}");
    assert!(t < 1.0, "at {t} s");

    // ±1 N·m: ch3 cannot hold the circle and loses the target.
    let mut sc = scenario("circle");
    sc.actuator = Some(Actuator {
        torque_limit_nm: 1.0,
    });
    let (t, why) = diverged(&sc, LawKind::Ch3);
    assert!(
        matches!(why, DivergenceReason::LostTarget { error_m, .. } if error_m > 2.0),
        "{why:?}"
    );
    assert!(t >= sc.metrics.steady_from_s - 1e-6);

    // A sanity bound below what ch3 asks at the start.
    let mut sc = scenario("circle");
    sc.divergence.max_torque_nm = 100.0;
    let (t, why) = diverged(&sc, LawKind::Ch3);
    assert!(
        matches!(why, DivergenceReason::Torque { torque_nm, .. } if torque_nm > 100.0),
        "{why:?}"
    );
    assert!(t < 1.0);
}

/// The target on the axle line at the start (ζ1 = 0, where h is singular): every law stays
/// finite and bounded while ζ1 moves away from zero, the baseline included.
#[test]
fn a_start_beside_the_axle_stays_finite() {
    let mut sc = scenario("circle");
    sc.initial.pose.x_m = -3.0;
    sc.initial.pose.y_m = -0.5;
    sc.initial.pose.theta_rad = 0.0;
    for law in LawKind::ALL {
        let run = simulate(&sc, law).unwrap();
        assert_eq!(run.status, RunStatus::Completed, "{law}");
        let peak = run
            .samples
            .iter()
            .map(|s| s.torque_nm.amax())
            .fold(0.0, f64::max);
        assert!(peak < 500.0, "{law}: peak torque {peak} N·m");
    }
}

/// A run that ends before its steady window has no steady figures: NaN (written "NaN" in the
/// JSON), never a 0 that reads as perfect tracking.
#[test]
fn a_run_shorter_than_its_steady_window_has_no_steady_figures() {
    let mut sc = scenario("circle");
    sc.duration_s = 10.0;
    let f = simulate(&sc, LawKind::Ch4).unwrap().figures(&sc.metrics);
    for (name, v) in [
        ("max‖e‖", f.ss_max_norm_e_m),
        ("rms‖e‖", f.ss_rms_e_m),
        ("TV(τ)", f.ss_tv_tau_nm),
        ("max|s1|", f.ss_max_abs_s1_rad_s.unwrap()),
    ] {
        assert!(v.is_nan(), "{name} = {v} over an empty window");
    }
    assert!(f.peak_tau_nm() > 1.0, "the initial window was run: {f:?}");
}
