//! Properties every law must have: no heap allocation in a step, same inputs → same bits,
//! finite torques at the singular geometry, no reading of slip.

use std::path::Path;

use nalgebra::Vector2;
use wmr::config::Scenario;
use wmr::laws::{AnyLaw, ControlInput, Law, LawKind};
use wmr::model::{Measurement, Pose, TargetState};
use wmr::sim::simulate;

mod common;
use common::allocations;

fn circle() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/circle.toml")).unwrap()
}

#[test]
fn the_counter_sees_allocations() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > before);
    drop(v);
}

#[test]
fn a_step_of_every_law_makes_no_heap_allocation() {
    let sc = circle();
    for law in LawKind::ALL {
        let mut controller = sc.build_law(law).unwrap();
        let mut plant = sc.plant();
        let mut stepped_allocations = 0;
        // Two seconds of closed loop: the transient, where every branch is exercised.
        for _ in 0..2000 {
            let measurement = plant.measure();
            let input = ControlInput {
                measurement,
                target: sc.target.at(measurement.t_s),
                pose_rate: None,
                noise: None,
                slip_m_s: None,
            };
            let before = allocations();
            let out = controller.step(&input);
            stepped_allocations += allocations() - before;
            plant.step(sc.control_period_s, &out.torque_nm);
        }
        assert_eq!(
            stepped_allocations, 0,
            "{law}: {stepped_allocations} allocations in 2000 steps"
        );
        let before = allocations();
        controller.reset();
        assert_eq!(allocations(), before, "{law}: reset allocates");
    }
}

#[test]
fn a_run_is_deterministic_to_the_bit() {
    let mut sc = circle();
    sc.duration_s = 5.0;
    for law in LawKind::ALL {
        let a = simulate(&sc, law).unwrap();
        let b = simulate(&sc, law).unwrap();
        assert_eq!(a.samples.len(), b.samples.len());
        for (x, y) in a.samples.iter().zip(&b.samples) {
            let bits = |s: &wmr::sim::Sample| {
                [
                    s.torque_nm[0],
                    s.torque_nm[1],
                    s.e_m[0],
                    s.e_m[1],
                    s.pose.x_m,
                    s.pose.theta_rad,
                ]
                .map(f64::to_bits)
            };
            assert_eq!(bits(x), bits(y), "{law} differs at t = {}", x.t_s);
        }
    }
}

#[test]
fn reset_brings_a_law_back_to_its_first_step() {
    let sc = circle();
    for law in LawKind::ALL {
        let mut controller = sc.build_law(law).unwrap();
        let mut plant = sc.plant();
        let first_input = {
            let m = plant.measure();
            ControlInput {
                measurement: m,
                target: sc.target.at(m.t_s),
                pose_rate: None,
                noise: None,
                slip_m_s: None,
            }
        };
        let first = controller.step(&first_input);
        for _ in 0..500 {
            let m = plant.measure();
            let out = controller.step(&ControlInput {
                measurement: m,
                target: sc.target.at(m.t_s),
                pose_rate: None,
                noise: None,
                slip_m_s: None,
            });
            plant.step(sc.control_period_s, &out.torque_nm);
        }
        controller.reset();
        let again = controller.step(&first_input);
        assert_eq!(
            first.torque_nm.map(f64::to_bits),
            again.torque_nm.map(f64::to_bits),
            "{law}"
        );
    }
}

/// The target sitting on the axle midpoint (ζ = 0) or beside it (ζ1 = 0), where h is singular.
#[test]
fn torques_stay_finite_where_h_is_singular() {
    let sc = circle();
    for law in LawKind::ALL {
        for target in [
            Vector2::new(0.0, 0.0),
            Vector2::new(0.0, 0.5),
            Vector2::new(1e-14, -0.3),
        ] {
            let mut controller = sc.build_law(law).unwrap();
            for k in 0..3 {
                let input = ControlInput {
                    measurement: Measurement {
                        t_s: k as f64 * sc.control_period_s,
                        wheel_angle_rad: Vector2::zeros(),
                        wheel_speed_rad_s: Vector2::new(1.0, 1.0),
                        yaw_rate_rad_s: 0.0,
                        pose: Pose {
                            x_m: 0.0,
                            y_m: 0.0,
                            theta_rad: 0.0,
                        },
                    },
                    target: TargetState {
                        pos_m: target,
                        vel_m_s: Vector2::new(0.1, 0.0),
                        acc_m_s2: Vector2::zeros(),
                    },
                    pose_rate: None,
                    noise: None,
                    slip_m_s: None,
                };
                let out = controller.step(&input);
                assert!(
                    out.torque_nm.iter().all(|t| t.is_finite()),
                    "{law} at {target:?}: {:?}",
                    out.torque_nm
                );
            }
        }
    }
}

#[test]
fn torque_limit_bounds_every_command() {
    let mut sc = circle();
    sc.duration_s = 3.0;
    sc.actuator = Some(wmr::config::Actuator {
        torque_limit_nm: 5.0,
    });
    for law in LawKind::ALL {
        let run = simulate(&sc, law).unwrap();
        let peak = run
            .samples
            .iter()
            .map(|s| s.torque_nm.amax())
            .fold(0.0, f64::max);
        assert!(peak <= 5.0, "{law}: peak command {peak}");
        assert!(
            peak > 4.9,
            "{law}: the limit was never reached ({peak}), the test shows nothing"
        );
    }
}

#[test]
fn law_names_round_trip() {
    for law in LawKind::ALL {
        assert_eq!(law.name().parse::<LawKind>().unwrap(), law);
    }
    let err = "ch5".parse::<LawKind>().unwrap_err().to_string();
    assert!(err.contains("ch5") && err.contains("ch3-bl"), "{err}");
}

#[test]
fn saved_state_restores_into_a_fresh_law_and_plant() {
    use wmr::state::{set_state_words, state_words};
    let sc = circle();
    for law in LawKind::ALL {
        let build = || sc.build_law(law).unwrap();
        let (mut controller, mut plant) = (build(), sc.plant());
        let step = |c: &mut AnyLaw, p: &mut wmr::model::Plant| {
            let m = p.measure();
            let out = c.step(&ControlInput {
                measurement: m,
                target: sc.target.at(m.t_s),
                pose_rate: None,
                noise: None,
                slip_m_s: None,
            });
            p.step(sc.control_period_s, &out.torque_nm);
            out.torque_nm.map(f64::to_bits)
        };
        for _ in 0..1500 {
            step(&mut controller, &mut plant);
        }
        let (law_words, plant_words) = (state_words(&controller), state_words(&plant));
        let reference: Vec<_> = (0..500)
            .map(|_| step(&mut controller, &mut plant))
            .collect();

        let (mut fresh, mut fresh_plant) = (build(), sc.plant());
        set_state_words(&mut fresh, &law_words).unwrap();
        set_state_words(&mut fresh_plant, &plant_words).unwrap();
        let rerun: Vec<_> = (0..500)
            .map(|_| step(&mut fresh, &mut fresh_plant))
            .collect();
        assert_eq!(reference, rerun, "{law}: restored run differs");

        // A state of the wrong size or with a NaN is refused and changes nothing.
        let before = state_words(&fresh);
        assert!(set_state_words(&mut fresh, &law_words[1..]).is_err());
        let mut poisoned = law_words.clone();
        poisoned[0] = f64::NAN;
        assert!(set_state_words(&mut fresh, &poisoned).is_err());
        assert_eq!(state_words(&fresh), before);
    }
}

#[test]
fn non_finite_inputs_are_named() {
    let mut input = ControlInput::default();
    assert!(input.check_finite().is_ok());
    input.measurement.yaw_rate_rad_s = f64::NAN;
    let err = input.check_finite().unwrap_err().to_string();
    assert!(err.contains("yaw_rate_rad_s"), "{err}");
    input.measurement.yaw_rate_rad_s = 0.0;
    input.target.acc_m_s2[1] = f64::INFINITY;
    assert!(
        input
            .check_finite()
            .unwrap_err()
            .to_string()
            .contains("target_ay_m_s2")
    );
}

#[test]
fn the_backstepping_cross_term_switch_acts_and_keeps_the_loop_stable() {
    let mut sc = circle();
    sc.duration_s = 10.0;
    let mut on = sc.clone();
    on.laws.backstepping.cross_term = true;
    for law in [LawKind::Ch3, LawKind::Ch4] {
        let (a, b) = (simulate(&sc, law).unwrap(), simulate(&on, law).unwrap());
        let first = |r: &wmr::sim::Run| r.samples[0].torque_nm;
        // At t = 0, e = (−0.5, −1) m: −hᵀe is a visible part of τ.
        assert!(
            (first(&a) - first(&b)).norm() > 1e-3,
            "{law}: cross term had no effect"
        );
        let last = b.samples.last().unwrap();
        assert!(
            last.e_m.norm() < 1e-2,
            "{law} with cross term: ‖e(10 s)‖ = {}",
            last.e_m.norm()
        );
    }
}

/// The plant runs 0.2 s on zero torque while the law is not stepped (a hold), then the law
/// resumes: its first torque is no larger than the next ones, for every law (without
/// `resume`, ch2's ζ̇ spans the gap with one period's dt: 72 N·m, then 1.0).
#[test]
fn a_law_resumed_after_a_gap_gives_no_one_period_spike() {
    let sc = circle();
    let (hold_from, gap) = (20_000, 200);
    for law in LawKind::ALL {
        let mut plant = sc.plant();
        let mut c = sc.build_law(law).unwrap();
        let mut after = Vec::new();
        for k in 0..hold_from + gap + 4 {
            let m = plant.measure();
            let torque = if (hold_from..hold_from + gap).contains(&k) {
                Vector2::zeros()
            } else {
                if k == hold_from + gap {
                    c.resume();
                }
                let out = c.step(&ControlInput {
                    measurement: m,
                    target: sc.target.at(m.t_s),
                    pose_rate: None,
                    noise: None,
                    slip_m_s: None,
                });
                if k >= hold_from + gap {
                    after.push(out.torque_nm.amax());
                }
                out.torque_nm
            };
            plant.step(sc.plant_step_s(), &torque);
        }
        let next = after[1..].iter().copied().fold(0.0, f64::max);
        assert!(after[0] <= 1.5 * next, "{law}: {after:?}");
    }
}
