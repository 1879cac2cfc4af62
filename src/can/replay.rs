//! `wmr replay`: feeds a gateway's candump log through the same state machine and law, and
//! checks that it reproduces the logged torque commands. Received frames go in at their logged
//! timestamps, bus-off and controller error frames as the faults the loop made of them, and the
//! watchdog ticks where the log has them (the gateway logs each one). A log without tick lines
//! (an older gateway's, or a plain candump) gets ticks at whole control periods in between,
//! which reproduces a run only where no tick-driven step (a CiA 402 start-up's SDOs, ODrive's
//! arming) depended on the tick's phase. Time jumps (a gap of more than [`JUMP_PERIODS`]
//! periods, a step back) are reported, and never ticked through. Compared: the law's torques
//! of every step, as the drive profile's command frames carry them, in order.

use std::path::Path;

use serde::Serialize;

use crate::can::Frame;
use crate::can::gateway::{
    ConfigError, Fault, GatewayConfig, GatewayCore, TelemetryRequest, TelemetryStream, TxFrames,
    WhenFull,
};
use crate::can::log::{Entry, LogError, LogLine, read_log};
use crate::can::profile::DriveProfile;
use crate::can::socket::BusError;

/// What a replay found: the logged torques against those the replayed gateway computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// Frames the log says were received.
    pub rx_frames: u64,
    /// Torque frames the log holds from the Run state.
    pub logged_run_torques: u64,
    /// Those the replay sent.
    pub replayed_run_torques: u64,
    /// How many of them are the logged ones to the bit.
    pub matching: u64,
    /// Largest difference between a logged and a replayed torque [N·m].
    pub max_abs_diff_nm: f64,
    /// The first command that differs: its index, logged and replayed (τ_R, τ_L) [N·m].
    pub first_mismatch: Option<(u64, [f64; 2], [f64; 2])>,
    /// Tick lines in the log (0: ticks were made at whole periods).
    pub ticks_logged: u64,
    /// Where the log's time stamps jump.
    pub time_jumps: TimeJumps,
}

/// A gap between two lines longer than this many control periods is a time jump.
pub const JUMP_PERIODS: u64 = 1000;

/// Where the log's time stamps jump.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TimeJumps {
    /// Gaps of more than [`JUMP_PERIODS`] control periods between consecutive lines.
    pub forward: u64,
    /// Lines stamped more than [`JUMP_PERIODS`] control periods before the line before them.
    pub backward: u64,
    /// The largest such gap or step back \[µs\].
    pub largest_us: u64,
}

impl TimeJumps {
    fn see(&mut self, prev_us: Option<u64>, t_us: u64, period_us: u64) {
        let Some(p) = prev_us else { return };
        // Lines are in the order the gateway handled them: a received frame's kernel stamp can
        // be a little earlier than the line before it (a stall), which is no jump.
        let limit = JUMP_PERIODS.saturating_mul(period_us);
        let gap = if t_us < p && p - t_us > limit {
            self.backward += 1;
            p - t_us
        } else if t_us > p && t_us - p > limit {
            self.forward += 1;
            t_us - p
        } else {
            return;
        };
        self.largest_us = self.largest_us.max(gap);
    }

    /// Whether the log has a jump.
    pub fn any(&self) -> bool {
        self.forward + self.backward > 0
    }
}

impl ReplayReport {
    /// Whether the replay sent every logged torque, each to the bit.
    pub fn reproduced(&self) -> bool {
        self.logged_run_torques > 0
            && self.logged_run_torques == self.replayed_run_torques
            && self.matching == self.logged_run_torques
    }
}

/// Why a log could not be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The config cannot run a gateway.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The log cannot be read.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The telemetry cannot be written.
    #[error(transparent)]
    Telemetry(#[from] crate::record::TelemetryFileError),
}

/// What feeding a log gave.
struct Fed {
    torques: Vec<[f64; 2]>,
    rx: u64,
    ticks_logged: u64,
    jumps: TimeJumps,
}

/// Feeds the log's received lines and ticks through `core` as the loop did; returns the law
/// torques of each step it ran.
fn feed(
    core: &mut GatewayCore,
    lines: &[LogLine],
    mut telemetry: Option<&mut TelemetryStream>,
) -> Fed {
    let period = core.period_us().max(1);
    let ticks_logged = lines.iter().filter(|l| l.entry == Entry::Tick).count() as u64;
    let mut fed = Fed {
        torques: Vec::new(),
        rx: 0,
        ticks_logged,
        jumps: TimeJumps::default(),
    };
    let mut out = TxFrames::default();
    let mut next_tick: Option<u64> = None;
    let mut prev_us = None;
    for l in lines {
        fed.jumps.see(prev_us, l.t_us, period);
        prev_us = Some(l.t_us);
        if l.entry == Entry::Tick {
            out.clear();
            core.on_tick(l.t_us, &mut out);
            continue;
        }
        if !l.is_rx() {
            continue;
        }
        if ticks_logged == 0 {
            whole_period_ticks(core, &mut next_tick, l.t_us, &mut out);
        }
        out.clear();
        let before = core.steps_run;
        match l.entry {
            Entry::Data(f) => {
                fed.rx += 1;
                core.on_frame(l.t_us, &f, &mut out);
            }
            Entry::Error(bits, data) => match BusError::from_logged(bits, &data) {
                Some(BusError::BusOff) => core.on_fault(l.t_us, Fault::BusOff, &mut out),
                Some(BusError::Controller) => core.on_fault(l.t_us, Fault::Controller, &mut out),
                _ => {}
            },
            Entry::Remote(_) | Entry::Tick => {}
        }
        if core.steps_run != before
            && let Some(t) = core.drives.run_torques(&core.plan, out.as_slice())
        {
            fed.torques.push(t);
        }
        if let Some(t) = telemetry.as_deref_mut() {
            t.take(core);
        }
    }
    fed
}

/// For a log without ticks: the ticks at whole periods up to `t_us`; across a forward time
/// jump only the last [`JUMP_PERIODS`] of them (every input is stale by then), after a step
/// back none until time has caught up.
fn whole_period_ticks(
    core: &mut GatewayCore,
    next_tick: &mut Option<u64>,
    t_us: u64,
    out: &mut TxFrames,
) {
    let period = core.period_us().max(1);
    let mut t = *next_tick.get_or_insert((t_us - t_us % period).saturating_add(period));
    let behind = t_us.saturating_sub(t) / period;
    if behind > JUMP_PERIODS {
        t += (behind - JUMP_PERIODS) * period;
    }
    while t <= t_us {
        out.clear();
        core.on_tick(t, out);
        match t.checked_add(period) {
            Some(n) => t = n,
            None => break,
        }
    }
    *next_tick = Some(t.max(t_us.saturating_add(1)));
}

/// The law torques the gateway logged: the frames it sent after each frame it received
/// (its answer, and whatever a tick sent before the next one), in order.
fn logged(core: &GatewayCore, lines: &[LogLine]) -> Vec<[f64; 2]> {
    let mut torques = Vec::new();
    let mut group: Vec<Frame> = Vec::new();
    let mut flush = |group: &mut Vec<Frame>| {
        if let Some(t) = core.drives.run_torques(&core.plan, group) {
            torques.push(t);
        }
        group.clear();
    };
    for l in lines {
        match (l.is_tx(), l.frame()) {
            (true, Some(f)) if l.entry != Entry::Tick => {
                // A second frame on an id already in the group is another command (the safe
                // stop right after the last step's torques, with no frame received between).
                if group.iter().any(|g| g.id == f.id) {
                    flush(&mut group);
                }
                group.push(*f);
            }
            _ if l.entry == Entry::Tick || l.is_rx() => flush(&mut group),
            _ => {}
        }
    }
    flush(&mut group);
    torques
}

/// Replays `log` through the gateway `config` describes; with `telemetry`, writes the steps
/// the replayed law ran there as MCAP (and its Foxglove layout beside it), as the gateway's
/// `--telemetry` does on the bus.
pub fn replay(
    log: &Path,
    config: &Path,
    time_scale: u32,
    telemetry: Option<&TelemetryRequest>,
) -> Result<ReplayReport, ReplayError> {
    let lines = read_log(log)?;
    let loaded = GatewayConfig::load(config)?;
    // No records kept: the telemetry is streamed, as the live gateway's, a log of any length
    // whole.
    let mut core = loaded.core(0, time_scale)?;
    let logged = logged(&core, &lines);
    let mut stream = telemetry
        .map(|t| TelemetryStream::start(&core, t, WhenFull::Wait))
        .transpose()?;
    let fed = feed(&mut core, &lines, stream.as_mut());
    if let Some(s) = stream {
        s.finish()?;
    }
    let mut report = ReplayReport {
        rx_frames: fed.rx,
        logged_run_torques: logged.len() as u64,
        replayed_run_torques: fed.torques.len() as u64,
        matching: 0,
        max_abs_diff_nm: 0.0,
        first_mismatch: None,
        ticks_logged: fed.ticks_logged,
        time_jumps: fed.jumps,
    };
    for (i, (a, b)) in logged.iter().zip(&fed.torques).enumerate() {
        let d = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
        report.max_abs_diff_nm = report.max_abs_diff_nm.max(d);
        if a == b {
            report.matching += 1;
        } else if report.first_mismatch.is_none() {
            report.first_mismatch = Some((i as u64, *a, *b));
        }
    }
    Ok(report)
}
