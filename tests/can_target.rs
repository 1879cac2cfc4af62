//! A target streamed by a planner on the bus (`target = "bus"`; the robot node plays the
//! planner, the scenario's target at the DBC's 50 Hz), in process, per profile: the law follows
//! it as it follows the scenario's own target, the planner lost stops the drives within its
//! timeout, the stream back runs them again; no target, no torque. Prints the figures docs/can.md
//! quotes: `cargo test --release --test can_target -- --nocapture`.

use wmr::can::drives::ProfileKind;
use wmr::can::gateway::{ConfigError, GatewayConfig, GatewayState, Loaded};
use wmr::can::profile::DriveProfile;
use wmr::laws::LawKind;
use wmr::sim::Figures;

mod common;
use common::bus::{Bus, config_path, repo, robot_with_faults};

/// The shipped config of `profile` on the circle, shortened to `duration_s` (the steady
/// window its last third), with its target streamed (`stream`) or the scenario's.
fn config(profile: ProfileKind, stream: bool, duration_s: f64) -> Loaded {
    config_with(profile, stream, duration_s, "").unwrap()
}

/// As [`config`], with `more` appended to the scenario (TOML tables).
fn config_with(
    profile: ProfileKind,
    stream: bool,
    duration_s: f64,
    more: &str,
) -> Result<Loaded, ConfigError> {
    let dir = common::bus::scratch(&format!("target-{}-{stream}", profile.name()));
    let scenario = dir.join("scenario.toml");
    std::fs::write(
        &scenario,
        format!(
            "base = {:?}\nduration_s = {duration_s}\n\n[metrics]\nsteady_from_s = {}\n\
             steady_to_s = {duration_s}\ninitial_to_s = 2.0\n{more}",
            repo("scenarios/circle.toml"),
            duration_s * 2.0 / 3.0
        ),
    )
    .unwrap();
    let path = repo(config_path(profile).to_str().unwrap());
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("../scenarios/circle.toml", scenario.to_str().unwrap());
    let text = if stream {
        format!("target = \"bus\"\n{text}")
    } else {
        text
    };
    let l = GatewayConfig::from_toml(&text, &path);
    std::fs::remove_dir_all(dir).unwrap();
    l
}

/// A run with the robot node as the planner (with `faults`), until the plant ran the
/// scenario's steps or `cycles` bus periods passed.
fn bus_with_planner(l: &Loaded, faults: &[&str]) -> Bus {
    let mut bus = Bus::new(l, l.scenario.steps() + 10);
    bus.robot = robot_with_faults(l, faults);
    bus.robot.stream_target(l.scenario.target.clone()).unwrap();
    bus
}

fn run(bus: &mut Bus, l: &Loaded) {
    let mut cycles = 0;
    while bus.robot.cycles() < l.scenario.steps() as u64 {
        bus.cycle();
        cycles += 1;
        assert!(cycles < l.scenario.steps() + 5000, "the drives never armed");
    }
}

/// The largest distance from the target the law was given to the scenario's [m] from 1 s on,
/// at the step's instant on the gateway's control clock `shift` periods later.
fn carried_error_m(bus: &Bus, l: &Loaded, shift: f64) -> f64 {
    let t = &l.scenario.target;
    let dt = l.scenario.control_period_s;
    bus.gateway
        .records()
        .iter()
        .filter(|r| r.t_s >= 1.0)
        .map(|r| (r.target_m - t.at(r.t_s + shift * dt).pos_m).norm())
        .fold(0.0, f64::max)
}

fn figures(bus: &Bus, l: &Loaded) -> Figures {
    bus.gateway.figures(LawKind::Ch4, &l.scenario.metrics)
}

#[test]
fn a_streamed_target_is_followed_as_the_scenario_s_in_every_profile() {
    for &profile in ProfileKind::ALL {
        let own = config(profile, false, 20.0);
        let mut a = Bus::new(&own, own.scenario.steps() + 10);
        run(&mut a, &own);
        let streamed = config(profile, true, 20.0);
        let mut b = bus_with_planner(&streamed, &[]);
        run(&mut b, &streamed);
        let (fa, fb) = (figures(&a, &own), figures(&b, &streamed));
        // The planner streams the world's time (the robot's); the gateway's step clock starts
        // at its first law step, some periods after the plant's start while the drives arm,
        // and a cycle runs when its feedback arrives (with CiA 402, after the SYNC at
        // mid-period): the law sees the scenario's own target that much late (ODrive 1 period,
        // CiA 402 1.5), the planner's not.
        let (shift, carried) = (-20..=20)
            .map(|k| f64::from(k) / 2.0)
            .map(|shift| (shift, carried_error_m(&b, &streamed, shift)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        let counts = b.gateway.target_counts().unwrap();
        eprintln!(
            "{}: scenario's target max‖e‖ {:.4e} rms {:.4e} peak τ {:.3}; streamed max‖e‖ \
             {:.4e} rms {:.4e} peak τ {:.3}; the carried target off the scenario's by at most \
             {carried:.3e} m {shift} periods later; {} samples, {} steps / {}",
            profile.name(),
            fa.ss_max_norm_e_m,
            fa.ss_rms_e_m,
            fa.peak_tau_nm(),
            fb.ss_max_norm_e_m,
            fb.ss_rms_e_m,
            fb.peak_tau_nm(),
            counts.samples,
            b.gateway.steps_run,
            a.gateway.steps_run,
        );
        common::table::head(
            "stream",
            &[
                "profile",
                "steady max‖e‖: planner's / scenario's target",
                "steady rms e",
                "peak τ",
                "carried target off the curve by",
                "the scenario's target seen late by",
            ],
        );
        common::table::row(
            "stream",
            &[
                format!("`{}`", profile.name()),
                format!("{:.3e} / {:.3e} m", fb.ss_max_norm_e_m, fa.ss_max_norm_e_m),
                format!("{:.3e} / {:.3e} m", fb.ss_rms_e_m, fa.ss_rms_e_m),
                format!("{:.3} / {:.3} N·m", fb.peak_tau_nm(), fa.peak_tau_nm()),
                format!("{carried:.1e} m"),
                format!("{shift} periods"),
            ],
        );
        // One sample per 20 ms of the run; every step the law ran had a target.
        let samples = streamed.scenario.steps() as u64 / 20;
        assert!(counts.samples + 50 >= samples, "{counts:?}");
        assert_eq!(counts.unpaired + counts.older, 0, "{counts:?}");
        assert!(b.gateway.steps_run + 3 >= a.gateway.steps_run);
        // What the frames carry: x, y to 0.1 mm, velocity to 1 mm/s (0.5 mm/s of rounding over
        // 20 ms is 10 µm), acceleration to 1 mm/s²; carried at constant acceleration (the
        // circle's jerk 0.024 m/s³ over 20 ms: 3e-8 m).
        assert!(carried < 1e-4, "{carried:e}");
        // The true error is at most the error to the carried target plus `carried`.
        assert!(fb.ss_max_norm_e_m + carried < 1.5 * fa.ss_max_norm_e_m);
        let rel = |x: f64, y: f64| (x - y).abs() / y;
        assert!(rel(fb.ss_rms_e_m, fa.ss_rms_e_m) < 0.05);
        assert!(rel(fb.peak_tau_nm(), fa.peak_tau_nm()) < 0.05);
    }
}

/// The planner silent from 5 s for 300 ms: the drives stop within the target's timeout (100 ms
/// after the last pair) and run again once the stream is back, the law restarted (the stop
/// lasted more than `restart_after_stop_ms`).
#[test]
fn the_planner_lost_stops_the_drives_within_its_timeout_and_its_return_runs_them() {
    for &profile in ProfileKind::ALL {
        let l = config(profile, true, 8.0);
        let plan = l.plan.clone();
        let mut bus = bus_with_planner(&l, &["no-target@5000+300"]);
        let (mut lost_at, mut back_at, mut law_during) = (None, None, 0);
        for k in 0..7000u64 {
            let frames = bus.cycle();
            let law = bus.gateway.drives.run_torques(&plan, &frames).is_some();
            if lost_at.is_some() && back_at.is_none() {
                law_during += u64::from(law);
            }
            if bus.gateway.state() == GatewayState::NoTarget && k >= 4000 {
                lost_at.get_or_insert(k);
            }
            if lost_at.is_some() && back_at.is_none() && bus.gateway.state() == GatewayState::Run {
                back_at = Some(k);
                law_during -= u64::from(law); // the torque of the cycle that ran again
            }
        }
        let c = bus.gateway.stop_counts();
        eprintln!(
            "{}: the last pair at cycle 4980, state NoTarget at {lost_at:?}, running again at \
             {back_at:?} (pairs again from 5300); {c:?}",
            profile.name()
        );
        // The sense of cycle k goes out at its start: the last pair at 4980 (every 20 ms).
        let lost = lost_at.expect("the gateway never said the target was lost");
        assert!((5080..=5082).contains(&lost), "{lost}");
        assert_eq!(law_during, 0);
        let back = back_at.expect("the drives never ran again");
        assert!((5300..5300 + 300).contains(&back), "{back}");
        assert_eq!(c.target_timeouts, 1, "{c:?}");
        assert!(c.law_restarts >= 1, "{c:?}");
        assert!(bus.gateway.state() == GatewayState::Run);
    }
}

/// No planner on the bus: the drives arm and wait, no law torque, the status says why.
#[test]
fn without_a_target_the_drives_wait_at_zero_torque() {
    let l = config(ProfileKind::Wmr, true, 2.0);
    let plan = l.plan.clone();
    let mut bus = Bus::new(&l, 100);
    let mut law = 0;
    for _ in 0..1000 {
        let frames = bus.cycle();
        law += u64::from(bus.gateway.drives.run_torques(&plan, &frames).is_some());
    }
    assert_eq!((law, bus.gateway.steps_run), (0, 0));
    assert_eq!(bus.gateway.state(), GatewayState::NoTarget);
    assert!(
        bus.gateway.zero_frames >= 999,
        "{}",
        bus.gateway.zero_frames
    );
    assert_eq!(bus.gateway.target_counts().unwrap().samples, 0);
}

/// A planner asking more of the wheels than the scenario's `[wheel_limits]` allow: the gateway
/// cannot re-time a stream, it counts the steps beyond and the time factor they would have
/// needed; the scenario's own circle, beyond them too, is refused only where it is followed. The
/// circle's settled demand in closed form (exact tracking: M on the circle of radius
/// √(R² − C²) at the target's rate υ, v = υ√(R² − C²), ω = υ, no acceleration): the outer wheel
/// at (v + b ω) / r.
#[test]
fn a_stream_beyond_the_wheel_limits_is_counted_and_measured() {
    let l = config(ProfileKind::Wmr, true, 6.0);
    let wmr::model::Trajectory::DriftCircle(c) = l.scenario.target else {
        panic!("the circle scenario's target is a drift circle");
    };
    let g = l.scenario.tracking_geometry();
    let v = c.rate_rad_s * (c.radius_m.powi(2) - g.distance_m.powi(2)).sqrt();
    let settled_rad_s = (v + g.half_track_m * c.rate_rad_s.abs()) / g.wheel_radius_m;
    // The limits in the scenario, as an integrator declares them: with the planner's target
    // the scenario's own circle (beyond them) is unused, and the config loads.
    let with_limits = |speed_factor: f64, stream: bool| {
        let limits = format!(
            "\n[wheel_limits]\nmax_speed_rad_s = {}\nmax_accel_rad_s2 = 1e6\n",
            speed_factor * settled_rad_s
        );
        config_with(ProfileKind::Wmr, stream, 6.0, &limits)
    };
    let refused = with_limits(0.8, false).expect_err("the scenario's circle is beyond the limits");
    assert!(refused.to_string().contains("wheel_limits"), "{refused}");
    let run_with = |speed_factor: f64| {
        let l = with_limits(speed_factor, true).unwrap();
        let mut bus = bus_with_planner(&l, &[]);
        run(&mut bus, &l);
        (bus.gateway.stream_demand().unwrap(), bus.gateway.steps_run)
    };
    let (tight, steps) = run_with(0.8);
    let (loose, _) = run_with(1.25);
    eprintln!(
        "settled outer wheel {settled_rad_s:.4} rad/s; limit ×0.8: {} of {steps} steps beyond, \
         largest factor {:.5}; limit ×1.25: {} beyond, largest factor {:.5}",
        tight.beyond_limits, tight.max_time_factor, loose.beyond_limits, loose.max_time_factor
    );
    common::table::head(
        "demand",
        &[
            "wheel-speed limit",
            "steps beyond it",
            "largest time factor asked",
        ],
    );
    for (factor, d) in [(0.8, &tight), (1.25, &loose)] {
        common::table::row(
            "demand",
            &[
                format!(
                    "{factor} × the settled outer wheel ({:.3} rad/s)",
                    factor * settled_rad_s
                ),
                format!("{} of {steps}", d.beyond_limits),
                format!("{:.3}", d.max_time_factor),
            ],
        );
    }
    // Settled on the circle the demand is 1/0.8 = 1.25 times the limit at every step.
    assert!(
        tight.beyond_limits as f64 >= 0.9 * steps as f64,
        "{tight:?}"
    );
    assert!((tight.max_time_factor - 1.25).abs() < 0.05, "{tight:?}");
    assert_eq!(loose.beyond_limits, 0, "{loose:?}");
    assert_eq!(loose.max_time_factor, 1.0, "{loose:?}");
}
