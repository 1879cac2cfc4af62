//! A perfect bus in process: the gateway's pure core and the robot node's pure core, with
//! every frame one sends delivered to the other at once, and ticks and plant steps on a
//! simulated clock. What the robot node and the gateway do on vcan, without the kernel.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use wmr::can::Frame;
use wmr::can::drives::EmulatedDrives;
use wmr::can::drives::ProfileKind;
use wmr::can::gateway::{GatewayConfig, GatewayCore, Loaded, TxFrames};
use wmr::can::log::FrameDirection;
use wmr::can::profile::DriveSetup;
use wmr::can::robot::RobotCore;

/// The shipped gateway config of a profile.
pub(crate) fn config_path(profile: ProfileKind) -> &'static Path {
    Path::new(match profile {
        ProfileKind::Wmr => "can-dbc/gateway.toml",
        ProfileKind::Odrive => "can-dbc/gateway-odrive.toml",
        ProfileKind::Cia402 => "can-dbc/gateway-cia402.toml",
    })
}

pub(crate) fn loaded(profile: ProfileKind) -> Loaded {
    GatewayConfig::load(config_path(profile)).unwrap()
}

pub(crate) fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A scratch folder of this test process.
pub(crate) fn scratch(name: &str) -> PathBuf {
    // A folder per call: tests of one binary run in parallel and may ask for the same name
    // (one removing its folder while another still writes into it).
    static CALLS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("wmr-can-{}-{n}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// scenarios/realistic-sensing.toml shortened to `duration_s` (the steady window over its last
/// third), with `extra` TOML appended, in a scratch folder `name`.
pub(crate) fn realistic(name: &str, duration_s: f64, extra: &str) -> PathBuf {
    let path = scratch(name).join("scenario.toml");
    let text = format!(
        "base = {:?}\nname = \"{name}\"\nduration_s = {duration_s}\n\n[metrics]\nsteady_from_s = \
         {}\nsteady_to_s = {duration_s}\ninitial_to_s = 2.0\n{extra}",
        repo("scenarios/realistic-sensing.toml"),
        duration_s * 2.0 / 3.0,
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// The shipped gateway config of `profile` on `scenario`.
pub(crate) fn loaded_on(profile: ProfileKind, scenario: &Path) -> Loaded {
    let path = repo(config_path(profile).to_str().unwrap());
    let text = std::fs::read_to_string(&path).unwrap();
    let line = "scenario = \"../scenarios/circle.toml\"";
    assert!(text.contains(line));
    let text = text.replace(line, &format!("scenario = {scenario:?}"));
    GatewayConfig::from_toml(&text, &path).unwrap()
}

pub(crate) fn robot_for(l: &Loaded) -> RobotCore {
    robot_with_faults(l, &[])
}

/// The robot node with faults injected (`KIND@START_MS+COUNT`).
pub(crate) fn robot_with_faults(l: &Loaded, faults: &[&str]) -> RobotCore {
    let faults = faults
        .iter()
        .map(|f| wmr::can::robot::FaultPlan::parse(f, l.plan.control_period_us()).unwrap())
        .collect();
    let setup = DriveSetup::new(&l.plan, &l.config.wheels).with_sync(l.config.sync);
    let drives = EmulatedDrives::new(l.config.profile, &setup).unwrap();
    RobotCore::new(&l.scenario, l.plan.clone(), drives, faults, 1).unwrap()
}

/// What the gateway was given, in order (to replay it, e.g. in a benchmark).
#[derive(Debug, Clone, Copy)]
pub(crate) enum GatewayInput {
    Frame(u64, Frame),
    Tick(u64),
}

/// Both cores on a perfect bus; `t_us` is the simulated clock.
pub(crate) struct Bus {
    /// Everything the gateway was given, when `record` is set.
    pub inputs: Vec<GatewayInput>,
    pub record: bool,
    pub gateway: GatewayCore,
    pub robot: RobotCore,
    pub t_us: u64,
    pub period_us: u64,
    /// Every frame the gateway sent, with its time.
    pub sent: Vec<(u64, Frame)>,
    /// Deliver the robot's frames to the gateway (false: the robot is silent on the bus).
    pub robot_heard: bool,
    /// When the gateway's tick comes in each period [µs after its start; default: half].
    pub tick_phase_us: u64,
    /// A candump log of what the gateway got and sent, ticks included, as its loop logs.
    pub log: Option<wmr::can::log::LogWriter>,
    /// Which of the robot's frames reach the gateway twice (right after the first time), given
    /// the period's start [µs]: a drive answering another node's RTR poll, a bridge's echo.
    pub twice: Option<Twice>,
    /// The gateway's telemetry streamed as the run goes, handed every frame's outcome as the
    /// live loop does.
    pub telemetry: Option<wmr::can::gateway::TelemetryStream>,
}

/// Picks the robot's frames that reach the gateway twice: (period's start [µs], frame).
pub(crate) type Twice = Box<dyn FnMut(u64, &Frame) -> bool>;

impl Bus {
    pub(crate) fn new(l: &Loaded, capacity: usize) -> Bus {
        let gateway = l.core(capacity, 1).unwrap();
        Bus {
            inputs: Vec::new(),
            record: false,
            period_us: gateway.period_us(),
            gateway,
            robot: robot_for(l),
            t_us: 1_000_000,
            sent: Vec::new(),
            robot_heard: true,
            tick_phase_us: 500,
            log: None,
            twice: None,
            telemetry: None,
        }
    }

    fn log_frame(&mut self, t_us: u64, f: &Frame, dir: FrameDirection) {
        if let Some(l) = &mut self.log {
            l.frame(t_us, f, dir).unwrap();
        }
    }

    /// Queues the robot's frames for the gateway, those `twice` picks twice.
    fn queue_for_gateway(&mut self, frames: &[Frame], to_gw: &mut VecDeque<Frame>) {
        for f in frames {
            to_gw.push_back(*f);
            if self.twice.as_mut().is_some_and(|twice| twice(self.t_us, f)) {
                to_gw.push_back(*f);
            }
        }
    }

    /// Delivers frames both ways until nobody has anything more to say.
    fn exchange(&mut self, t_us: u64, from_robot: &TxFrames, from_gateway: &TxFrames) {
        let mut to_gw = VecDeque::new();
        self.queue_for_gateway(from_robot.as_slice(), &mut to_gw);
        let mut to_robot: VecDeque<Frame> = from_gateway.as_slice().iter().copied().collect();
        for f in from_gateway.as_slice() {
            self.sent.push((t_us, *f));
            self.log_frame(t_us, f, FrameDirection::Tx);
        }
        if !self.robot_heard {
            to_gw.clear();
        }
        let mut out = TxFrames::default();
        let mut rounds = 0;
        while !(to_gw.is_empty() && to_robot.is_empty()) {
            rounds += 1;
            assert!(rounds < 10_000, "the cores keep talking");
            if let Some(f) = to_robot.pop_front() {
                out.clear();
                self.robot.on_frame(t_us + 20, &f, &mut out);
                if self.robot_heard {
                    self.queue_for_gateway(out.as_slice(), &mut to_gw);
                }
            }
            if let Some(f) = to_gw.pop_front() {
                out.clear();
                if self.record {
                    self.inputs.push(GatewayInput::Frame(t_us + 50, f));
                }
                self.log_frame(t_us + 50, &f, FrameDirection::Rx);
                self.gateway.on_frame(t_us + 50, &f, &mut out);
                if let Some(t) = &mut self.telemetry {
                    t.take(&self.gateway);
                }
                for g in out.as_slice() {
                    self.sent.push((t_us + 50, *g));
                    self.log_frame(t_us + 50, g, FrameDirection::Tx);
                }
                to_robot.extend(out.as_slice().iter().copied());
            }
        }
    }

    /// One control period: the robot's sensors at its start, the gateway's tick at its middle
    /// (a CiA 402 gateway's SYNC), every answer at once, the plant's step at its end. Returns
    /// the gateway's frames of this period.
    pub(crate) fn cycle(&mut self) -> Vec<Frame> {
        let first = self.sent.len();
        let none = TxFrames::default();
        let mut rb = TxFrames::default();
        self.robot.sense(&mut rb).unwrap();
        self.exchange(self.t_us, &rb, &none);
        let mut gw = TxFrames::default();
        let tick = self.t_us + self.tick_phase_us;
        if self.record {
            self.inputs.push(GatewayInput::Tick(tick));
        }
        if let Some(l) = &mut self.log {
            l.tick(tick).unwrap();
        }
        self.gateway.on_tick(tick, &mut gw);
        self.exchange(tick, &none, &gw);
        self.robot.advance(self.t_us + self.period_us - 1);
        self.t_us += self.period_us;
        self.sent[first..].iter().map(|(_, f)| *f).collect()
    }
}
