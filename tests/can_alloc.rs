//! The gateway's hot path allocates nothing: frame decode, supervision, the drive profile,
//! mapping, the law's step, the drive frames' encoding, candump logging and the hand-over of
//! each step and cycle to the telemetry's writer thread, counted by the
//! counting allocator of tests/common, for every law and every drive profile, with the state
//! estimator too. The robot node's core, on the other side of the in-process bus, is counted
//! too.

use wmr::can::drives::ProfileKind;
use wmr::can::gateway::{TelemetryRequest, TelemetryStream, TxFrames, WhenFull};
use wmr::can::log::{FrameDirection, LogWriter};
use wmr::laws::LawKind;

mod common;
use common::allocations;
use common::bus::{loaded, loaded_on, realistic, robot_for};

fn count(profile: ProfileKind, law: LawKind) {
    count_with(loaded(profile), law);
}

/// With `l` (its profile, its scenario's sensing).
fn count_with(mut l: wmr::can::gateway::Loaded, law: LawKind) {
    let profile = l.config.profile;
    l.config.law = Some(law);
    let mut core = l.core(3000, 1).unwrap();
    let mut robot = robot_for(&l);
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "wmr-alloc-{}-{}-{law}",
        std::process::id(),
        profile.name()
    ));
    let mut log = LogWriter::create(&path, "vcan0").unwrap();
    // The telemetry streamed as the live loop streams it (the writer's thread allocates; the
    // loop's hand-over does not).
    let mcap = path.with_extension("mcap");
    let request = TelemetryRequest {
        path: mcap.clone(),
        rate: wmr::sim::TelemetryRate::hz(1000.0).unwrap(),
    };
    let mut stream = TelemetryStream::start(&core, &request, WhenFull::Drop).unwrap();
    let (mut rb, mut gw, mut back) = (
        TxFrames::default(),
        TxFrames::default(),
        TxFrames::default(),
    );
    let mut cycle = |k: u64, core: &mut wmr::can::gateway::GatewayCore| {
        let t = 1_000_000 + k * 1000;
        rb.clear();
        robot.sense(&mut rb).unwrap();
        gw.clear();
        for f in rb.as_slice() {
            log.frame(t, f, FrameDirection::Rx).unwrap();
            core.on_frame(t + 50, f, &mut gw);
            stream.take(core);
        }
        core.on_tick(t + 500, &mut gw);
        // What the gateway sent goes to the drives, their answers (SDO, TPDOs on SYNC) back
        // to the gateway, and so on until nobody answers.
        for round in 0..8u64 {
            back.clear();
            for f in gw.as_slice() {
                log.frame(t + 510 + round, f, FrameDirection::Tx).unwrap();
                robot.on_frame(t + 520 + round, f, &mut back);
            }
            gw.clear();
            for f in back.as_slice() {
                log.frame(t + 530 + round, f, FrameDirection::Rx).unwrap();
                core.on_frame(t + 530 + round, f, &mut gw);
                stream.take(core);
            }
            if gw.as_slice().is_empty() {
                break;
            }
        }
        robot.advance(t + 999);
    };
    // Start-up (configuration, enabling) first; then count.
    for k in 0..500 {
        cycle(k, &mut core);
    }
    let before = allocations();
    let steps_before = core.steps_run;
    for k in 500..2500 {
        cycle(k, &mut core);
    }
    let n = allocations() - before;
    let steps = core.steps_run - steps_before;
    assert!(steps > 1900, "{} {law}: {steps} steps", profile.name());
    assert_eq!(
        n,
        0,
        "{} {law}: {n} allocations in 2000 cycles",
        profile.name()
    );
    drop(log);
    let streamed = stream.finish().unwrap();
    assert!(streamed.summary.topics.iter().all(|(_, n)| *n > 0));
    std::fs::remove_file(path).ok();
    std::fs::remove_file(&mcap).ok();
    std::fs::remove_file(mcap.with_extension("layout.json")).ok();
}

#[test]
fn decode_supervise_step_encode_and_log_make_no_allocation() {
    for law in LawKind::ALL {
        count(ProfileKind::Wmr, law);
    }
    count(ProfileKind::Odrive, LawKind::Ch4);
    count(ProfileKind::Cia402, LawKind::Ch4);
}

/// The same with the state estimator on the gateway (realistic sensing: the estimator's step,
/// the pose's pairing and stamp, the frame the estimator is handed) and the sensor models on
/// the robot node, every profile.
#[test]
fn with_the_estimator_nothing_allocates_either() {
    let scenario = realistic("alloc", 3.0, "");
    for &profile in ProfileKind::ALL {
        let l = loaded_on(profile, &scenario);
        assert!(l.estimating());
        count_with(l, LawKind::Ch4);
    }
    count_with(loaded_on(ProfileKind::Wmr, &scenario), LawKind::Ch2);
}
