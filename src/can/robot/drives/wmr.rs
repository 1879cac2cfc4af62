//! The drive side of the `wmr` profile, as the robot node plays it: each drive's encoder frame
//! per cycle, the torque command in, and the drives' own watchdog.

use super::{Applied, CommandCounts, DriveEmulator, EmulatorSetup, FeedbackFaults};
use crate::can::profile::wmr::WmrDriveSignals;
use crate::can::profile::{DriveSetup, ProfileError, Wheel};
use crate::can::protocol::{CodecError, Plan, PlanError};
use crate::can::{Frame, TxFrames};
use crate::model::Measurement;

/// The drive side of the `wmr` profile, as the robot node plays it: encoder frames out, the
/// torque command in, the drives' own watchdog (zero torque without a valid command within
/// the torque frame's timeout).
#[derive(Debug, Clone)]
pub struct WmrEmulator {
    sig: WmrDriveSignals,
    counters: [u8; 2],
    cmd: [f64; 2],
    last_cmd_us: Option<u64>,
    cmd_timeout_us: u64,
    cmd_counter: crate::can::protocol::CounterState,
    answered: bool,
    /// Torque commands taken.
    pub accepted: u64,
    /// Torque commands refused.
    pub rejected: u64,
}

impl WmrEmulator {
    /// The wmr protocol's emulated drives on `plan`, bus time ×`scale`.
    pub fn new(plan: &Plan, scale: u32) -> Result<WmrEmulator, PlanError> {
        let sig = WmrDriveSignals::new(plan)?;
        let period = plan.control_period_us();
        let timeout = u64::from(plan.messages[sig.torque.msg].timeout_us).max(period);
        Ok(WmrEmulator {
            sig,
            counters: [0; 2],
            cmd: [0.0; 2],
            last_cmd_us: None,
            cmd_timeout_us: timeout * u64::from(scale.max(1)),
            cmd_counter: Default::default(),
            answered: false,
            accepted: 0,
            rejected: 0,
        })
    }
}

impl EmulatorSetup for WmrEmulator {
    fn build(setup: &DriveSetup<'_>) -> Result<WmrEmulator, ProfileError> {
        Ok(WmrEmulator::new(setup.plan, setup.scale)?)
    }
}

impl DriveEmulator for WmrEmulator {
    fn counts(&self) -> CommandCounts {
        CommandCounts {
            accepted: self.accepted,
            rejected: self.rejected,
        }
    }

    /// A torque command (any other frame is not for the drives).
    fn on_frame(&mut self, plan: &Plan, t_us: u64, f: &Frame, _out: &mut TxFrames) {
        let t = self.sig.torque;
        let Some(m) = plan.messages.get(t.msg) else {
            return;
        };
        if f.id != m.id {
            return;
        }
        let mut v = [0.0; crate::can::protocol::MAX_SIGNALS];
        let ok = m
            .decode_checked(f.bytes(), &mut v)
            .ok()
            .is_some_and(|c| self.cmd_counter.check(c).accepted());
        if !ok {
            self.rejected += 1;
            return;
        }
        self.accepted += 1;
        self.answered = true;
        self.last_cmd_us = Some(t_us);
        self.cmd = if v[t.mode] == 1.0 {
            [v[t.right], v[t.left]]
        } else {
            [0.0; 2]
        };
    }

    /// The wheel torques the drives apply at `now_us` [N·m]: the last command, or zero when
    /// none came within the timeout (then `true`: the watchdog zeroed them).
    fn applied(&mut self, now_us: u64) -> Applied {
        match self
            .last_cmd_us
            .filter(|&t| now_us.saturating_sub(t) <= self.cmd_timeout_us)
        {
            Some(_) => Applied {
                torque_nm: self.cmd,
                watchdog: false,
            },
            None => Applied {
                torque_nm: [0.0; 2],
                watchdog: true,
            },
        }
    }

    fn answered(&self) -> bool {
        self.answered
    }

    /// Both encoder frames of a cycle (left first: the right one closes the cycle).
    fn feedback(
        &mut self,
        plan: &Plan,
        m: &Measurement,
        faults: FeedbackFaults,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        self.answered = false;
        let vals = self.sig.encoder_values(plan, m);
        for w in [Wheel::Left, Wheel::Right] {
            let i = w.index();
            let counter = self.counters[i];
            if !faults.stale_counter || faults.drop {
                self.counters[i] = (counter + 1) & 0x0F;
            }
            if faults.drop {
                continue;
            }
            let e = self.sig.enc[i];
            let msg = &plan.messages[e.msg];
            let mut v = vals[i];
            if faults.out_of_range {
                v[e.speed] = 51.0; // beyond the DBC's ±50 rad/s, still encodable
            }
            let counter = if faults.stale_counter {
                counter.wrapping_sub(1) & 0x0F
            } else {
                counter
            };
            msg.saturate(&mut v);
            let mut f = msg.encode(&v, counter)?;
            if faults.bad_crc
                && let Some(b) = f.bytes_mut().first_mut()
            {
                *b ^= 0x5A;
            }
            if faults.bad_length {
                f.set_len(f.len().saturating_sub(1));
            }
            out.push(f);
        }
        Ok(())
    }
}
