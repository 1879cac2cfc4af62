//! `wmr replay`: feeds a gateway's candump log through the same state machine and law, and
//! checks that it reproduces the logged torque commands. Received frames go in at their logged
//! timestamps, bus-off and controller error frames as the faults the loop made of them, and
//! watchdog ticks at every control period in between, as the loop did. Compared: the law's
//! torques of every step, as the drive profile's command frames carry them, in order.

use std::path::Path;

use serde::Serialize;

use super::candump::{Entry, LogError, LogLine, read_log};
use crate::can::Frame;
use crate::can::gateway::{ConfigError, Fault, GatewayConfig, GatewayCore, TxFrames};
use crate::can::socket::BusError;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    pub rx_frames: u64,
    pub logged_run_torques: u64,
    pub replayed_run_torques: u64,
    pub matching: u64,
    /// Largest difference between a logged and a replayed torque [N·m].
    pub max_abs_diff_nm: f64,
    /// The first command that differs: its index, logged and replayed (τ_R, τ_L) [N·m].
    pub first_mismatch: Option<(u64, [f64; 2], [f64; 2])>,
}

impl ReplayReport {
    pub fn reproduced(&self) -> bool {
        self.logged_run_torques > 0
            && self.logged_run_torques == self.replayed_run_torques
            && self.matching == self.logged_run_torques
    }
}

/// Why a log could not be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Log(#[from] LogError),
}

/// Feeds the received lines through `core` as the loop did; returns the law torques of each
/// step it ran, and how many frames went in.
fn feed(core: &mut GatewayCore, lines: &[LogLine]) -> (Vec<[f64; 2]>, u64) {
    let period = core.period_us();
    let mut out = TxFrames::default();
    let mut replayed = Vec::new();
    let mut rx = 0;
    let mut next_tick: Option<u64> = None;
    for l in lines.iter().filter(|l| l.is_rx()) {
        let mut t = *next_tick.get_or_insert(l.t_us - l.t_us % period + period);
        while t <= l.t_us {
            out.clear();
            core.on_tick(t, &mut out);
            t += period;
        }
        next_tick = Some(t);
        out.clear();
        let before = core.steps_run;
        match l.entry {
            Entry::Data(f) => {
                rx += 1;
                core.on_frame(l.t_us, &f, &mut out);
            }
            Entry::Error(bits, data) => match BusError::from_logged(bits, &data) {
                Some(BusError::BusOff) => core.on_fault(l.t_us, Fault::BusOff, &mut out),
                Some(BusError::Controller) => core.on_fault(l.t_us, Fault::Controller, &mut out),
                _ => {}
            },
            Entry::Remote(_) => {}
        }
        if core.steps_run != before
            && let Some(t) = core.drives.run_torques(&core.plan, out.as_slice())
        {
            replayed.push(t);
        }
    }
    (replayed, rx)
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
            (true, Some(f)) => group.push(*f),
            (false, _) => flush(&mut group),
            _ => {}
        }
    }
    flush(&mut group);
    torques
}

pub fn replay(log: &Path, config: &Path, time_scale: u32) -> Result<ReplayReport, ReplayError> {
    let lines = read_log(log)?;
    let loaded = GatewayConfig::load(config)?;
    let mut core = loaded.core(0, time_scale)?;
    let logged = logged(&core, &lines);
    let (replayed, rx_frames) = feed(&mut core, &lines);
    let mut report = ReplayReport {
        rx_frames,
        logged_run_torques: logged.len() as u64,
        replayed_run_torques: replayed.len() as u64,
        matching: 0,
        max_abs_diff_nm: 0.0,
        first_mismatch: None,
    };
    for (i, (a, b)) in logged.iter().zip(&replayed).enumerate() {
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
