//! The model checked against itself and against the literature: h and h⁻¹ against finite
//! differences, ζ̇ (2.7) and ζ̈ (2.8) along a simulated trajectory with slip, and the
//! zero-slip reduction to the Fierro–Lewis wheel model.

use nalgebra::{Matrix2, Vector2, Vector3};
use wmr::model::{
    Disturbance, Dynamics, Plant, PlantState, Pose, RobotParams, Slip, SlipProfile, Trajectory,
    body_twist, chi, h_inverse, h_matrix, pose_rate, psi1, psi2, velocity_terms, zeta, zeta_rate,
};

const P: RobotParams = RobotParams::REFERENCE;

fn slip_profile() -> SlipProfile {
    SlipProfile {
        right_m_s: 0.4,
        left_m_s: 0.2,
        lateral_m_s: 0.1,
        rise_time_s: 1.0,
        patch: None,
    }
}

/// ζ after moving the robot for `eps` seconds at wheel speeds `v` with no slip, target fixed.
fn zeta_after(pose: &Pose, target: &Vector2<f64>, v: &Vector2<f64>, eps: f64) -> Vector2<f64> {
    let twist = body_twist(&P, v, &Vector3::zeros());
    let rate = pose_rate(pose.theta_rad, &twist);
    let moved = Pose {
        x_m: pose.x_m + rate[0] * eps,
        y_m: pose.y_m + rate[1] * eps,
        theta_rad: pose.theta_rad + rate[2] * eps,
    };
    zeta(&moved, target)
}

#[test]
fn h_is_the_jacobian_of_zeta_rate_with_respect_to_wheel_speeds() {
    let target = Vector2::new(0.7, -0.4);
    for (i, pose) in [
        Pose {
            x_m: 0.0,
            y_m: 0.0,
            theta_rad: 0.3,
        },
        Pose {
            x_m: -1.0,
            y_m: 2.0,
            theta_rad: -2.1,
        },
        Pose {
            x_m: 0.2,
            y_m: -0.9,
            theta_rad: 1.2,
        },
    ]
    .iter()
    .enumerate()
    {
        let z = zeta(pose, &target);
        let h = h_matrix(&P, &z);
        let eps = 1e-6;
        for j in 0..2 {
            let mut v = Vector2::zeros();
            v[j] = 1.0;
            // Central difference in time of ζ for unit wheel speed j: column j of h.
            let col = (zeta_after(pose, &target, &v, eps) - zeta_after(pose, &target, &v, -eps))
                / (2.0 * eps);
            let err = (col - h.column(j)).norm();
            assert!(
                err < 1e-8,
                "pose {i}, column {j}: h = {:?}, fd = {col:?}",
                h.column(j)
            );
        }
    }
}

#[test]
fn h_inverse_inverts_h_and_is_guarded_near_the_singularity() {
    for z in [
        Vector2::new(1.0, 0.0),
        Vector2::new(0.5, -1.0),
        Vector2::new(-0.3, 0.7),
        Vector2::new(2.0, 3.0),
    ] {
        let prod = h_inverse(&P, &z, 1e-3) * h_matrix(&P, &z);
        assert!(
            (prod - Matrix2::identity()).norm() < 1e-12,
            "h⁻¹h at {z:?} = {prod}"
        );
        let numeric = h_matrix(&P, &z).try_inverse().unwrap();
        assert!((numeric - h_inverse(&P, &z, 1e-3)).norm() < 1e-9 * numeric.norm());
    }
    // det h = −r²ζ1/(2b) (2.7)
    let z = Vector2::new(0.8, -0.2);
    let det = h_matrix(&P, &z).determinant();
    assert!((det + P.wheel_radius_m.powi(2) * z[0] / (2.0 * P.half_track_m)).abs() < 1e-15);
    // At and near ζ1 = 0 the guarded inverse stays bounded by its value at |ζ1| = ζ1_min, and
    // it is continuous: no jump as ζ1 crosses 0 or ±ζ1_min.
    let bound = h_inverse(&P, &Vector2::new(0.1, 0.5), 0.1).norm();
    let at = |z1: f64| h_inverse(&P, &Vector2::new(z1, 0.5), 0.1);
    for z1 in [0.0, 0.1, -0.1] {
        assert!(
            (at(z1 + 1e-9) - at(z1 - 1e-9)).norm() < 1e-4,
            "jump at ζ1 = {z1}"
        );
    }
    for z1 in [0.0, 1e-12, -1e-12, 0.05, -0.05] {
        let inv = h_inverse(&P, &Vector2::new(z1, 0.5), 0.1);
        assert!(inv.iter().all(|x| x.is_finite()));
        assert!(
            inv.norm() <= bound * (1.0 + 1e-12),
            "ζ1 = {z1}: ‖h⁻¹‖ = {}",
            inv.norm()
        );
    }
}

const TORQUE_NM: Vector2<f64> = Vector2::new(0.3, -0.2);

/// The plant under slip and a constant torque, sampled every `dt` with its slip and target.
fn trajectory(dt: f64, steps: usize) -> Vec<(f64, PlantState, Slip)> {
    let initial = PlantState {
        pose: Pose {
            x_m: -4.0,
            y_m: 0.0,
            theta_rad: std::f64::consts::FRAC_PI_2,
        },
        wheel_angle_rad: [0.0, 0.0],
        wheel_speed_rad_s: [3.0, 5.0],
    };
    let slip = slip_profile();
    let mut plant = Plant::new(P, slip, Disturbance::NONE, None, None, initial).unwrap();
    let mut out = Vec::new();
    for _ in 0..steps {
        let t = plant.t_s();
        out.push((t, plant.state(), slip.at(t)));
        // A constant torque: under a held (ZOH) varying one, v̇ jumps at each sample.
        plant.step(dt, &TORQUE_NM);
    }
    out
}

#[test]
fn zeta_rate_matches_the_simulated_trajectory_with_slip() {
    let dt = 1e-4;
    let traj = trajectory(dt, 20_000);
    let target = Trajectory::CIRCLE;
    let zeta_at = |i: usize| zeta(&traj[i].1.pose, &target.at(traj[i].0).pos_m);
    let (mut worst, mut worst_without_chi): (f64, f64) = (0.0, 0.0);
    for i in (1..traj.len() - 1).step_by(97) {
        let (t, s, slip) = &traj[i];
        let fd = (zeta_at(i + 1) - zeta_at(i - 1)) / (2.0 * dt);
        let z = zeta_at(i);
        let v = Vector2::from(s.wheel_speed_rad_s);
        let model = zeta_rate(
            &P,
            &s.pose,
            &z,
            &v,
            &target.at(*t).vel_m_s,
            &slip.velocity_m_s,
        );
        worst = worst.max((fd - model).norm());
        worst_without_chi =
            worst_without_chi.max((fd - model + chi(&P, &z, &slip.velocity_m_s)).norm());
    }
    // χ is the slip part: the no-slip formula hv + Rᵀṗ_D misses it by far.
    assert!(
        worst_without_chi > 0.1,
        "no-slip formula off by only {worst_without_chi}"
    );
    assert!(
        worst < 1e-6,
        "max |ζ̇_fd − (hv + Rᵀṗ_D + χ)| = {worst:e} m/s"
    );
}

#[test]
fn zeta_second_derivative_is_h_vdot_plus_psi1_plus_psi2() {
    let dt = 1e-4;
    let traj = trajectory(dt, 20_000);
    let target = Trajectory::CIRCLE;
    let dynamics = Dynamics::new(P);
    let rate_at = |i: usize| {
        let (t, s, slip) = &traj[i];
        let z = zeta(&s.pose, &target.at(*t).pos_m);
        zeta_rate(
            &P,
            &s.pose,
            &z,
            &Vector2::from(s.wheel_speed_rad_s),
            &target.at(*t).vel_m_s,
            &slip.velocity_m_s,
        )
    };
    let mut worst: f64 = 0.0;
    // From the second sample on: the slip acceleration jumps at t = 0 (slip starts then).
    for i in (2..traj.len() - 1).step_by(101) {
        let (t, s, slip) = &traj[i];
        let tgt = target.at(*t);
        let z = zeta(&s.pose, &tgt.pos_m);
        let zd = rate_at(i);
        let v = Vector2::from(s.wheel_speed_rad_s);
        let vdot = dynamics.wheel_acceleration(&v, slip, &TORQUE_NM, &Vector2::zeros());
        let model = h_matrix(&P, &z) * vdot
            + psi1(&P, s.pose.theta_rad, &zd, &v, &tgt.vel_m_s, &tgt.acc_m_s2)
            + psi2(
                &P,
                s.pose.theta_rad,
                &z,
                &zd,
                &tgt.vel_m_s,
                &slip.velocity_m_s,
                &slip.acceleration_m_s2,
            );
        let fd = (rate_at(i + 1) - rate_at(i - 1)) / (2.0 * dt);
        worst = worst.max((fd - model).norm() / (1.0 + model.norm()));
    }
    assert!(
        worst < 1e-6,
        "max relative |ζ̈_fd − (hv̇ + Ψ1 + Ψ2)| = {worst:e}"
    );
}

#[test]
fn zero_slip_reduces_to_the_fierro_lewis_wheel_model() {
    for p in [
        P,
        RobotParams {
            com_offset_m: 0.0,
            ..P
        },
        P.scaled(1.7, 0.4),
    ] {
        let (m, r, b, a, iw) = (
            p.mass_kg,
            p.wheel_radius_m,
            p.half_track_m,
            p.com_offset_m,
            p.wheel_inertia_kg_m2,
        );
        let i = p.inertia_about_axle_kg_m2();
        let k = r * r / (4.0 * b * b);
        // M̄ of Fierro & Lewis (1998) with m_c d ↔ m a.
        let m_bar = Matrix2::new(
            k * (m * b * b + i) + iw,
            k * (m * b * b - i),
            k * (m * b * b - i),
            k * (m * b * b + i) + iw,
        );
        assert!((p.mass_matrix() - m_bar).norm() < 1e-14, "M ≠ M̄ for {p:?}");
        for v in [
            Vector2::new(3.0, 5.0),
            Vector2::new(-2.0, 7.5),
            Vector2::new(0.0, 0.0),
        ] {
            let theta_dot = r * (v[0] - v[1]) / (2.0 * b);
            let v_bar = Matrix2::new(0.0, 1.0, -1.0, 0.0) * (r * r / (2.0 * b) * m * a * theta_dot);
            let n = velocity_terms(&p, &v, &Slip::default());
            assert!((n - v_bar * v).norm() < 1e-13, "N ≠ V̄v at {v:?}");
            // B is skew (Property 2): the velocity terms do no work.
            assert!(v.dot(&n).abs() < 1e-12);
        }
        let dynamics = Dynamics::new(p);
        assert_eq!(dynamics.slip_load(&Slip::default()), Vector2::zeros());
    }
}

#[test]
fn unforced_robot_without_slip_keeps_its_kinetic_energy() {
    let initial = PlantState {
        pose: Pose::default(),
        wheel_angle_rad: [0.0, 0.0],
        wheel_speed_rad_s: [4.0, -1.0],
    };
    let no_slip = SlipProfile {
        right_m_s: 0.0,
        left_m_s: 0.0,
        lateral_m_s: 0.0,
        rise_time_s: 1.0,
        patch: None,
    };
    let mut plant = Plant::new(P, no_slip, Disturbance::NONE, None, None, initial).unwrap();
    let m = P.mass_matrix();
    let energy = |s: &PlantState| {
        let v = Vector2::from(s.wheel_speed_rad_s);
        0.5 * v.dot(&(m * v))
    };
    let e0 = energy(&plant.state());
    for _ in 0..10_000 {
        plant.step(1e-3, &Vector2::zeros());
    }
    let e1 = energy(&plant.state());
    assert!(((e1 - e0) / e0).abs() < 1e-9, "energy {e0} → {e1}");
    // And it did move: the robot spins and drifts.
    assert!(plant.state().pose.theta_rad.abs() > 1.0);
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let m = P.mass_matrix();
    assert_eq!(m, m.transpose());
    let eig = m.symmetric_eigenvalues();
    assert!(eig.iter().all(|&l| l > 0.0), "eigenvalues {eig}");
}

#[test]
fn slip_profile_derivative_matches_finite_differences_on_a_wet_patch() {
    let mut profile = slip_profile();
    profile.patch = Some(wmr::model::SlipPatch {
        start_s: 2.0,
        end_s: 4.0,
        ramp_s: 0.5,
        gain: 2.0,
    });
    let eps = 1e-6;
    for k in 1..120 {
        let t = k as f64 * 0.05 + 0.0123;
        let fd =
            (profile.at(t + eps).velocity_m_s - profile.at(t - eps).velocity_m_s) / (2.0 * eps);
        assert!(
            (fd - profile.at(t).acceleration_m_s2).norm() < 1e-6,
            "t = {t}"
        );
    }
    // Twice the slip on the patch, back to normal after.
    let on = profile.at(3.0).velocity_m_s;
    let off = slip_profile().at(3.0).velocity_m_s;
    assert!((on - off * 2.0).norm() < 1e-12);
    assert!((profile.at(5.0).velocity_m_s - slip_profile().at(5.0).velocity_m_s).norm() < 1e-12);
}

#[test]
fn slip_profile_takes_its_right_hand_limit_at_t_zero() {
    let p = slip_profile();
    let at0 = p.at(0.0);
    let amp = Vector3::new(p.right_m_s, p.left_m_s, p.lateral_m_s);
    assert_eq!(at0.velocity_m_s, Vector3::zeros());
    // d/dt amp (1 − e^(−t/τ)) at 0⁺ = amp/τ, the rate over the plant's first step [0, h].
    assert!((at0.acceleration_m_s2 - amp / p.rise_time_s).norm() < 1e-15);
    let before = p.at(-1e-9);
    assert_eq!(before.acceleration_m_s2, Vector3::zeros());
}
