//! The `wmr` profile: the project's own drive protocol (`can-dbc/wmr.dbc`). Each drive sends
//! an E2E-protected encoder frame (single-turn wheel angle, wheel speed) per cycle; one torque
//! command carries both wheels' torques and a mode (0 = zero torque, 1 = run). The drives'
//! alive counter advances control time. Values are at the wheel already: gear ratio and
//! direction do not apply. Safe stop is zero torque; the drives' own watchdog zeroes torque
//! when commands stop.

use super::{Command, DriveRx, Health, Wheel, WheelState};
use crate::can::gateway::TxFrames;
use crate::can::gateway::mapping::{AngleUnwrap, WmrSignals};
use crate::can::gateway::supervision::{Protected, RejectCounts};
use crate::can::protocol::{CodecError, Plan, PlanError};
use crate::can::{CanId, Frame};

/// The gateway's side of the `wmr` drives.
#[derive(Debug, Clone)]
pub struct WmrDrives {
    sig: WmrSignals,
    /// Right, left encoder inputs.
    enc: [Protected; 2],
    fresh: [bool; 2],
    unwrap: [AngleUnwrap; 2],
    last_counter: Option<u8>,
    torque_counter: u8,
    /// The DBC's torque range [N·m]: commands are saturated into it.
    limits: (f64, f64),
}

impl WmrDrives {
    pub fn new(plan: &Plan, scale: u32) -> Result<WmrDrives, PlanError> {
        let sig = WmrSignals::new(plan)?;
        let enc = [
            Protected::new(plan, "WMR_EncR", scale)?,
            Protected::new(plan, "WMR_EncL", scale)?,
        ];
        let t = sig.torque;
        let m = &plan.messages[t.msg];
        let (r, l) = (&m.signals[t.right], &m.signals[t.left]);
        let limits = (r.min.max(l.min), r.max.min(l.max));
        Ok(WmrDrives {
            sig,
            enc,
            fresh: [false; 2],
            unwrap: Default::default(),
            last_counter: None,
            torque_counter: 0,
            limits,
        })
    }

    pub fn rx_ids(&self, out: &mut Vec<CanId>) {
        out.extend(self.enc.iter().map(Protected::id));
    }

    pub fn on_frame(
        &mut self,
        plan: &Plan,
        t_us: u64,
        f: &Frame,
        counts: &mut RejectCounts,
        _out: &mut TxFrames,
    ) -> DriveRx {
        let Some(w) = Wheel::BOTH
            .into_iter()
            .find(|w| self.enc[w.index()].id() == f.id)
        else {
            return DriveRx::NotMine;
        };
        let i = w.index();
        match self.enc[i].check(plan, t_us, f, counts) {
            Ok(()) => {
                self.fresh[i] = true;
                DriveRx::Feedback(w)
            }
            Err(_) => DriveRx::Rejected(w),
        }
    }

    pub fn health(&self, now_us: u64) -> Health {
        let mut h = Health {
            ready: true,
            ..Health::default()
        };
        for w in Wheel::BOTH {
            let e = &self.enc[w.index()];
            if e.stale(now_us) {
                h.stale |= w.bit();
            }
            if e.invalid() {
                h.invalid |= w.bit();
            }
        }
        h
    }

    /// Both encoder frames of a new cycle: control time moves by the right drive's counter
    /// (an outage of 16 cycles or more loses a multiple of 16: the protocol has no timestamp).
    pub fn take_cycle(&mut self) -> Option<u64> {
        if !(self.fresh[0] && self.fresh[1]) {
            return None;
        }
        self.fresh = [false; 2];
        let c = self.enc[0].counter();
        let dk = self
            .last_counter
            .map_or(1, |last| u64::from((c.wrapping_sub(last) & 0x0F).max(1)));
        self.last_counter = Some(c);
        Some(dk)
    }

    pub fn wheels(&mut self) -> [WheelState; 2] {
        let mut out = [WheelState::default(); 2];
        for (i, o) in out.iter_mut().enumerate() {
            let e = self.sig.enc[i];
            let p = &self.enc[i];
            *o = WheelState {
                angle_rad: self.unwrap[i].update(p.value(e.angle)),
                speed_rad_s: p.value(e.speed),
            };
        }
        out
    }

    /// One torque frame: the law's torques saturated into the DBC range, or mode 0.
    pub fn command(
        &mut self,
        plan: &Plan,
        cmd: Command,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        let (lo, hi) = self.limits;
        let torque = match cmd {
            Command::Run([r, l]) => Some([r.clamp(lo, hi), l.clamp(lo, hi)]),
            Command::Zero | Command::Stop | Command::QuickStop => None,
        };
        let v = self.sig.torque_values(torque);
        let counter = self.torque_counter;
        self.torque_counter = (counter + 1) & 0x0F;
        let m = plan
            .messages
            .get(self.sig.torque.msg)
            .ok_or(CodecError::Length {
                expected: 0,
                got: 0,
            })?;
        out.push(m.encode_saturated(&v, counter)?);
        Ok(())
    }

    /// The wheel torques a command frame the gateway sent carries when it runs the law
    /// (mode 1); `None` for any other frame.
    pub fn run_torques(&self, plan: &Plan, f: &Frame) -> Option<[f64; 2]> {
        let t = self.sig.torque;
        let m = plan.messages.get(t.msg)?;
        let mut v = [0.0; crate::can::protocol::MAX_SIGNALS];
        if f.id != m.id || m.decode(f.bytes(), &mut v).is_err() || v[t.mode] != 1.0 {
            return None;
        }
        Some([v[t.right], v[t.left]])
    }

    pub fn resync(&mut self) {
        for e in &mut self.enc {
            e.resync();
        }
        self.fresh = [false; 2];
    }
}

/// What the robot node does wrong to its own drive frames this cycle (fault injection for the
/// tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FeedbackFaults {
    /// No feedback frame at all this cycle (counters still advance: frames were lost).
    pub drop: bool,
    pub bad_crc: bool,
    /// The alive counter does not advance.
    pub stale_counter: bool,
    pub bad_length: bool,
    /// A wheel speed beyond the DBC range (still encodable).
    pub out_of_range: bool,
}

/// The drive side of the `wmr` profile, as the robot node plays it: encoder frames out, the
/// torque command in, the drives' own watchdog (zero torque without a valid command within
/// the torque frame's timeout).
#[derive(Debug, Clone)]
pub struct WmrDriveSim {
    sig: WmrSignals,
    counters: [u8; 2],
    cmd: [f64; 2],
    last_cmd_us: Option<u64>,
    cmd_timeout_us: u64,
    cmd_counter: crate::can::protocol::CounterState,
    answered: bool,
    pub accepted: u64,
    pub rejected: u64,
}

impl WmrDriveSim {
    pub fn new(plan: &Plan, scale: u32) -> Result<WmrDriveSim, PlanError> {
        let sig = WmrSignals::new(plan)?;
        let period = plan.control_period_us();
        let timeout = u64::from(plan.messages[sig.torque.msg].timeout_us).max(period);
        Ok(WmrDriveSim {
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

    /// A torque command (any other frame is not for the drives).
    pub fn on_frame(&mut self, plan: &Plan, t_us: u64, f: &Frame) {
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
    pub fn applied(&self, now_us: u64) -> ([f64; 2], bool) {
        match self
            .last_cmd_us
            .filter(|&t| now_us.saturating_sub(t) <= self.cmd_timeout_us)
        {
            Some(_) => (self.cmd, false),
            None => ([0.0; 2], true),
        }
    }

    pub fn answered(&self) -> bool {
        self.answered
    }

    /// Both encoder frames of a cycle (left first: the right one closes the cycle).
    pub fn feedback(
        &mut self,
        plan: &Plan,
        m: &crate::model::Measurement,
        faults: FeedbackFaults,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        self.answered = false;
        let vals = self.sig.sensor_values(plan, m);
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
            let mut v = vals.enc[i];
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
