//! The commander's e-stop and heartbeat, in process (the robot node is the commander): per
//! profile, from the e-stop frame to the plant's standstill, then the release. Prints the
//! tables of docs/can.md's "Stopping" (`scripts/docs` regenerates them from this output):
//! `cargo test --release --test can_stop -- --nocapture`.

use wmr::can::Frame;
use wmr::can::drives::ProfileKind;
use wmr::can::gateway::{Fault, GatewayState, Loaded, StopCounts, TxFrames};
use wmr::can::profile::DriveProfile;

mod common;
use common::bus::{Bus, loaded, robot_with_faults};

/// The e-stop frame goes out at this cycle (ms), and is held this many cycles.
const ESTOP_AT: u64 = 3000;
const ESTOP_FOR: u64 = 2000;
/// Standstill: both wheels below this speed [rad/s].
const STANDSTILL_RAD_S: f64 = 0.05;

#[derive(Debug, Default)]
struct Stop {
    /// Periods from the e-stop frame until the gateway's state said so.
    state_after: Option<u64>,
    /// Law torques sent from the e-stop frame on, while it held.
    law_torques_during: u64,
    /// Periods from the e-stop frame until the drives applied no torque (for a braking drive:
    /// until its braking ended) — None if they kept applying some.
    torque_off_after: Option<u64>,
    /// Periods until both wheels were below `STANDSTILL_RAD_S`, and M's path until then [m].
    standstill_after: Option<u64>,
    distance_m: f64,
    /// The wheels' speed at the e-stop and at its end [rad/s].
    speed_at_estop: f64,
    speed_at_end: f64,
    /// Periods from the release until the law ran again.
    running_after_release: Option<u64>,
    law_restarts: u32,
    /// The gateway's stop counters at the end.
    counts: StopCounts,
}

fn max_speed(bus: &Bus) -> f64 {
    let w = bus.robot.truth().wheel_speed_rad_s;
    w[0].abs().max(w[1].abs())
}

/// The shipped config of `profile` with `fault` (`estop` or `no-commander`) from
/// `ESTOP_AT` for `ESTOP_FOR` cycles.
fn run(l: &Loaded, fault: &str) -> Stop {
    let plan = l.plan.clone();
    let mut bus = Bus::new(l, 10);
    bus.robot = robot_with_faults(l, &[&format!("{fault}@{ESTOP_AT}+{ESTOP_FOR}")]);
    let mut s = Stop::default();
    let law = |bus: &Bus, frames: &[Frame]| bus.gateway.drives.run_torques(&plan, frames).is_some();
    for _ in 0..ESTOP_AT {
        bus.cycle();
    }
    assert_eq!(
        bus.gateway.state(),
        GatewayState::Run,
        "running before the e-stop"
    );
    s.speed_at_estop = max_speed(&bus);
    let mut last = bus.robot.plant_state().pose;
    let want = if fault == "estop" {
        GatewayState::EStop
    } else {
        GatewayState::NoCommander
    };
    for k in 0..ESTOP_FOR {
        let frames = bus.cycle();
        if bus.gateway.state() == want {
            s.state_after.get_or_insert(k);
        }
        s.law_torques_during += u64::from(law(&bus, &frames));
        let applied = bus.robot.applied();
        if applied == [0.0, 0.0] {
            s.torque_off_after.get_or_insert(k);
        } else {
            s.torque_off_after = None;
        }
        let p = bus.robot.plant_state().pose;
        if s.standstill_after.is_none() {
            s.distance_m += (p.x_m - last.x_m).hypot(p.y_m - last.y_m);
            if max_speed(&bus) < STANDSTILL_RAD_S {
                s.standstill_after = Some(k);
            }
        }
        last = p;
    }
    s.speed_at_end = max_speed(&bus);
    let restarts = bus.gateway.stop_counts().law_restarts;
    for k in 0..3000 {
        let frames = bus.cycle();
        if law(&bus, &frames) && bus.gateway.state() == GatewayState::Run {
            s.running_after_release.get_or_insert(k);
        }
    }
    s.law_restarts = bus.gateway.stop_counts().law_restarts - restarts;
    s.counts = bus.gateway.stop_counts();
    s
}

fn print(name: &str, s: &Stop) {
    let ms = |k: Option<u64>| k.map_or("never".to_string(), |k| format!("{k} ms"));
    eprintln!(
        "{name:<26} state after {}, torque off after {}, standstill after {}, distance {:.3} m, \
         wheel speed {:.2} -> {:.2} rad/s; running again {} after the release (law restarts {}); \
         {:?}",
        ms(s.state_after),
        ms(s.torque_off_after),
        ms(s.standstill_after),
        s.distance_m,
        s.speed_at_estop,
        s.speed_at_end,
        ms(s.running_after_release),
        s.law_restarts,
        s.counts,
    );
}

/// The docs' table `table` (docs/can.md, "Stopping"): a row for the stop of `name` (the
/// profile's cell).
fn table_row(table: &str, name: &str, s: &Stop) {
    common::table::head(
        table,
        &[
            "profile",
            "stopped state after",
            "torque off after",
            "standstill after",
            "path of M until then",
            "wheel speed: at the stop → its end",
            "law running after the release",
        ],
    );
    let ms = |k: Option<u64>| k.map_or("never".to_string(), |k| format!("{k} ms"));
    let standstill = match s.standstill_after {
        Some(k) => format!("**{k} ms**"),
        None => format!("never in {} s (coasts)", ESTOP_FOR / 1000),
    };
    common::table::row(
        table,
        &[
            name.to_string(),
            ms(s.state_after),
            ms(s.torque_off_after),
            standstill,
            format!("{:.3} m", s.distance_m),
            format!("{:.2} → {:.2} rad/s", s.speed_at_estop, s.speed_at_end),
            ms(s.running_after_release),
        ],
    );
}

/// What every profile guarantees: the e-stop state and no law torque from the period of the
/// e-stop frame on (heartbeat lost: within its timeout, 60 ms, and a period), the drives
/// released and the law running (from its initial state) again after the release.
fn check_common(name: &str, s: &Stop, within: u64) {
    assert!(s.state_after.is_some_and(|k| k <= within), "{name}: {s:?}");
    assert!(
        s.law_torques_during <= within,
        "{name}: law torques during the e-stop: {s:?}"
    );
    assert!(
        s.running_after_release.is_some_and(|k| k < 1500),
        "{name}: released: {s:?}"
    );
    assert!(s.law_restarts >= 1, "{name}: the law restarted: {s:?}");
}

#[test]
fn an_estop_stops_every_profile_and_the_release_reenables_it() {
    for &profile in ProfileKind::ALL {
        let l = loaded(profile);
        let s = run(&l, "estop");
        print(&format!("{} e-stop", profile.name()), &s);
        let name = match profile {
            ProfileKind::Cia402 => "`cia402` (0x605A = 6)".to_string(),
            _ => format!("`{}`", profile.name()),
        };
        table_row("estop", &name, &s);
        check_common(profile.name(), &s, 0);
        match profile {
            // Zero torque (wmr's zero mode, ODrive's Estop disarming the motor): the robot
            // coasts (the plant has no friction; the disturbance torque acts on).
            ProfileKind::Wmr | ProfileKind::Odrive => {
                assert!(s.torque_off_after.is_some_and(|k| k <= 1), "{s:?}")
            }
            // The drive's quick stop ramp brakes the robot to standstill and holds it (option
            // code 6: quick stop active).
            ProfileKind::Cia402 => {
                assert!(s.standstill_after.is_some_and(|k| k < 1000), "{s:?}");
                assert!(s.speed_at_end < STANDSTILL_RAD_S, "{s:?}");
            }
        }
    }
    // CiA 402 with option code 2: the ramp, then switch on disabled (no torque), and the
    // release walks the drive up again.
    let mut l = loaded(ProfileKind::Cia402);
    l.config.wheels.right.quick_stop_option_code = Some(2);
    l.config.wheels.left.quick_stop_option_code = Some(2);
    let s = run(&l, "estop");
    print("cia402 e-stop, 0x605A = 2", &s);
    table_row("estop", "`cia402` (0x605A = 2)", &s);
    check_common("cia402, 2", &s, 0);
    assert!(s.standstill_after.is_some_and(|k| k < 1000), "{s:?}");
    // Each drive switches off at its own standstill: then for good (no torque).
    assert!(s.torque_off_after.is_some(), "{s:?}");
}

#[test]
fn a_lost_commander_heartbeat_stops_the_drives_within_its_timeout() {
    for &profile in ProfileKind::ALL {
        let s = run(&loaded(profile), "no-commander");
        print(&format!("{} heartbeat lost", profile.name()), &s);
        table_row("heartbeat", &format!("`{}`", profile.name()), &s);
        // The last heartbeat came up to a cycle (20 ms) before the silence; 60 ms timeout.
        check_common(profile.name(), &s, 61);
    }
}

/// A drive that does not take the configured quick stop option code is a start-up error
/// naming 0x605A (the emulated drive supports 2 and 6, not 5).
#[test]
fn a_quick_stop_option_code_the_drive_refuses_is_a_named_startup_problem() {
    let mut l = loaded(ProfileKind::Cia402);
    l.config.wheels.right.quick_stop_option_code = Some(5);
    let mut bus = Bus::new(&l, 10);
    for _ in 0..300 {
        bus.cycle();
    }
    let problems = bus.gateway.drives.problems();
    assert!(
        problems
            .iter()
            .any(|p| p.contains("0x605A") && p.starts_with("right")),
        "{problems:?}"
    );
    assert_ne!(bus.gateway.state(), GatewayState::Run);
}

/// ODrive's Set_Limits goes out before arming with the configured limits: the velocity
/// limit, and the torque limit over the torque constant as the current limit.
#[test]
fn odrive_set_limits_carries_the_configured_limits() {
    let mut l = loaded(ProfileKind::Odrive);
    for w in [&mut l.config.wheels.right, &mut l.config.wheels.left] {
        w.velocity_limit_rev_s = Some(40.0);
        w.torque_limit_nm = Some(5.0);
    }
    let kt = l.config.wheels.right.torque_constant_nm_per_a.unwrap();
    let mut bus = Bus::new(&l, 10);
    for _ in 0..500 {
        bus.cycle();
    }
    assert_eq!(bus.gateway.state(), GatewayState::Run);
    let node = u16::from(l.config.wheels.right.node_id);
    let limits: Vec<(f32, f32)> = bus
        .sent
        .iter()
        .filter(|(_, f)| f.id == wmr::can::CanId::Standard(node << 5 | 0x00F))
        .map(|(_, f)| {
            let b = f.bytes();
            (
                f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                f32::from_le_bytes([b[4], b[5], b[6], b[7]]),
            )
        })
        .collect();
    assert!(!limits.is_empty(), "Set_Limits sent");
    for (v, c) in limits {
        assert_eq!(v, 40.0);
        assert!((f64::from(c) - 5.0 / kt).abs() < 1e-3, "{c}");
    }
    // Half a limit is refused with the field named.
    let mut l = loaded(ProfileKind::Odrive);
    l.config.wheels.left.velocity_limit_rev_s = Some(40.0);
    let e = l.core(10, 1).err().expect("refused").to_string();
    assert!(e.contains("wheels.left.torque_limit_nm"), "{e}");
}

/// The restart rule (src/can/gateway/stops.rs) through the gateway, on the `wmr` profile: a
/// short stale hold (10 periods) and a controller's error pause keep what the law learned, a
/// long hold (150 periods) restarts it, and an e-stop of 5 periods restarts it however short; the counters the gateway's report
/// carries say so. Without `require_commander`, a silent bus is a stale hold only (not also the
/// commander's timeout, an e-stop).
#[test]
fn a_short_hold_keeps_the_law_a_long_one_and_an_estop_restart_it() {
    let mut l = loaded(ProfileKind::Wmr);
    l.config.require_commander = false;
    let mut bus = Bus::new(&l, 10);
    bus.robot = robot_with_faults(&l, &["estop@6000+5"]);
    let weights = |bus: &Bus| {
        bus.gateway
            .controller()
            .adaptation()
            .weight_norm
            .expect("ch4 has a network")
    };
    // Silent for `n` periods, then until the law has stepped again: the network's weight norm
    // at that first step.
    let hold = |bus: &mut Bus, n: u64| -> f64 {
        bus.robot_heard = false;
        for _ in 0..n {
            bus.cycle();
        }
        assert_eq!(bus.gateway.state(), GatewayState::Stale);
        bus.robot_heard = true;
        let steps = bus.gateway.steps_run;
        while bus.gateway.steps_run == steps {
            bus.cycle();
        }
        weights(bus)
    };
    // `run` cycles, then a hold of `n`: the weights before and after it, the stop counts.
    let after_hold = |bus: &mut Bus, run: u64, n: u64| {
        for _ in 0..run {
            bus.cycle();
        }
        let learned = weights(bus);
        let after = hold(bus, n);
        (learned, after, bus.gateway.stop_counts())
    };
    let (learned, short, c) = after_hold(&mut bus, 3000, 10);
    eprintln!("weight norm: learned {learned:.4e}, after a 10 ms hold {short:.4e}; {c:?}");
    assert_eq!((c.stops, c.law_restarts), (1, 0), "{c:?}");
    assert!(
        (short - learned).abs() < 0.05 * learned,
        "kept: {short} vs {learned}"
    );
    // A controller's error warning (a 3-period bus fault hold): a short stop too, and not the
    // commander's heartbeat lost (its age counts across the fault).
    for _ in 0..500 {
        bus.cycle();
    }
    let mut out = TxFrames::default();
    bus.gateway.on_fault(bus.t_us, Fault::Controller, &mut out);
    let steps = bus.gateway.steps_run;
    while bus.gateway.steps_run == steps {
        bus.cycle();
    }
    let c = bus.gateway.stop_counts();
    eprintln!("after a controller fault: {c:?}");
    assert_eq!(
        (c.stops, c.law_restarts, c.commander_timeouts),
        (2, 0, 0),
        "{c:?}"
    );
    let (learned, long, c) = after_hold(&mut bus, 500, 150);
    eprintln!("weight norm: learned {learned:.4e}, after a 150 ms hold {long:.4e}; {c:?}");
    assert_eq!((c.stops, c.long_stops, c.law_restarts), (3, 1, 1), "{c:?}");
    assert!(long < 0.05 * learned, "restarted: {long} vs {learned}");
    // The stop begins at the feedback's timeout (2.5 ms) into the silence.
    assert!(c.longest_stop_ms >= 145, "{c:?}");
    // The e-stop: the robot's cycle 6000 (its count began when its drives armed).
    let mut estopped = false;
    for _ in 0..3000 {
        bus.cycle();
        estopped |= bus.gateway.state() == GatewayState::EStop;
        if estopped && bus.gateway.state() == GatewayState::Run {
            break;
        }
    }
    let c = bus.gateway.stop_counts();
    eprintln!("after a 5 ms e-stop: {c:?}");
    assert!(estopped, "{c:?}");
    assert_eq!(bus.gateway.state(), GatewayState::Run, "{c:?}");
    assert_eq!(
        (
            c.stops,
            c.long_stops,
            c.law_restarts,
            c.estops,
            c.commander_timeouts
        ),
        (4, 1, 2, 1, 0),
        "{c:?}"
    );
    assert!(weights(&bus) < 0.05 * learned, "restarted after the e-stop");
}
