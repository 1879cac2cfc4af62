//! The CAN face with realistic sensing (`scenarios/realistic-sensing.toml`, shortened): the robot
//! node reads the scenario's sensor models, the gateway runs the same estimator as the
//! simulator. In process, on the perfect bus of tests/common: the robot node's readings are the
//! simulator's `Sensors`, bit for bit; what the estimator is handed on the gateway is those
//! readings through each profile's codecs (encoder counts bit for bit, poses stamped at their
//! measurement instant); a pose's age becomes its stamp; stale, future and unpaired poses are
//! counted and dropped; the closed loop of every profile against the native run; replay of a
//! log with the estimator; the scenario's sensors refused where the bus cannot carry them.

use std::path::{Path, PathBuf};

use wmr::can::Frame;
use wmr::can::drives::ProfileKind;
use wmr::can::gateway::{GatewayConfig, GatewayCore, TxFrames};
use wmr::can::protocol::{MAX_SIGNALS, Plan};
use wmr::config::Scenario;
use wmr::laws::{LawKind, tracking_error};
use wmr::model::Measurement;
use wmr::sensors::{LatestSamples, SensorFrame};
use wmr::sim::{Figures, Sample, simulate};

mod common;
use common::bus::{Bus, config_path, loaded_on, realistic, repo};

const PROFILES: [ProfileKind; 3] = [ProfileKind::Wmr, ProfileKind::Odrive, ProfileKind::Cia402];

/// The gateway's records scored against the robot's truth at the instants they were taken:
/// what the robot did, as the simulator scores its own runs.
struct Scored {
    samples: Vec<Sample>,
}

impl Scored {
    fn figures(&self, sc: &Scenario) -> Figures {
        Figures::of(LawKind::Ch4, &self.samples, &sc.metrics)
    }
}

/// One cycle of the bus; the new record (if the gateway's law stepped) scored against the
/// truth the robot's sensors read at this cycle.
fn scored_cycle(bus: &mut Bus, sc: &Scenario, scored: &mut Scored) {
    let truth = bus.robot.truth();
    let before = bus.gateway.records().len();
    bus.cycle();
    if let Some(r) = bus.gateway.records().get(before) {
        scored.samples.push(score(r, &truth, sc));
    }
}

fn score(r: &Sample, truth: &Measurement, sc: &Scenario) -> Sample {
    let mut s = *r;
    s.pose = truth.pose;
    s.e_m = tracking_error(&sc.laws.common, &truth.pose, &r.target_m);
    s.s_rad_s += truth.wheel_speed_rad_s - r.wheel_speed_rad_s;
    s.wheel_speed_rad_s = truth.wheel_speed_rad_s;
    s
}

fn max_s(f: &Figures) -> f64 {
    f.ss_max_abs_s_rad_s().unwrap_or(f64::NAN)
}

/// Every profile's closed loop on 60 s of realistic sensing, in process, against the native run
/// of the same scenario: the gateway's steps scored against the robot's truth, as the
/// simulator scores its own. What differs is the bus's quantization (pose 0.1 mm, 96 µrad;
/// yaw rate 0.1 mrad/s; torques) under the sensors' own noise, and for ODrive and CiA 402 the
/// start: their drives report ready a cycle after the robot's clock started, so the first pose
/// (measured at the robot's t = 0) is from before the gateway's first step and is dropped as
/// too old; the estimator starts on the second, 10 ms later than natively, and the initial
/// torque peak differs (37.9 vs 41.9 N·m; `wmr` starts with the robot and matches it).
#[test]
fn in_process_closed_loop_with_the_estimator_reaches_the_native_figures_with_every_profile() {
    let scenario = realistic("closed-loop", 60.0, "");
    let sc = Scenario::load(&scenario).unwrap();
    let run = simulate(&sc, LawKind::Ch4).unwrap();
    let native = run.figures(&sc.metrics);
    let native_law = as_measured(&run, &sc);
    eprintln!(
        "native: max‖e‖ {:.3e} m, rms‖e‖ {:.3e} m, peak τ {:.2} N·m, max|s| {:.3e} rad/s, \
         TV(τ) {:.1} N·m",
        native.ss_max_norm_e_m,
        native.ss_rms_e_m,
        native.peak_tau_nm(),
        max_s(&native),
        native.ss_tv_tau_nm
    );
    for profile in PROFILES {
        let name = profile.name();
        let l = loaded_on(profile, &scenario);
        assert!(l.estimating());
        let mut bus = Bus::new(&l, sc.steps() + 10);
        let mut scored = Scored {
            samples: Vec::with_capacity(sc.steps()),
        };
        let mut cycles = 0;
        while bus.robot.cycles() < sc.steps() as u64 {
            scored_cycle(&mut bus, &sc, &mut scored);
            cycles += 1;
            assert!(cycles < sc.steps() + 5000, "{name}: never armed");
        }
        let can = scored.figures(&sc);
        let law = bus.gateway.figures(LawKind::Ch4, &sc.metrics);
        eprintln!(
            "{name}: as the law measured it: max‖e‖ {:.3e} m (native {:.3e}), max|s| {:.3e} \
             rad/s (native {:.3e})",
            law.ss_max_norm_e_m,
            native_law.ss_max_norm_e_m,
            max_s(&law),
            max_s(&native_law)
        );
        let (frames, est) = bus.gateway.pose_counts().unwrap();
        eprintln!(
            "{name}: max‖e‖ {:.3e} m, rms‖e‖ {:.3e} m, peak τ {:.2} N·m, max|s| {:.3e} rad/s, \
             TV(τ) {:.1} N·m; {} law steps, {} waiting; poses {frames:?}, {est:?}",
            can.ss_max_norm_e_m,
            can.ss_rms_e_m,
            can.peak_tau_nm(),
            max_s(&can),
            can.ss_tv_tau_nm,
            bus.gateway.steps_run,
            bus.gateway.waiting_steps,
        );
        let ratio = |a: f64, b: f64| (a / b).max(b / a);
        assert!(bus.gateway.steps_run + 30 >= sc.steps() as u64, "{name}");
        assert!(
            ratio(can.ss_max_norm_e_m, native.ss_max_norm_e_m) < 1.25,
            "{name}: {can:?}"
        );
        assert!(
            ratio(can.ss_rms_e_m, native.ss_rms_e_m) < 1.05,
            "{name}: {can:?}"
        );
        assert!(ratio(max_s(&can), max_s(&native)) < 1.25, "{name}: {can:?}");
        assert!(
            ratio(can.ss_tv_tau_nm, native.ss_tv_tau_nm) < 1.25,
            "{name}: {can:?}"
        );
        // Every pose came with its age and reached the estimator; all but the ones from
        // before the gateway's first step were applied.
        let early = u64::from(profile != ProfileKind::Wmr);
        assert_eq!((frames.unpaired, frames.superseded), (0, 0), "{name}");
        assert_eq!(est.too_old, early, "{name}: {est:?}");
        assert_eq!(est.from_the_future, 0, "{name}");
        assert_eq!(est.applied + early, frames.stamped, "{name}");
        // Every law step recorded the estimator's state, and the telemetry carries it.
        let records = bus.gateway.records();
        assert!(records.iter().all(|r| r.estimate.is_some()), "{name}");
        let dir = common::bus::scratch(&format!("sensing-telemetry-{name}"));
        let request = wmr::can::gateway::TelemetryRequest {
            path: dir.join("gw.mcap"),
            rate: wmr::sim::TelemetryRate::hz(100.0).unwrap(),
        };
        let (summary, _) =
            wmr::can::gateway::write_gateway_telemetry(&bus.gateway, &request).unwrap();
        let count = |topic: &str| summary.topics.iter().find(|t| t.0 == topic).map(|t| t.1);
        assert_eq!(
            count("/estimator"),
            count("/tracking"),
            "{name}: {summary:?}"
        );
        assert_eq!(
            count("/estimator/pose"),
            count("/tracking"),
            "{name}: {summary:?}"
        );
        std::fs::remove_dir_all(dir).unwrap();
        if profile == ProfileKind::Wmr {
            assert_eq!(
                bus.gateway.waiting_steps, 10,
                "the first pose comes 10 ms late"
            );
            assert!(
                ratio(can.peak_tau_nm(), native.peak_tau_nm()) < 1.05,
                "{can:?}"
            );
        }
    }
}

/// A run's figures as its law measured them (e, s from the estimate, as a gateway records
/// them), not scored against the plant's truth.
fn as_measured(run: &wmr::sim::Run, sc: &Scenario) -> Figures {
    let samples: Vec<Sample> = run
        .samples
        .iter()
        .map(|s| {
            let mut m = *s;
            if let Some(est) = s.estimate {
                m.pose = est.pose;
                m.e_m = tracking_error(&sc.laws.common, &est.pose, &s.target_m);
                m.s_rad_s += est.wheel_speed_rad_s - s.wheel_speed_rad_s;
                m.wheel_speed_rad_s = est.wheel_speed_rad_s;
            }
            m
        })
        .collect();
    Figures::of(run.law, &samples, &sc.metrics)
}

/// Bits of a sensor frame, for comparisons that tell 0.0 from −0.0.
fn bits(f: &SensorFrame) -> Vec<u64> {
    let mut v = vec![f.t_s.to_bits()];
    if let Some(e) = f.encoders {
        v.extend(
            [
                e.t_s,
                e.angle_rad[0],
                e.angle_rad[1],
                e.speed_rad_s[0],
                e.speed_rad_s[1],
            ]
            .map(f64::to_bits),
        );
    }
    if let Some(g) = f.gyro {
        v.extend([9.0, g.t_s, g.yaw_rate_rad_s].map(f64::to_bits));
    }
    if let Some(p) = f.pose {
        v.extend(
            [
                7.0,
                p.measured_at_s,
                p.pose.x_m,
                p.pose.y_m,
                p.pose.theta_rad,
            ]
            .map(f64::to_bits),
        );
    }
    v
}

/// The robot node reads the scenario's sensors exactly as the simulator's `Sensors` (same
/// type, same seed, the plant's instants): bit for bit, every cycle, with every profile. And
/// what the gateway hands its estimator at each step is those readings through the profile's
/// codecs: the encoder counts bit for bit (read back from a 16-bit single turn, float32 motor
/// turns, 32-bit increments), the drives' speeds, the yaw rate and the pose within half their
/// signals' resolution, a gyro reading and a pose exactly when the sensors gave one, and each
/// pose's age (now − stamp) exactly the sensors' latency.
#[test]
fn the_robot_node_reads_the_simulators_sensors_and_the_gateway_hands_them_to_the_estimator() {
    let scenario = realistic("bits", 3.0, "");
    let sc = Scenario::load(&scenario).unwrap();
    for profile in PROFILES {
        let name = profile.name();
        let l = loaded_on(profile, &scenario);
        let mut bus = Bus::new(&l, 10);
        let mut sensors = sc.sensors();
        let mut latest = LatestSamples::default();
        let (mut compared, mut poses, mut gyros) = (0, 0, 0);
        for _ in 0..3000 {
            let truth = bus.robot.truth();
            let expected = sensors.sample(&truth);
            latest.update(&expected);
            let before = bus.gateway.steps_run + bus.gateway.waiting_steps;
            bus.cycle();
            let got = bus.robot.last_readings().unwrap();
            assert_eq!(
                bits(got),
                bits(&expected),
                "{name}: the robot's readings at {}",
                truth.t_s
            );
            if bus.gateway.steps_run + bus.gateway.waiting_steps == before {
                continue; // the gateway did not step (drives arming)
            }
            let f = *bus.gateway.last_frame().unwrap();
            let enc = f.encoders.unwrap();
            // The drives report the latest encoder reading (before the robot's clock runs, its
            // t = 0 one).
            let want = latest.encoders.unwrap();
            for i in 0..2 {
                assert_eq!(
                    enc.angle_rad[i].to_bits(),
                    want.angle_rad[i].to_bits(),
                    "{name}: count"
                );
                if profile != ProfileKind::Cia402 {
                    // (CiA 402 with the estimator: velocity only every tenth SYNC.)
                    let lsb = match profile {
                        ProfileKind::Wmr => 1e-4,
                        _ => want.speed_rad_s[i].abs() * 2e-7 + 1e-12,
                    };
                    assert!(
                        (enc.speed_rad_s[i] - want.speed_rad_s[i]).abs() <= 0.5 * lsb + 1e-12,
                        "{name}: speed"
                    );
                }
            }
            match (f.gyro, expected.gyro) {
                (Some(g), Some(w)) => {
                    assert!(
                        (g.yaw_rate_rad_s - w.yaw_rate_rad_s).abs() <= 0.5e-4 + 1e-12,
                        "{name}"
                    );
                    gyros += 1;
                }
                (None, None) => {}
                (g, w) => panic!("{name}: gyro {g:?} where the sensors gave {w:?}"),
            }
            match (f.pose, expected.pose) {
                (Some(p), Some(w)) => {
                    assert!((p.pose.x_m - w.pose.x_m).abs() <= 0.5e-4 + 1e-12, "{name}");
                    assert!((p.pose.y_m - w.pose.y_m).abs() <= 0.5e-4 + 1e-12, "{name}");
                    let dtheta = wmr::sensors::wrap_angle(p.pose.theta_rad - w.pose.theta_rad);
                    assert!(dtheta.abs() <= 0.5 * 9.5874e-5, "{name}");
                    let age = f.t_s - p.measured_at_s;
                    assert!(
                        (age - (truth.t_s - w.measured_at_s)).abs() < 1e-9,
                        "{name}: age {age}"
                    );
                    poses += 1;
                }
                (None, None) => {}
                (p, w) => panic!("{name}: pose {p:?} where the sensors gave {w:?}"),
            }
            compared += 1;
        }
        eprintln!("{name}: {compared} steps compared, {gyros} gyro readings, {poses} poses");
        assert!(compared > 2900 && gyros > 2900 && poses >= 290, "{name}");
    }
}

/// The frames a localization, an IMU and the `wmr` drives send, encoded by hand from the DBC.
struct Frames {
    plan: Plan,
    counters: [u8; 5],
}

impl Frames {
    fn message(&mut self, name: &str, set: &[(&str, f64)], slot: usize) -> Frame {
        let m = &self.plan.messages[self.plan.message(name).unwrap()];
        let mut v = [0.0; MAX_SIGNALS];
        for (s, x) in set {
            v[m.signal(s).unwrap()] = *x;
        }
        let c = self.counters[slot];
        self.counters[slot] = (c + 1) & 0x0F;
        m.encode(&v, c).unwrap()
    }
    fn enc(&mut self, right: bool) -> Frame {
        if right {
            self.message("WMR_EncR", &[], 0)
        } else {
            self.message("WMR_EncL", &[], 1)
        }
    }
    fn imu(&mut self) -> Frame {
        self.message("WMR_Imu", &[("Imu_YawRate", 0.0)], 2)
    }
    fn pose(&mut self, x_m: f64) -> Frame {
        self.message("WMR_Pose", &[("Pose_X", x_m), ("Pose_Theta", 1.0)], 3)
    }
    fn age(&mut self, age_us: f64) -> Frame {
        self.message("WMR_PoseAge", &[("PoseAge_Age", age_us)], 4)
    }
}

/// The gateway (`wmr` drives, realistic sensing) fed by hand: each cycle an IMU frame, the
/// left then the right encoder frame (which completes the cycle) at 1 ms + k ms; `extra`
/// frames of the cycle go in before the encoders at their own times. Returns the pose the
/// estimator was handed at the cycle, if the controller stepped and it was handed one (until
/// cycle 50 the controller must step at every cycle).
struct Hand {
    core: GatewayCore,
    frames: Frames,
    k: u64,
}

impl Hand {
    fn new() -> Hand {
        let scenario = realistic("hand", 3.0, "");
        let mut l = loaded_on(ProfileKind::Wmr, &scenario);
        // Frames by hand, no commander among them.
        l.config.require_commander = false;
        Hand {
            core: l.core(10, 1).unwrap(),
            frames: Frames {
                plan: l.plan.clone(),
                counters: [0; 5],
            },
            k: 0,
        }
    }
    fn t_us(&self) -> u64 {
        1_000_000 + self.k * 1000
    }
    fn cycle(&mut self, extra: &[(u64, Frame)]) -> Option<wmr::sensors::PoseSample> {
        let mut out = TxFrames::default();
        let t = self.t_us();
        let imu = self.frames.imu();
        self.core.on_frame(t + 100, &imu, &mut out);
        for (at, f) in extra {
            self.core.on_frame(*at, f, &mut out);
        }
        let before = self.core.steps_run + self.core.waiting_steps;
        for right in [false, true] {
            let f = self.frames.enc(right);
            self.core.on_frame(t + 800, &f, &mut out);
        }
        let stepped = self.core.steps_run + self.core.waiting_steps > before;
        self.core.on_tick(t + 900, &mut out);
        self.k += 1;
        assert!(
            stepped || self.k > 50,
            "cycle {}: the controller did not step",
            self.k - 1
        );
        self.core
            .last_frame()
            .and_then(|f| f.pose)
            .filter(|_| stepped)
    }
    /// A pose with age `age_us`, its frames arriving at `at_us`.
    fn pose_at(&mut self, x_m: f64, age_us: f64, at_us: u64) -> [(u64, Frame); 2] {
        [
            (at_us, self.frames.pose(x_m)),
            (at_us + 10, self.frames.age(age_us)),
        ]
    }
}

/// A pose's stamp is the cycle's instant less its age and the time it waited for the cycle, on
/// the control instants; a pose older than the estimator's history, one stamped after the
/// cycle that takes it (a receive clock gone wrong) and one whose age frame carries another
/// pose's alive counter are counted and dropped, never applied.
#[test]
fn a_poses_age_becomes_its_stamp_and_stale_future_or_unpaired_poses_are_counted_and_dropped() {
    let mut h = Hand::new();
    let counts = |h: &Hand| h.core.pose_counts().unwrap();
    // Waiting for the first pose: the controller steps (zero torque), the pose not required.
    for _ in 0..20 {
        assert_eq!(h.cycle(&[]), None);
    }
    assert_eq!(h.core.waiting_steps, 20);
    assert_eq!(h.core.steps_run, 0);
    // At cycle 20 (t = 20 ms): a pose 10 ms old, arriving 0.3 ms before the encoders: measured
    // 10.5 periods before the cycle's instant, a tie, so at 10 ms.
    let at = h.t_us() + 500;
    let extra = h.pose_at(-4.0, 10_000.0, at - 200);
    let p = h
        .cycle(&extra)
        .expect("the pose is handed over with its stamp");
    assert!((p.measured_at_s - 0.010).abs() < 1e-12, "{p:?}");
    assert_eq!(p.pose.x_m, -4.0);
    assert_eq!(counts(&h).1.applied, 1);
    assert_eq!(
        h.core.steps_run, 1,
        "the estimator has its first pose: the law runs"
    );
    // At cycle 30: 10.6 ms old, arriving 0.1 ms before the cycle: 10.7 periods, stamped at
    // cycle 19.
    let at = h.t_us() + 700;
    for _ in 21..30 {
        h.cycle(&[]);
    }
    let at = at + 9000;
    let extra = h.pose_at(-4.0, 10_600.0, at);
    let p = h.cycle(&extra).unwrap();
    assert!((p.measured_at_s - 0.019).abs() < 1e-12, "{p:?}");
    assert_eq!(counts(&h).1.applied, 2);
    // At cycle 40: 0.5 s old, beyond the 0.1 s history: too old.
    for _ in 31..40 {
        h.cycle(&[]);
    }
    let extra = h.pose_at(-4.0, 500_000.0, h.t_us() + 700);
    let p = h.cycle(&extra).unwrap();
    assert!((p.measured_at_s - (0.040 - 0.5)).abs() < 1e-12);
    let (frames, est) = counts(&h);
    assert_eq!((est.applied, est.too_old), (2, 1), "{est:?}");
    // At cycle 50: age 0, but received 3 ms after the frame that completes the cycle: from
    // the future.
    for _ in 41..50 {
        h.cycle(&[]);
    }
    let extra = h.pose_at(-4.0, 0.0, h.t_us() + 3800);
    let p = h.cycle(&extra).unwrap();
    assert!((p.measured_at_s - 0.053).abs() < 1e-12, "{p:?}");
    let (_, est) = counts(&h);
    assert_eq!((est.applied, est.from_the_future), (2, 1), "{est:?}");
    assert_eq!(frames.unpaired, 0);
    // A stray age frame: from then on every age frame carries the next pose's counter, so no
    // pose pairs with its age: each is counted unpaired and none reaches the estimator.
    let stray = h.frames.age(10_000.0);
    for k in 51..80 {
        let extra = if k == 51 {
            vec![(h.t_us() + 100, stray)]
        } else if k % 10 == 0 {
            h.pose_at(-4.0, 10_000.0, h.t_us() + 500).to_vec()
        } else {
            vec![]
        };
        assert_eq!(h.cycle(&extra), None, "cycle {k}");
    }
    let (frames, est) = counts(&h);
    // The stray age (no pose before it), then per pose the pose and the age it met.
    assert_eq!(frames.unpaired, 1 + 2 + 2, "{frames:?}");
    assert_eq!(frames.stamped, 4, "{frames:?}");
    assert_eq!(
        est.applied + est.too_old + est.from_the_future,
        4,
        "{est:?}"
    );
    // Every frame was accepted (none rejected): the drops are the pairing's.
    assert_eq!(h.core.counts.total(), 0);
    // Pose frames kept coming, but none with its age for 26 ms (> the pose's 25 ms timeout):
    // the pose is stale, and the drives were stopped.
    assert_eq!(h.core.masks(h.t_us()).stale, 0b0100);
    assert_eq!(h.core.state(), wmr::can::gateway::GatewayState::Stale);
}

/// The shipped config of `profile` on `scenario`, written next to it (what `wmr replay` reads).
fn config_file(profile: ProfileKind, scenario: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo(config_path(profile).to_str().unwrap())).unwrap();
    let text = text.replace(
        "scenario = \"../scenarios/circle.toml\"",
        &format!("scenario = {scenario:?}"),
    );
    let path = scenario.with_file_name(config_path(profile).file_name().unwrap());
    std::fs::write(&path, text).unwrap();
    path
}

/// `wmr replay` of a log of the gateway with the estimator: the estimator's state is rebuilt
/// from the logged frames (encoders, IMU, poses with their ages at their receive times), and
/// every law torque comes out identical.
#[test]
fn replay_reproduces_a_log_of_the_gateway_with_the_estimator() {
    use wmr::can::log::{FrameDirection, LogWriter};
    let scenario = realistic("replay", 3.0, "");
    let config = config_file(ProfileKind::Wmr, &scenario);
    let l = GatewayConfig::load(&config).unwrap();
    let mut bus = Bus::new(&l, 10);
    let path = scenario.with_file_name("gateway.log");
    let mut log = LogWriter::create(&path, "vcan0").unwrap();
    let mut robot_out = TxFrames::default();
    // The loop's order: a received frame, then what the gateway sent for it; ticks between;
    // the frames of a cycle 30 µs apart.
    for _ in 0..3000u64 {
        let t = bus.t_us;
        robot_out.clear();
        bus.robot.sense(&mut robot_out).unwrap();
        for (i, f) in robot_out.as_slice().iter().enumerate() {
            let rx = t + 100 + 30 * i as u64;
            log.frame(rx, f, FrameDirection::Rx).unwrap();
            let mut out = TxFrames::default();
            bus.gateway.on_frame(rx, f, &mut out);
            for g in out.as_slice() {
                log.frame(rx + 10, g, FrameDirection::Tx).unwrap();
                let mut none = TxFrames::default();
                bus.robot.on_frame(rx + 20, g, &mut none);
            }
        }
        let mut out = TxFrames::default();
        bus.gateway.on_tick(t + 500, &mut out);
        for g in out.as_slice() {
            log.frame(t + 500, g, FrameDirection::Tx).unwrap();
        }
        bus.robot.advance(t + 999);
        bus.t_us += 1000;
    }
    log.flush().unwrap();
    let (frames, est) = bus.gateway.pose_counts().unwrap();
    assert_eq!((frames.stamped, est.applied), (299, 299));
    let r = wmr::can::replay::replay(&path, &config, 1, None).unwrap();
    eprintln!("{r:?}");
    assert!(r.reproduced(), "{r:?}");
    assert_eq!(
        r.logged_run_torques,
        3000 - 10,
        "all but the 10 waiting for the first pose"
    );
}

/// A scenario whose sensors the bus cannot carry is refused by the gateway's config, naming
/// the field, and by the robot node; one it can carry runs.
#[test]
fn sensors_the_bus_cannot_carry_are_refused_with_the_field_named() {
    let cases = [
        (
            "slow-pose",
            "[sensors.pose]\nrate_hz = 30.0",
            "sensors.pose.rate_hz",
        ),
        (
            "slow-encoders",
            "[sensors.encoders]\nrate_hz = 500.0",
            "sensors.encoders.rate_hz",
        ),
        (
            "slow-gyro",
            "[sensors.gyro]\nrate_hz = 200.0",
            "sensors.gyro.rate_hz",
        ),
        (
            "late-pose",
            "[sensors.pose]\nlatency_s = 1.5\n[estimator]\nhistory_s = 2.0",
            "sensors.pose.latency_s",
        ),
        (
            "fine-encoders",
            "[sensors.encoders]\ncounts_per_rev = 65536",
            "sensors.encoders.counts_per_rev",
        ),
    ];
    for (name, extra, field) in cases {
        let scenario = realistic(name, 3.0, extra);
        let sc = Scenario::load(&scenario).unwrap_or_else(|e| panic!("{name}: {e}"));
        let config = config_file(ProfileKind::Wmr, &scenario);
        let e = GatewayConfig::load(&config)
            .err()
            .unwrap_or_else(|| panic!("{name} accepted"));
        let e = e.to_string();
        eprintln!("{name}: {e}");
        assert!(e.contains(field) && e.contains("scenario"), "{name}: {e}");
        if field != "sensors.encoders.counts_per_rev" {
            let l = loaded_on(ProfileKind::Wmr, &realistic("ok", 3.0, ""));
            let setup = wmr::can::profile::DriveSetup::new(&l.plan, &l.config.wheels)
                .with_sync(l.config.sync);
            let drives = wmr::can::drives::EmulatedDrives::new(ProfileKind::Wmr, &setup).unwrap();
            let r = wmr::can::robot::RobotCore::new(&sc, l.plan.clone(), drives, Vec::new(), 1);
            let e = r
                .err()
                .unwrap_or_else(|| panic!("{name}: the robot node ran it"))
                .to_string();
            assert!(e.contains(field), "{name}: robot node: {e}");
        }
    }
    // CiA 402: 4096 counts per wheel turn need more than 4096 / 15 increments per motor turn.
    let scenario = realistic("cia-coarse", 3.0, "");
    let text = std::fs::read_to_string(config_file(ProfileKind::Cia402, &scenario)).unwrap();
    let coarse = text.replace(
        "encoder_counts_per_rev = 16384",
        "encoder_counts_per_rev = 256",
    );
    let e = GatewayConfig::from_toml(&coarse, &scenario.with_file_name("x.toml"))
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("counts_per_rev") && e.contains("right drive"),
        "{e}"
    );
    // A slowed-down bus stretches the age past its signal: refused when the core is built.
    let l = loaded_on(ProfileKind::Wmr, &scenario);
    assert!(l.core(10, 40).is_ok());
    let e = l
        .core(10, 100)
        .err()
        .expect("age beyond PoseAge_Age")
        .to_string();
    assert!(e.contains("sensors.pose.latency_s"), "{e}");
}
