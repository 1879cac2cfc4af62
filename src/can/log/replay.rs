//! `wmr replay`: feeds a gateway's candump log through the same state machine and law, and
//! checks that it reproduces the logged torque commands. Received frames go in at their logged
//! timestamps and watchdog ticks at every control period in between, as the loop did; the
//! commands compared are the law's (mode = run) torques, signal by signal in raw units, in order.

use std::path::Path;

use crate::can::gateway::{GatewayConfig, TxFrames};
use crate::can::log::{Direction, parse_line};
use crate::can::protocol::MAX_SIGNALS;

#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    pub rx_frames: u64,
    pub logged_run_torques: u64,
    pub replayed_run_torques: u64,
    pub matching: u64,
    /// Largest difference between a logged and a replayed torque [N·m].
    pub max_abs_diff_nm: f64,
    pub first_mismatch: Option<(u64, [f64; 2], [f64; 2])>,
}

impl ReplayReport {
    pub fn reproduced(&self) -> bool {
        self.logged_run_torques > 0
            && self.logged_run_torques == self.replayed_run_torques
            && self.matching == self.logged_run_torques
    }
}

pub fn replay(log: &Path, config: &Path, time_scale: u32) -> Result<ReplayReport, String> {
    let text = std::fs::read_to_string(log)
        .map_err(|e| format!("cannot read `{}`: {e}", log.display()))?;
    let (cfg, scenario, plan) = GatewayConfig::load(config)?;
    let mut core = cfg.core(&scenario, plan, 0, time_scale)?;
    let tm = core.map.torque;
    let torque_id = core.plan.messages[tm.message].id;
    let period = core.period_us();
    let mut logged = Vec::new();
    let mut replayed = Vec::new();
    let mut out = TxFrames::default();
    let mut values = [0.0; MAX_SIGNALS];
    let mut rx = 0;
    let mut next_tick: Option<u64> = None;
    let mut run_torque =
        |f: &crate::can::Frame, into: &mut Vec<[f64; 2]>, plan: &crate::can::protocol::Plan| {
            if f.id == torque_id
                && plan.messages[tm.message]
                    .decode(f.bytes(), &mut values)
                    .is_ok()
                && values[tm.mode] == 1.0
            {
                into.push([values[tm.right], values[tm.left]]);
            }
        };
    for line in text.lines() {
        let Some(l) = parse_line(line) else { continue };
        match l.dir {
            Some(Direction::Tx) => run_torque(&l.frame, &mut logged, &core.plan),
            _ => {
                if l.frame.id & 0x2000_0000 != 0 {
                    continue;
                }
                let t0 = *next_tick.get_or_insert(l.t_us - l.t_us % period + period);
                let mut t = t0;
                while t <= l.t_us {
                    out.clear();
                    core.on_tick(t, &mut out);
                    t += period;
                }
                next_tick = Some(t);
                rx += 1;
                out.clear();
                core.on_frame(l.t_us, &l.frame, &mut out);
                for f in out.as_slice() {
                    run_torque(f, &mut replayed, &core.plan);
                }
            }
        }
    }
    let mut report = ReplayReport {
        rx_frames: rx,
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
