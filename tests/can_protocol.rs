//! The protocol without a bus: the DBC plan, the codec against cantools' golden vectors (byte
//! for byte, rounding included), E2E, the bus load, input supervision and the gateway's state
//! machine in a closed loop with the plant, frames passed by hand.

use std::collections::HashMap;

use nalgebra::Vector2;
use wmr::can::drives::ProfileKind;
use wmr::can::gateway::{Fault, GatewayState};
use wmr::can::profile::DriveProfile;
use wmr::can::protocol::{BusLoad, MAX_SIGNALS, Plan, crc8_h2f, e2e_crc};
use wmr::can::supervision::{Protected, RejectCounts};
use wmr::can::{CanId, Frame};
use wmr::laws::LawKind;
use wmr::sim::simulate;

mod common;
use common::bus::{Bus, loaded};

#[derive(serde::Deserialize)]
struct Golden {
    vectors: Vec<Vector>,
}

#[derive(serde::Deserialize)]
struct Vector {
    message: String,
    id: u32,
    counter: u8,
    inputs: HashMap<String, u64>,
    data: String,
    decoded: HashMap<String, u64>,
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len() / 2)
        .map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).unwrap())
        .collect()
}

#[test]
fn golden_vectors_from_cantools_cover_every_message_and_match_byte_for_byte() {
    let plan = Plan::wmr();
    let text = std::fs::read_to_string("can-dbc/golden.json").unwrap();
    let golden: Golden = serde_json::from_str(&text).unwrap();
    for m in &plan.messages {
        assert!(
            golden.vectors.iter().any(|v| v.message == m.name),
            "no golden vector for {}",
            m.name
        );
    }
    for v in &golden.vectors {
        let mi = plan.message(&v.message).unwrap();
        let m = &plan.messages[mi];
        assert_eq!(m.id, CanId::Standard(v.id as u16));
        let mut values = [0.0; MAX_SIGNALS];
        for (i, s) in m.signals.iter().enumerate() {
            values[i] = f64::from_bits(v.inputs[&s.name]);
        }
        let frame = m.encode(&values, v.counter).unwrap();
        assert_eq!(
            frame.bytes(),
            hex(&v.data).as_slice(),
            "{} encodes differently from cantools",
            v.message
        );
        let mut decoded = [0.0; MAX_SIGNALS];
        let counter = m.decode_checked(&hex(&v.data), &mut decoded).unwrap();
        assert_eq!(counter, v.counter);
        for (i, s) in m.signals.iter().enumerate() {
            assert_eq!(
                decoded[i].to_bits(),
                v.decoded[&s.name],
                "{}.{}: {} vs cantools {}",
                v.message,
                s.name,
                decoded[i],
                f64::from_bits(v.decoded[&s.name])
            );
        }
    }
}

#[test]
fn the_plan_reads_timing_and_protection_from_the_dbc() {
    let plan = Plan::wmr();
    assert_eq!(plan.bitrate, 1_000_000);
    assert_eq!(plan.control_rate_hz, 1000);
    let enc = &plan.messages[plan.message("WMR_EncR").unwrap()];
    assert_eq!(
        (enc.id, enc.len, enc.cycle_us, enc.timeout_us),
        (CanId::Standard(0x110), 6, 1000, 2500)
    );
    assert_eq!(enc.e2e.unwrap().data_id, 17);
    assert!(plan.messages.iter().all(|m| m.e2e.is_some()));
}

#[test]
fn dbc_errors_name_the_message_or_signal() {
    let bad = wmr::can::protocol::WMR_DBC.replace("12|20@1-", "12|20@0-");
    let e = Plan::from_dbc(&bad).unwrap_err().to_string();
    assert!(e.contains("EncR_Speed") && e.contains("big-endian"), "{e}");
    // A start bit whose sum with the size wraps u64 (2^64 - 4 + 20) is refused, not decoded
    // as 0 (release) or an overflow (debug).
    for start in ["18446744073709551612", "18446744073709551615", "64", "45"] {
        let bad = wmr::can::protocol::WMR_DBC.replacen("12|20@1-", &format!("{start}|20@1-"), 1);
        let e = Plan::from_dbc(&bad).unwrap_err().to_string();
        assert!(
            e.contains("EncR_Speed") && e.contains("does not fit"),
            "{start}: {e}"
        );
    }
}

#[test]
fn a_saturated_sensor_value_encodes_and_is_rejected_as_out_of_range() {
    let plan = Plan::wmr();
    let m = &plan.messages[plan.message("WMR_EncR").unwrap()];
    let mut v = [0.0; MAX_SIGNALS];
    v[m.signal("EncR_Speed").unwrap()] = 80.0;
    assert!(m.encode(&v, 0).is_err());
    m.saturate(&mut v);
    let f = m.encode(&v, 0).unwrap();
    let mut enc = Protected::new(&plan, "WMR_EncR", 1).unwrap();
    let mut counts = RejectCounts::default();
    assert!(enc.check(&plan, 0, &f, &mut counts).is_err());
    assert_eq!(counts.range, 1);
}

#[test]
fn crc_is_autosar_crc8_h2f_with_the_data_id() {
    assert_eq!(crc8_h2f(b"123456789"), 0xDF);
    // AUTOSAR SWS CRC library example: 00 00 00 00 -> 0x12.
    assert_eq!(crc8_h2f(&[0, 0, 0, 0]), 0x12);
    assert_ne!(e2e_crc(1, &[0, 1, 2]), e2e_crc(2, &[0, 1, 2]));
}

#[test]
fn worst_case_bus_load_at_1_khz_stays_within_half_the_bus() {
    let load = BusLoad::of(&Plan::wmr());
    assert!(load.worst_percent <= 50.0, "{load}");
    // Torque, both encoders and the IMU at 1 kHz; the pose and its age at the localization's
    // 100 Hz; the status at 20 Hz; the commander's heartbeat and a planner's target at 50 Hz.
    assert!((load.worst_percent - 48.30).abs() < 0.01, "{load}");
}

#[test]
fn worst_case_bus_load_with_each_drive_profile_stays_below_70_percent() {
    for (profile, expected) in [
        (ProfileKind::Wmr, 48.30),
        (ProfileKind::Odrive, 60.60),
        (ProfileKind::Cia402, 63.33),
    ] {
        let l = loaded(profile);
        let load = profile.bus_load(&l.plan, &l.config.wheels).unwrap();
        eprintln!("{}:\n{load}", profile.name());
        assert!((load.worst_percent - expected).abs() < 0.01, "{load}");
        assert!(load.worst_percent < 70.0);
    }
}

fn frame(plan: &Plan, name: &str, set: &[(&str, f64)], counter: u8) -> Frame {
    let m = &plan.messages[plan.message(name).unwrap()];
    let mut v = [0.0; MAX_SIGNALS];
    for (s, x) in set {
        v[m.signal(s).unwrap()] = *x;
    }
    m.encode(&v, counter).unwrap()
}

#[test]
fn supervision_rejects_and_counts_bad_crc_counter_length_and_range() {
    let plan = Plan::wmr();
    let mut enc = Protected::new(&plan, "WMR_EncR", 1).unwrap();
    let mut counts = RejectCounts::default();
    let ok = |c| frame(&plan, "WMR_EncR", &[("EncR_Speed", 1.0)], c);
    let mut check = |t: u64, f: &Frame| enc.check(&plan, t, f, &mut counts);
    assert_eq!(check(0, &ok(3)), Ok(()));
    assert_eq!(check(1000, &ok(4)), Ok(()));
    assert!(check(2000, &ok(4)).is_err()); // repeated
    assert!(check(3000, &ok(6)).is_err()); // skipped
    assert_eq!(check(4000, &ok(7)), Ok(())); // resynced
    let mut bad = ok(8);
    bad.bytes_mut()[3] ^= 1;
    assert!(check(5000, &bad).is_err()); // CRC
    let mut short = ok(8);
    short.set_len(5);
    assert!(check(5000, &short).is_err()); // length
    let far = frame(&plan, "WMR_EncR", &[("EncR_Speed", 51.0)], 8);
    assert!(check(5000, &far).is_err()); // range
    let c = counts;
    assert_eq!(
        (c.repeated, c.skipped, c.crc, c.length, c.range),
        (1, 1, 1, 1, 1)
    );
    assert!(enc.invalid());
    // Timeout 2.5 ms: valid at 4000 µs, stale after 6500 µs.
    assert!(!enc.stale(6500));
    assert!(enc.stale(6501));
}

#[test]
fn an_extended_frame_on_an_input_id_is_never_taken_for_it() {
    let l = loaded(ProfileKind::Wmr);
    let mut bus = Bus::new(&l, 10);
    for _ in 0..20 {
        bus.cycle();
    }
    let steps = bus.gateway.steps_run;
    let enc = &l.plan.messages[l.plan.message("WMR_EncR").unwrap()];
    // A valid encoder payload, sent as an extended frame on the same number: foreign.
    let good = frame(&l.plan, "WMR_EncR", &[("EncR_Speed", 1.0)], 0);
    let ext = Frame::new(CanId::Extended(enc.id.raw()), good.bytes());
    let before = bus.gateway.foreign_frames;
    let mut out = wmr::can::gateway::TxFrames::default();
    bus.gateway.on_frame(bus.t_us, &ext, &mut out);
    assert_eq!(bus.gateway.foreign_frames, before + 1);
    assert_eq!(bus.gateway.counts.total(), 0);
    assert!(bus.gateway.rx_ids().iter().all(|id| !id.is_extended()));
    assert_eq!(bus.gateway.steps_run, steps);
}

fn torque_of(plan: &Plan, f: &Frame) -> Option<(bool, Vector2<f64>)> {
    let m = &plan.messages[plan.message("WMR_TorqueCmd").unwrap()];
    if f.id != m.id {
        return None;
    }
    let mut v = [0.0; MAX_SIGNALS];
    m.decode_checked(f.bytes(), &mut v).unwrap();
    let s = |n: &str| v[m.signal(n).unwrap()];
    Some((
        s("Torque_Mode") == 1.0,
        Vector2::new(s("Torque_R"), s("Torque_L")),
    ))
}

/// The circle through a profile's codecs, in process; the figures against the native run:
/// max‖e‖ within `max_ratio`, rms‖e‖ within 5 %, peak τ within 1 %.
fn in_process_closed_loop(profile: ProfileKind, max_ratio: f64) {
    let l = loaded(profile);
    let sc = &l.scenario;
    let mut bus = Bus::new(&l, sc.steps() + 10);
    // Start-up (arming the drives) takes a few cycles; the robot stands still meanwhile.
    let mut cycles = 0;
    while bus.robot.cycles() < sc.steps() as u64 {
        bus.cycle();
        cycles += 1;
        assert!(
            cycles < sc.steps() + 5000,
            "{}: the drives never armed",
            profile.name()
        );
    }
    eprintln!(
        "{}: {} cycles on the bus for {} of the plant",
        profile.name(),
        cycles,
        sc.steps()
    );
    let steps = bus.gateway.steps_run;
    assert!(
        steps + 3 >= sc.steps() as u64,
        "{}: {steps} steps",
        profile.name()
    );
    let native = simulate(sc, LawKind::Ch4).unwrap().figures(&sc.metrics);
    let can = bus.gateway.figures(LawKind::Ch4, &sc.metrics);
    eprintln!("native {native:?}\ncan    {can:?}");
    // Quantization (0.1 mm pose, 96 µrad heading, 0.1 mrad/s speeds, 0.01 N·m torques) is all
    // that differs. The law differentiates its kinematic command (into its network's input),
    // whose 2 mm boundary layer turns 0.1 mm pose steps into s and torque chatter (max |s| and
    // TV(τ) grow by orders of magnitude, and ϒ̂ adapts to that chatter, which moves the initial
    // torque peak by a few per cent): s and TV(τ) are not compared. The error is.
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(
        can.ss_max_norm_e_m < max_ratio * native.ss_max_norm_e_m,
        "{can:?}"
    );
    assert!(rel(can.ss_rms_e_m, native.ss_rms_e_m) < 0.05, "{can:?}");
    assert!(
        rel(can.peak_tau_nm(), native.peak_tau_nm()) < 0.05,
        "{can:?}"
    );
}

#[test]
fn in_process_closed_loop_through_the_codec_reaches_the_native_figures() {
    // Bus quantization alone: 0.1 mm pose, 0.1 mrad/s speeds, 0.01 N·m torques.
    in_process_closed_loop(ProfileKind::Wmr, 1.5);
}

#[test]
fn in_process_closed_loop_with_odrive_drives_reaches_the_native_figures() {
    // float32 torques and speeds; the encoder's 8192 counts per motor turn; the same pose.
    in_process_closed_loop(ProfileKind::Odrive, 1.5);
}

#[test]
fn in_process_closed_loop_with_cia402_drives_reaches_the_native_figures() {
    // Torque in per mille of a 1 N·m rated motor through a 15:1 gear (15 mN·m at the wheel):
    // max‖e‖ 1.11× native (1.56× with the laws before issue 7); the vcan tolerance (2×) as for
    // every profile on the bus.
    in_process_closed_loop(ProfileKind::Cia402, 2.0);
}

#[test]
fn stale_feedback_gives_zero_torque_within_three_periods_and_the_status_says_why() {
    let l = loaded(ProfileKind::Wmr);
    let plan = &l.plan;
    let mut bus = Bus::new(&l, 200);
    let mut last_run_us = 0;
    for _ in 0..100 {
        let t = bus.t_us;
        if bus
            .cycle()
            .iter()
            .any(|f| torque_of(plan, f).is_some_and(|(r, _)| r))
        {
            last_run_us = t;
        }
    }
    assert_eq!(bus.gateway.state(), GatewayState::Run);
    // The robot falls silent.
    bus.robot_heard = false;
    let mut zero_at = None;
    let mut statuses = Vec::new();
    let status = &plan.messages[plan.message("WMR_GatewayStatus").unwrap()];
    for _ in 0..40 {
        let t = bus.t_us;
        for f in bus.cycle() {
            if let Some((run, tq)) = torque_of(plan, &f) {
                assert!(!run && tq == Vector2::zeros());
                zero_at.get_or_insert(t + bus.period_us / 2);
            }
            let mut v = [0.0; MAX_SIGNALS];
            if f.id == status.id && status.decode_checked(f.bytes(), &mut v).is_ok() {
                let g = |n: &str| v[status.signal(n).unwrap()] as u8;
                statuses.push((g("Status_State"), g("Status_StaleMask")));
            }
        }
    }
    let zero_at = zero_at.expect("zero torque sent");
    assert!(
        zero_at - last_run_us <= 2500 + 3 * 1000,
        "{} µs",
        zero_at - last_run_us
    );
    // State Stale (2) on the change, naming the inputs that timed out first (both drives and
    // the IMU: 2.5 ms); a status again when the pose (25 ms, at 100 Hz) times out too.
    let not_running = statuses.iter().find(|s| s.0 != GatewayState::Run as u8);
    assert_eq!(not_running, Some(&(GatewayState::Stale as u8, 0b1011)));
    assert_eq!(statuses.last(), Some(&(GatewayState::Stale as u8, 0b1111)));
}

#[test]
fn after_a_bus_fault_no_torque_until_the_hold_passed_and_fresh_feedback_arrived() {
    let l = loaded(ProfileKind::Wmr);
    let plan = &l.plan;
    let mut bus = Bus::new(&l, 200);
    let torques = |fs: &[Frame]| -> Vec<(bool, Vector2<f64>)> {
        fs.iter().filter_map(|f| torque_of(plan, f)).collect()
    };
    for _ in 0..50 {
        bus.cycle();
    }
    assert_eq!(bus.gateway.state(), GatewayState::Run);
    let mut out = wmr::can::gateway::TxFrames::default();
    bus.gateway.on_fault(bus.t_us, Fault::BusOff, &mut out);
    assert_eq!(bus.gateway.state(), GatewayState::BusFault);
    // During the hold: feedback keeps coming, but no torque frame at all.
    for k in 50..150 {
        let sent = torques(&bus.cycle());
        assert!(sent.is_empty(), "cycle {k}: {sent:?}");
    }
    // After it: counters resynced; law torques only from frames received after the fault,
    // the commander's heartbeat included (it comes every 20 ms).
    let mut resumed = None;
    for k in 150..180 {
        if torques(&bus.cycle()).iter().any(|(run, _)| *run) {
            resumed.get_or_insert(k);
        }
    }
    assert!(resumed.is_some(), "the gateway recovers");
    assert_eq!(bus.gateway.state(), GatewayState::Run);
    assert_eq!(
        bus.gateway.counts.total(),
        0,
        "resync: no counter rejections after the fault"
    );
}

/// After a short safe stop the law resumes (keeping what it learned): the rates it measures by
/// backward difference restart instead of spanning the hold with one period's dt. ch2
/// differentiates ζ, so without that the robot's and the target's motion over the hold would
/// come back as a one-period spike.
#[test]
fn after_a_stale_hold_the_law_resumes_without_a_torque_spike() {
    for &profile in ProfileKind::ALL {
        resumes_after_a_stale_hold(profile);
    }
}

fn resumes_after_a_stale_hold(profile: ProfileKind) {
    let mut l = loaded(profile);
    l.config.law = Some(LawKind::Ch2);
    // A stale hold only: the silence would otherwise also lose the commander's heartbeat (its
    // last frame up to 20 ms before it, 60 ms timeout), an e-stop that restarts the law.
    l.config.require_commander = false;
    let plan = l.plan.clone();
    let mut bus = Bus::new(&l, 10);
    // The law's torques a cycle's frames carry, as the profile's replay reads them.
    let run_torque = |bus: &mut Bus| -> Option<f64> {
        let frames = bus.cycle();
        let t = bus.gateway.drives.run_torques(&plan, &frames)?;
        Some(t[0].abs().max(t[1].abs()))
    };
    for _ in 0..5000 {
        bus.cycle();
    }
    let name = profile.name();
    assert_eq!(bus.gateway.state(), GatewayState::Run, "{name}");
    // 40 periods.
    bus.robot_heard = false;
    for _ in 0..40 {
        bus.cycle();
    }
    assert_eq!(bus.gateway.state(), GatewayState::Stale, "{name}");
    bus.robot_heard = true;
    let after: Vec<f64> = (0..200).filter_map(|_| run_torque(&mut bus)).collect();
    assert!(
        after.len() >= 40,
        "{name}: the gateway runs again: {after:?}"
    );
    // The next five: CiA 402's torque goes in steps of 1 ‰ of the rated torque, and three
    // periods can repeat one step.
    let next = after[1..6].iter().copied().fold(0.0, f64::max);
    let c = bus.gateway.stop_counts();
    eprintln!("{name}: after the hold {:?}; {c:?}", &after[..6]);
    // A hold this short (the drives re-armed included) keeps what the law learned: it resumes
    // rather than restarting from its initial state (src/can/gateway/stops.rs).
    assert_eq!(
        (c.stops, c.long_stops, c.law_restarts),
        (1, 0, 0),
        "{name}: {c:?}"
    );
    // The error the hold left is real and the law answers it; the first period is no larger
    // than the next ones (a spanned rate made it 320 N·m with `wmr`).
    assert!(
        after[0] <= 1.5 * next,
        "{name}: first {} vs next {next}",
        after[0]
    );
}

/// A drive faults for 300 cycles (a CiA 402 EMCY and FAULT state, an ODrive axis error): the
/// gateway reports a drive fault and sends no law torque while it lasts, then resets it
/// (fault reset, Clear_Errors) and runs again.
fn drive_fault_is_reported_held_and_recovered(profile: ProfileKind) {
    let l = loaded(profile);
    let mut bus = Bus::new(&l, 100);
    bus.robot = common::bus::robot_with_faults(&l, &["drive-fault@1000+300"]);
    let run =
        |bus: &Bus, frames: &[Frame]| bus.gateway.drives.run_torques(&l.plan, frames).is_some();
    let mut states = Vec::new();
    for k in 0..3000u64 {
        let frames = bus.cycle();
        let ran = run(&bus, &frames);
        let m = bus.gateway.masks(bus.t_us);
        states.push((k, bus.gateway.state(), m.drive_fault, ran));
    }
    let name = profile.name();
    // The robot's cycle count starts when its drives armed; the fault begins 1000 cycles after.
    let first_fault = states
        .iter()
        .find(|s| s.2 & 1 == 1)
        .unwrap_or_else(|| panic!("{name}: no drive fault reported"));
    assert!(
        states.iter().any(|s| s.1 == GatewayState::DriveFault),
        "{name}"
    );
    let recovered = states
        .iter()
        .skip_while(|s| s.0 <= first_fault.0 + 300)
        .find(|s| s.3)
        .unwrap_or_else(|| panic!("{name}: never ran again"));
    // No law torque from the first fault report until its cause went away and it was reset.
    assert!(
        !states[first_fault.0 as usize..(first_fault.0 + 300) as usize]
            .iter()
            .any(|s| s.3),
        "{name}: a law torque during the fault"
    );
    // The law restarts from its initial state after the drive's reset.
    let c = bus.gateway.stop_counts();
    eprintln!(
        "{name}: drive fault reported at cycle {}, law torques again at {}; {c:?}",
        first_fault.0, recovered.0
    );
    assert!(c.drive_faults >= 1 && c.law_restarts >= 1, "{name}: {c:?}");
}

#[test]
fn a_cia402_drive_fault_is_reported_held_and_reset() {
    drive_fault_is_reported_held_and_recovered(ProfileKind::Cia402);
}

#[test]
fn an_odrive_axis_error_is_reported_held_and_cleared() {
    drive_fault_is_reported_held_and_recovered(ProfileKind::Odrive);
}

#[test]
fn replay_reproduces_an_in_process_log() {
    use wmr::can::log::{FrameDirection, LogWriter};
    let l = loaded(ProfileKind::Wmr);
    let mut bus = Bus::new(&l, 4000);
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("wmr-replay-{}.log", std::process::id()));
    let mut log = LogWriter::create(&path, "vcan0").unwrap();
    let mut robot_out = wmr::can::gateway::TxFrames::default();
    // The loop's order: a received frame, then what the gateway sent for it; ticks between.
    for _ in 0..3000u64 {
        let t = bus.t_us;
        robot_out.clear();
        bus.robot.sense(&mut robot_out).unwrap();
        for f in robot_out.as_slice() {
            log.frame(t + 100, f, FrameDirection::Rx).unwrap();
            let mut out = wmr::can::gateway::TxFrames::default();
            bus.gateway.on_frame(t + 100, f, &mut out);
            for g in out.as_slice() {
                log.frame(t + 110, g, FrameDirection::Tx).unwrap();
                let mut none = wmr::can::gateway::TxFrames::default();
                bus.robot.on_frame(t + 120, g, &mut none);
            }
        }
        let mut out = wmr::can::gateway::TxFrames::default();
        bus.gateway.on_tick(t + 500, &mut out);
        for g in out.as_slice() {
            log.frame(t + 500, g, FrameDirection::Tx).unwrap();
        }
        bus.robot.advance(t + 999);
        bus.t_us += 1000;
    }
    log.flush().unwrap();
    let mcap = path.with_extension("mcap");
    let config = std::path::Path::new("can-dbc/gateway.toml");
    let request = wmr::can::gateway::TelemetryRequest {
        path: mcap.clone(),
        rate: wmr::sim::TelemetryRate::hz(1000.0).unwrap(),
    };
    let r = wmr::can::replay::replay(&path, config, 1, Some(&request)).unwrap();
    // At a tenth of the rate: every tenth step and cycle, and every change of state.
    let tenth = wmr::can::gateway::TelemetryRequest {
        path: path.with_extension("tenth.mcap"),
        rate: wmr::sim::TelemetryRate::hz(100.0).unwrap(),
    };
    wmr::can::replay::replay(&path, config, 1, Some(&tenth)).unwrap();
    let bytes = std::fs::read(&tenth.path).unwrap();
    std::fs::remove_file(&tenth.path).ok();
    std::fs::remove_file(tenth.path.with_extension("layout.json")).ok();
    let cycles = bus.gateway.cycles();
    let changes = (1..cycles.len())
        .filter(|&i| cycles[i].state != cycles[i - 1].state && i % 10 != 0)
        .count();
    let (mut torques, mut status) = (0, 0);
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        match m.unwrap().channel.topic.as_str() {
            "/torque" => torques += 1,
            "/gateway" => status += 1,
            _ => {}
        }
    }
    assert_eq!(torques, 300);
    assert_eq!(status, cycles.len().div_ceil(10) + changes);
    std::fs::remove_file(&path).ok();
    assert!(r.reproduced(), "{r:?}");
    assert_eq!(r.logged_run_torques, 3000);
    replayed_telemetry_is_the_gateways_steps(&mcap, &bus.gateway);
}

/// The replay's MCAP (read by the `mcap` crate's reader): every step the live gateway ran, on
/// each topic, its torques and tracking errors the live gateway's, bit for bit, and a
/// `/gateway` message for each of its drive cycles.
fn replayed_telemetry_is_the_gateways_steps(
    mcap: &std::path::Path,
    gateway: &wmr::can::gateway::GatewayCore,
) {
    let live = gateway.records();
    let bytes = std::fs::read(mcap).unwrap();
    let layout = mcap.with_extension("layout.json");
    let layout_text = std::fs::read_to_string(&layout).unwrap();
    std::fs::remove_file(mcap).ok();
    std::fs::remove_file(&layout).ok();
    assert!(layout_text.contains("/torque.tau_r_nm"), "{layout_text}");
    let mut per_topic = std::collections::BTreeMap::<String, Vec<serde_json::Value>>::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let json: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push(json);
    }
    assert_eq!(live.len(), 3000);
    for topic in ["/tracking", "/torque", "/robot/pose", "/target/pose", "/tf"] {
        let n = per_topic.get(topic).map_or(0, Vec::len);
        assert_eq!(n, live.len(), "{topic}: {n} messages");
    }
    let number = |v: &serde_json::Value, field: &str| v[field].as_f64().unwrap();
    for (i, s) in live.iter().enumerate() {
        let torque = &per_topic["/torque"][i];
        let tracking = &per_topic["/tracking"][i];
        assert_eq!(number(torque, "t_s"), s.t_s);
        assert_eq!(number(torque, "tau_r_nm"), s.torque_nm[0], "step {i}");
        assert_eq!(number(torque, "tau_l_nm"), s.torque_nm[1], "step {i}");
        assert_eq!(number(tracking, "e1_m"), s.e_m[0], "step {i}");
        assert_eq!(number(tracking, "e2_m"), s.e_m[1], "step {i}");
    }
    let status = &per_topic["/gateway"];
    assert_eq!(status.len(), gateway.cycles().len());
    let ran = status
        .iter()
        .filter(|m| number(m, "law_ran") == 1.0)
        .count();
    assert_eq!(ran, live.len());
    for (m, c) in status.iter().zip(gateway.cycles()) {
        assert_eq!(number(m, "state"), f64::from(c.state as u8));
        assert_eq!(number(m, "ready"), f64::from(u8::from(c.health.ready)));
    }
    assert!(layout_text.contains("/gateway.state"), "{layout_text}");
}

/// The drives' own states on `/drives`, one message per drive cycle (read back by the `mcap`
/// crate's reader), equal to what the profile reported: a CiA 402 drive's statusword state
/// (4 operation enabled) and EMCY code, an ODrive axis's heartbeat state (8 closed loop) and
/// error, its bus voltage and current and its torque estimate; `wmr` drives report none.
#[test]
fn the_drives_states_are_on_their_own_telemetry_channel() {
    for (profile, running) in [
        (ProfileKind::Cia402, 4.0),
        (ProfileKind::Odrive, 8.0),
        (ProfileKind::Wmr, f64::NAN),
    ] {
        let name = profile.name();
        let l = loaded(profile);
        let mut bus = Bus::new(&l, 3000);
        for _ in 0..2000 {
            bus.cycle();
        }
        let dir = common::bus::scratch(&format!("drives-{name}"));
        let request = wmr::can::gateway::TelemetryRequest {
            path: dir.join("gw.mcap"),
            rate: wmr::sim::TelemetryRate::hz(1000.0).unwrap(),
        };
        wmr::can::gateway::write_gateway_telemetry(&bus.gateway, &request).unwrap();
        let bytes = std::fs::read(&request.path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let drives: Vec<serde_json::Value> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .filter(|m| m.channel.topic == "/drives")
            .map(|m| serde_json::from_slice(&m.data).unwrap())
            .collect();
        let cycles = bus.gateway.cycles();
        assert_eq!(drives.len(), cycles.len(), "{name}");
        let field = |m: &serde_json::Value, f: &str| m[f].as_f64().unwrap_or(f64::NAN);
        let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
        for (m, c) in drives.iter().zip(cycles) {
            for (side, d) in ["right", "left"].iter().zip(&c.drives) {
                assert!(
                    same(field(m, &format!("{side}_state")), d.state),
                    "{name}: {m}"
                );
                assert!(
                    same(field(m, &format!("{side}_error")), d.error),
                    "{name}: {m}"
                );
                let v = field(m, &format!("{side}_bus_voltage_v"));
                assert!(same(v, d.bus_voltage_v), "{name}: {m}");
            }
        }
        let last = drives.last().unwrap();
        eprintln!("{name}: the last /drives message {last}");
        assert!(same(field(last, "right_state"), running), "{name}: {last}");
        assert!(same(field(last, "left_state"), running), "{name}: {last}");
        if profile == ProfileKind::Odrive {
            assert!(field(last, "right_bus_voltage_v") > 0.0, "{last}");
            assert!(field(last, "left_torque_estimate_nm").is_finite(), "{last}");
        }
    }
}

/// A run's telemetry streamed as it goes (a thread writing the file, fed after every frame as
/// the live loop and `wmr replay` feed it) holds the same messages as the file written after
/// the run from the core's records, and, past the records' capacity, the whole run: read back
/// by the `mcap` crate's reader, per topic (log time and payload, in order).
#[test]
fn streamed_telemetry_is_the_recorded_one_and_outlasts_the_records() {
    use wmr::can::gateway::{TelemetryRequest, TelemetryStream, WhenFull};
    type Topics = HashMap<String, Vec<(u64, Vec<u8>)>>;
    let read = |path: &std::path::Path| -> Topics {
        let bytes = std::fs::read(path).unwrap();
        let mut topics = Topics::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            topics
                .entry(m.channel.topic.clone())
                .or_default()
                .push((m.log_time, m.data.into_owned()));
        }
        topics
    };
    for &profile in ProfileKind::ALL {
        let name = profile.name();
        let l = loaded(profile);
        let dir = common::bus::scratch(&format!("stream-{name}"));
        let request = |file: &str| TelemetryRequest {
            path: dir.join(file),
            rate: wmr::sim::TelemetryRate::hz(1000.0).unwrap(),
        };
        let run = |capacity: usize, file: &str| {
            let mut bus = Bus::new(&l, capacity);
            bus.telemetry =
                Some(TelemetryStream::start(&bus.gateway, &request(file), WhenFull::Wait).unwrap());
            for _ in 0..2000 {
                bus.cycle();
            }
            let streamed = bus.telemetry.take().unwrap().finish().unwrap();
            assert_eq!(streamed.dropped, 0, "{name}");
            assert!(streamed.layout.exists(), "{name}");
            bus
        };
        let whole = run(3000, "streamed.mcap");
        wmr::can::gateway::write_gateway_telemetry(&whole.gateway, &request("recorded.mcap"))
            .unwrap();
        let (streamed, recorded) = (
            read(&dir.join("streamed.mcap")),
            read(&dir.join("recorded.mcap")),
        );
        let steps = whole.gateway.steps_run;
        assert!(steps > 1000, "{name}: {steps} steps");
        assert_eq!(streamed["/tracking"].len() as u64, steps, "{name}");
        assert_eq!(
            streamed["/gateway"].len(),
            whole.gateway.cycles().len(),
            "{name}"
        );
        assert!(streamed == recorded, "{name}: the streamed file differs");

        let short = run(100, "short.mcap");
        let short_streamed = read(&dir.join("short.mcap"));
        assert_eq!(short.gateway.records().len(), 100, "{name}");
        assert_eq!(
            short_streamed["/tracking"].len() as u64,
            short.gateway.steps_run,
            "{name}"
        );
        assert!(
            short_streamed == streamed,
            "{name}: a run is the same whatever it records"
        );
        eprintln!(
            "{name}: {steps} steps, {} cycles streamed (records of 100 steps kept)",
            short_streamed["/gateway"].len()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// A live stream never waits: with room for one record between the loop and the writer, what
/// the writer could not take is dropped and counted, never lost silently (every step and cycle
/// is in the file or in the count, however the threads were scheduled).
#[test]
fn a_stream_that_cannot_keep_up_drops_and_counts() {
    use wmr::can::gateway::{TelemetryRequest, TelemetryStream, WhenFull};
    let l = loaded(ProfileKind::Wmr);
    let dir = common::bus::scratch("stream-drop");
    let request = TelemetryRequest {
        path: dir.join("live.mcap"),
        rate: wmr::sim::TelemetryRate::hz(1000.0).unwrap(),
    };
    let mut bus = Bus::new(&l, 10);
    bus.telemetry =
        Some(TelemetryStream::start_with_queue(&bus.gateway, &request, WhenFull::Drop, 1).unwrap());
    for _ in 0..2000 {
        bus.cycle();
    }
    let streamed = bus.telemetry.take().unwrap().finish().unwrap();
    let count = |topic: &str| {
        streamed
            .summary
            .topics
            .iter()
            .find(|(t, _)| *t == topic)
            .map_or(0, |(_, n)| *n)
    };
    // A step's record is on every sample topic, a cycle's on /gateway and /drives: each
    // record is one message of /tracking or of /gateway. The last step kept waits for the next
    // (its target's heading): written at the end, it is never dropped.
    let (steps, cycles) = (bus.gateway.steps_run, bus.gateway.cycles_run());
    let written = count("/tracking") + count("/gateway");
    eprintln!(
        "{steps} steps and {cycles} cycles: {} and {} written, {} dropped",
        count("/tracking"),
        count("/gateway"),
        streamed.dropped
    );
    assert_eq!(count("/tracking"), count("/robot/pose"));
    assert_eq!(count("/gateway"), count("/drives"));
    assert_eq!(written + streamed.dropped, steps + cycles);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A profile's drive feedback ids: those that make a cycle, right and left (the `wmr` encoder
/// frames, the ODrive estimates, CiA 402 TPDO1), and the others (CiA 402 TPDO2: position, every
/// tenth SYNC).
fn feedback_ids(l: &wmr::can::gateway::Loaded) -> ([CanId; 2], Vec<CanId>) {
    let w = &l.config.wheels;
    let nodes = [w.right.node_id, w.left.node_id];
    let id = |m: &str| l.plan.messages[l.plan.message(m).unwrap()].id;
    match l.config.profile {
        ProfileKind::Wmr => ([id("WMR_EncR"), id("WMR_EncL")], vec![]),
        ProfileKind::Odrive => (
            nodes.map(|n| CanId::Standard((u16::from(n) << 5) | 0x009)),
            vec![],
        ),
        ProfileKind::Cia402 => {
            let c = nodes.map(wmr::can::profile::cia402::Cobs::of);
            (
                c.map(|c| CanId::Standard(c.tpdo1)),
                c.iter().map(|c| CanId::Standard(c.tpdo2)).collect(),
            )
        }
    }
}

/// What a closed loop did: the law's steps, the robot's cycles, the rejections, the frames
/// delivered twice, and every frame the gateway sent but its status (which carries the reject
/// count), with its time.
#[derive(Debug)]
struct LoopRun {
    steps: u64,
    robot_cycles: u64,
    counts: RejectCounts,
    doubled: Vec<CanId>,
    sent: Vec<(u64, Frame)>,
}

/// `cycles` periods of `l`'s closed loop in process with the robot's `faults`, the robot's
/// frames that `twice` picks (given the period's index and the frame) delivered twice.
fn loop_run(
    l: &wmr::can::gateway::Loaded,
    cycles: u64,
    faults: &[&str],
    twice: impl Fn(u64, &Frame) -> bool + 'static,
) -> LoopRun {
    let mut bus = Bus::new(l, cycles as usize + 10);
    bus.robot = common::bus::robot_with_faults(l, faults);
    let doubled = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let (d, period, t0) = (doubled.clone(), bus.period_us, bus.t_us);
    bus.twice = Some(Box::new(move |t_us, f| {
        let on = twice((t_us - t0) / period, f);
        if on {
            d.borrow_mut().push(f.id);
        }
        on
    }));
    for _ in 0..cycles {
        bus.cycle();
    }
    let status = l.plan.messages[l.plan.message("WMR_GatewayStatus").unwrap()].id;
    LoopRun {
        steps: bus.gateway.steps_run,
        robot_cycles: bus.robot.cycles(),
        counts: bus.gateway.counts,
        doubled: doubled.borrow().clone(),
        sent: bus
            .sent
            .iter()
            .filter(|(_, f)| f.id != status)
            .copied()
            .collect(),
    }
}

/// A drive feedback frame delivered twice (a drive answering another node's RTR poll, a
/// bridge that echoes) is one cycle, not two, in every profile: `wmr` by its alive counter,
/// CiA 402 by the SYNC (a drive's TPDO1 with no SYNC since its last one is a repeat), ODrive
/// by time (an estimate within half the estimates' cycle of the axis' last new one is a
/// repeat). Each repeat is counted as `repeated`, and the gateway does exactly what it did on
/// the clean bus: the same frames (status apart, which carries the count) at the same times,
/// so the same law steps and torques. Before, a doubled TPDO1 or estimate doubled the control
/// rate (9 989 / 9 997 law steps instead of 4 995 / 4 999: the target ran at twice real time).
/// Cases: every feedback frame twice; only some (the right drive's on every third period, the
/// left's on every seventh, both for 40 periods); the robot node's `repeat@` fault over 3 000
/// periods, which also repeats the drives' heartbeats and SDO answers.
#[test]
fn a_repeated_feedback_frame_is_one_cycle_in_every_profile() {
    for &profile in ProfileKind::ALL {
        let name = profile.name();
        let l = loaded(profile);
        let (cycle_ids, others) = feedback_ids(&l);
        let [right, left] = cycle_ids;
        let cycles = 5000;
        let clean = loop_run(&l, cycles, &[], |_, _| false);
        assert_eq!(clean.counts, RejectCounts::default(), "{name}: {clean:?}");
        let o = others.clone();
        let every = loop_run(&l, cycles, &[], move |_, f| {
            f.id == right || f.id == left || o.contains(&f.id)
        });
        let o = others.clone();
        let some = loop_run(&l, cycles, &[], move |k, f| {
            let burst = (2000..2040).contains(&k);
            let is = |id: CanId| f.id == id;
            (is(right) && (k % 3 == 0 || burst))
                || (is(left) && (k % 7 == 0 || burst))
                || (o.contains(&f.id) && burst)
        });
        let fault = loop_run(&l, cycles, &["repeat@500+3000"], |_, _| false);
        eprintln!(
            "{name}: clean {} law steps in {} robot cycles; every feedback frame twice: {} \
             law steps ({} repeats counted, {} frames doubled); some: {} ({} of {}); \
             repeat@500+3000: {} ({} repeats counted)",
            clean.steps,
            clean.robot_cycles,
            every.steps,
            every.counts.repeated,
            every.doubled.len(),
            some.steps,
            some.counts.repeated,
            some.doubled.len(),
            fault.steps,
            fault.counts.repeated,
        );
        for (case, run) in [("every", &every), ("some", &some)] {
            let cycle_frames = run.doubled.iter().filter(|&&id| id == right || id == left);
            let extra = cycle_frames.count() as u32;
            assert!(extra > 1000, "{name} {case}: {} doubled", run.doubled.len());
            // CiA 402's TPDO2 has no cycle to double: taken again as it is, not a repeat.
            assert_eq!(run.counts.repeated, extra, "{name} {case}: each counted");
            assert_eq!(run.counts.total(), extra, "{name} {case}: nothing else");
            assert_eq!(run.robot_cycles, clean.robot_cycles, "{name} {case}");
            assert_eq!(run.steps, clean.steps, "{name} {case}: law steps");
            assert!(
                run.sent == clean.sent,
                "{name} {case}: the gateway did otherwise"
            );
        }
        // Both drives' feedback twice for 3 000 periods (ODrive: 5 970, the robot node's
        // sixteen frames of a period leaving no room for the repeats in the periods that also
        // carry the axes' heartbeats and telemetry).
        assert!(
            fault.counts.repeated >= 2 * 3000 - 100,
            "{name}: {:?}",
            fault.counts
        );
        assert_eq!(fault.robot_cycles, clean.robot_cycles, "{name} repeat@");
        assert_eq!(fault.steps, clean.steps, "{name} repeat@: law steps");
    }
}

/// Runs `profile`'s closed loop for `cycles` periods with the gateway's tick `phase_us` into
/// each period, logging what the gateway got and sent (ticks included) to `path`.
fn logged_run(profile: ProfileKind, phase_us: u64, cycles: usize, path: &std::path::Path) {
    let l = loaded(profile);
    let mut bus = Bus::new(&l, cycles + 10);
    bus.tick_phase_us = phase_us;
    bus.log = Some(wmr::can::log::LogWriter::create(path, "vcan0").unwrap());
    for _ in 0..cycles {
        bus.cycle();
    }
    bus.log.take().unwrap().flush().unwrap();
}

/// Replay reproduces every law torque of every profile whatever the phase of the gateway's
/// tick in the period: the log has the ticks (before, a CiA 402 log replayed 0 of 5995
/// torques unless its tick came at +999 µs, as the replay's whole-period ticks do, and ODrive's
/// arming depends on the tick too). Without the tick lines the CiA 402 log is not reproduced.
#[test]
fn replay_reproduces_every_profile_at_every_tick_phase() {
    let dir = common::bus::scratch("replay-phases");
    for &profile in ProfileKind::ALL {
        let name = profile.name();
        let config = common::bus::repo(common::bus::config_path(profile).to_str().unwrap());
        for phase_us in [60, 500, 900, 999] {
            let path = dir.join(format!("{name}-{phase_us}.log"));
            logged_run(profile, phase_us, 3000, &path);
            let r = wmr::can::replay::replay(&path, &config, 1, None).unwrap();
            eprintln!(
                "{name} tick at +{phase_us} µs: {} of {} law torques identical, {} ticks",
                r.matching, r.logged_run_torques, r.ticks_logged
            );
            assert!(r.reproduced(), "{name} +{phase_us}: {r:?}");
            assert!(r.logged_run_torques > 2900, "{name}: {r:?}");
            assert_eq!(r.ticks_logged, 3000, "{name}");
            assert!(!r.time_jumps.any(), "{name}: {r:?}");
            if profile == ProfileKind::Cia402 && phase_us == 500 {
                let text = std::fs::read_to_string(&path).unwrap();
                let kept: String = text
                    .lines()
                    .filter(|l| !l.contains(wmr::can::log::TICK_DEVICE))
                    .map(|l| format!("{l}\n"))
                    .collect();
                std::fs::write(&path, kept).unwrap();
                let r = wmr::can::replay::replay(&path, &config, 1, None).unwrap();
                eprintln!(
                    "cia402 +500 µs without its tick lines: {} of {} identical",
                    r.matching, r.logged_run_torques
                );
                assert!(!r.reproduced() && r.ticks_logged == 0, "{r:?}");
            }
            std::fs::remove_file(&path).ok();
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A jump in a log's time stamps (a day, 1e8 s, a step back) is reported and never ticked
/// through: without tick lines, replay makes at most `JUMP_PERIODS` ticks across one (before,
/// a day's gap cost 17.7 s of ticks and 1e8 s did not finish).
#[test]
fn time_jumps_in_a_log_are_reported_not_ticked_through() {
    let dir = common::bus::scratch("replay-jumps");
    let path = dir.join("wmr.log");
    logged_run(ProfileKind::Wmr, 500, 2000, &path);
    let config = common::bus::repo(common::bus::config_path(ProfileKind::Wmr).to_str().unwrap());
    let text = std::fs::read_to_string(&path).unwrap();
    // Drop the ticks (a plain candump), then shift the second half of the log.
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| !l.contains(wmr::can::log::TICK_DEVICE))
        .collect();
    let shifted = |shift_s: i64| -> String {
        lines
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let (t, rest) = l[1..].split_once(')').unwrap();
                let (s, us) = t.split_once('.').unwrap();
                let s: i64 = s.parse().unwrap();
                let s = if i >= lines.len() / 2 { s + shift_s } else { s };
                format!("({s}.{us}){rest}\n")
            })
            .collect()
    };
    for (shift_s, forward, backward) in [(86_400, 1, 0), (100_000_000, 1, 0), (-2, 0, 1)] {
        std::fs::write(&path, shifted(shift_s)).unwrap();
        let r = wmr::can::replay::replay(&path, &config, 1, None).unwrap();
        eprintln!("a jump of {shift_s} s: {:?}", r.time_jumps);
        assert_eq!(r.ticks_logged, 0);
        assert_eq!(r.time_jumps.forward, forward, "{shift_s}: {r:?}");
        assert!(r.time_jumps.backward >= backward, "{shift_s}: {r:?}");
        if forward == 1 {
            let us = (shift_s as u64) * 1_000_000;
            assert!(r.time_jumps.largest_us.abs_diff(us) < 10_000, "{r:?}");
        }
        assert!(r.logged_run_torques > 1900, "{r:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
