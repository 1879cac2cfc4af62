//! The robot node's SocketCAN loop around its pure core: on absolute deadlines every control
//! period it integrates the plant over the period just past with the torques the drives apply
//! (zero-order hold, as the native simulator), then sends what the sensors read; in between it
//! hands every received frame to the core and sends what the core answers. With `lockstep`,
//! the plant steps as soon as the command answering the last feedback arrives, so a closed
//! loop's result does not depend on how fast the machine is; with ODrive drives its cycles
//! never come faster than real time (one unscaled control period of wall time apart at least),
//! as a real drive's: the `odrive` profile takes an estimate within half a cycle of the last
//! for a repeat.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::core::{RobotCore, RobotReport, RobotSetupError};
use super::faults::{FaultParseError, FaultPlan};
use crate::can::TxFrames;
use crate::can::drives::EmulatedDrives;
use crate::can::drives::ProfileKind;
use crate::can::log::{FrameDirection, LogWriter};
use crate::can::profile::{DriveSetup, ProfileError, SyncProducer, Wheels};
use crate::can::protocol::{CodecError, Plan};
use crate::can::socket::{Bus, Rx, now_us, sleep_until_us};
use crate::config::Scenario;

/// Command-line options of a robot node run.
#[derive(Debug, Clone, Default)]
pub struct RobotOptions {
    /// The SocketCAN interface.
    pub iface: String,
    /// Faults to inject, each `KIND@START_MS+COUNT` ([`FaultPlan::parse`]).
    pub faults: Vec<String>,
    /// Stop after this long of simulated time \[s\] (default: the scenario's duration).
    pub duration_s: Option<f64>,
    /// Write every frame sent and received to this candump log.
    pub log: Option<PathBuf>,
    /// Write the true trajectory (t, x, y, θ, applied τ) as CSV here.
    pub trace: Option<PathBuf>,
    /// Wall-clock slow-down of the bus (1 = real time).
    pub time_scale: u32,
    /// Step the plant as soon as the command answering the last sensor frames arrives (or
    /// its timeout passes) instead of on the wall clock: a closed loop whose result does not
    /// depend on how fast the machine is (tests in an emulator).
    pub lockstep: bool,
    /// The drives' protocol and the wheels' drives (as in the gateway's config).
    pub profile: ProfileKind,
    /// The wheels' drives.
    pub wheels: Wheels,
    /// CANopen: `external` = this node produces SYNC (the gateway then does not).
    pub sync: SyncProducer,
    /// Also the bus's planner: the scenario's target streamed as `WMR_Target` and
    /// `WMR_TargetMotion` (for a gateway whose config says `target = "bus"`).
    pub planner: bool,
}

/// Why the robot node could not run.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A fault option does not parse.
    #[error(transparent)]
    Fault(#[from] FaultParseError),
    /// The drive profile cannot work.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// The scenario cannot run on this bus.
    #[error(transparent)]
    Setup(#[from] RobotSetupError),
    /// The interface cannot be opened.
    #[error("cannot open `{iface}`: {source}")]
    Open {
        /// The interface.
        iface: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The log or the trace cannot be written.
    #[error("cannot write `{path}`: {source}")]
    Write {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A sensor frame cannot be encoded.
    #[error("a sensor frame cannot be encoded at t = {t_s} s: {source}")]
    Encode {
        /// The plant's time \[s\].
        t_s: f64,
        /// The cause.
        #[source]
        source: CodecError,
    },
}

struct Io {
    bus: Bus,
    log: Option<LogWriter>,
    out: TxFrames,
}

impl Io {
    fn send(&mut self) {
        for f in self.out.as_slice() {
            if self.bus.send(f).is_ok()
                && let Some(l) = &mut self.log
            {
                let _ = l.frame(now_us(), f, FrameDirection::Tx);
            }
        }
        self.out.clear();
    }

    /// Hands frames to the core until `deadline_us` (or, with `until_answered`, until the
    /// drives got their command).
    fn collect(&mut self, core: &mut RobotCore, deadline_us: u64, until_answered: bool) {
        loop {
            if until_answered && core.answered() {
                return;
            }
            match self.bus.recv_until(deadline_us) {
                Ok(Rx::Frame(t, f)) => {
                    if let Some(l) = &mut self.log {
                        let _ = l.frame(t, &f, FrameDirection::Rx);
                    }
                    core.on_frame(t, &f, &mut self.out);
                    self.send();
                }
                Ok(Rx::Error(..)) => {}
                Ok(Rx::Deadline) => return,
                Err(_) => {
                    // Link down: keep time; the drives apply zero torque by their watchdog.
                    sleep_until_us(deadline_us);
                    return;
                }
            }
        }
    }
}

/// Runs the robot node: the plant of `scenario` behind emulated drives and sensors on the
/// bus, for the duration (`opts.duration_s`, default the scenario's); its report.
pub fn run_robot(
    scenario: &Scenario,
    plan: &Plan,
    opts: &RobotOptions,
) -> Result<RobotReport, RobotError> {
    let control_period_us = plan.control_period_us();
    let period_us = control_period_us * u64::from(opts.time_scale.max(1));
    let faults = opts
        .faults
        .iter()
        .map(|f| FaultPlan::parse(f, control_period_us))
        .collect::<Result<Vec<_>, _>>()?;
    let setup = DriveSetup::new(plan, &opts.wheels)
        .scaled(opts.time_scale)
        .with_sync(opts.sync);
    let drives = EmulatedDrives::new(opts.profile, &setup)?;
    let mut core = RobotCore::new(scenario, plan.clone(), drives, faults, opts.time_scale)?;
    if opts.planner {
        core.stream_target(scenario.target.clone())
            .map_err(ProfileError::from)?;
    }
    let bus = Bus::open(&opts.iface).map_err(|source| RobotError::Open {
        iface: opts.iface.clone(),
        source,
    })?;
    let log = match &opts.log {
        Some(p) => Some(
            LogWriter::create(p, &opts.iface).map_err(|source| RobotError::Write {
                path: p.clone(),
                source,
            })?,
        ),
        None => None,
    };
    let mut io = Io {
        bus,
        log,
        out: TxFrames::default(),
    };
    let duration = opts.duration_s.unwrap_or(scenario.duration_s);
    let steps = (duration / plan.control_period_s()).round() as u64;
    let mut trace = String::new();
    let t0 = now_us() + 20_000;
    if !opts.lockstep {
        sleep_until_us(t0);
    }
    // The plant runs `steps` periods once the drives are enabled (they may take a few cycles
    // to arm); `k` counts the periods on the bus.
    let mut k = 0u64;
    // When the last cycle's frames had all gone out.
    let mut last_sent_us = 0u64;
    loop {
        if k > 0 {
            core.advance(now_us());
            if opts.trace.is_some() {
                let s = core.plant_state();
                let [tr, tl] = core.applied();
                let _ = writeln!(
                    trace,
                    "{:.3},{},{},{},{tr},{tl}",
                    core.t_s(),
                    s.pose.x_m,
                    s.pose.y_m,
                    s.pose.theta_rad
                );
            }
        }
        // Drives that never arm (no gateway) leave the robot standing: give up after 30 s of
        // bus time more than the run needs.
        if core.cycles() >= steps || k >= steps + 30_000_000 / control_period_us.max(1) {
            break;
        }
        if opts.lockstep {
            // Paced drives (ODrive's: the gateway tells a repeated estimate by its time, within
            // half a cycle of the axis' last) no faster than real time: a frame of this cycle goes out
            // a period or more after the last cycle's last (what comes meanwhile is read past
            // below). A busy wait, at most a period: a sleep that short overshoots by
            // milliseconds in an emulated guest (the ODrive vcan loop took 453 s instead of
            // 48). The other profiles tell a repeat by a counter or the SYNC: they step as fast
            // as the gateway answers, and leave the guest's CPU to the others.
            let due_us = last_sent_us.saturating_add(control_period_us);
            while core.paced() && now_us() < due_us {
                std::hint::spin_loop();
            }
            // Whatever is queued answers earlier cycles: read it past (counters still see
            // it), so the next command is the answer to this cycle.
            io.collect(&mut core, 0, false);
        }
        core.sense(&mut io.out)
            .map_err(|source| RobotError::Encode {
                t_s: core.t_s(),
                source,
            })?;
        io.send();
        last_sent_us = now_us();
        let deadline = if opts.lockstep {
            now_us() + 1_000_000
        } else {
            t0 + (k + 1) * period_us
        };
        io.collect(&mut core, deadline, opts.lockstep);
        k += 1;
    }
    if let Some(l) = &mut io.log {
        let _ = l.flush();
    }
    if let Some(p) = &opts.trace {
        std::fs::write(
            p,
            format!("t_s,x_m,y_m,theta_rad,tau_r_nm,tau_l_nm\n{trace}"),
        )
        .map_err(|source| RobotError::Write {
            path: p.clone(),
            source,
        })?;
    }
    Ok(core.report())
}
