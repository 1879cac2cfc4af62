//! The `wmr` profile: the project's own drive protocol (`can-dbc/wmr.dbc`). Each drive sends
//! an E2E-protected encoder frame (single-turn wheel angle, wheel speed) per cycle; one torque
//! command carries both wheels' torques and a mode (0 = zero torque, 1 = run). The drives'
//! alive counter advances control time. Values are at the wheel already: gear ratio and
//! direction do not apply. Safe stop is zero torque; the drives' own watchdog zeroes torque
//! when commands stop.

mod signals;

pub use signals::{EncoderSignals, TorqueSignals, WmrDriveSignals};

use super::{
    Command, DriveProfile, DriveRx, DriveSetup, Health, PositionLsb, ProfileError, ProfileSetup,
    Wheel, WheelState, Wheels,
};
use crate::can::protocol::{AngleUnwrap, BusLoad, CodecError, Plan, PlanError};
use crate::can::supervision::{Protected, RejectCounts};
use crate::can::{CanId, Frame, TxFrames};

/// The gateway's side of the `wmr` drives.
#[derive(Debug, Clone)]
pub struct WmrDrives {
    sig: WmrDriveSignals,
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
    /// The gateway side of the wmr protocol's drives on `plan`, timeouts ×`scale`.
    pub fn new(plan: &Plan, scale: u32) -> Result<WmrDrives, PlanError> {
        let sig = WmrDriveSignals::new(plan)?;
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
}

impl ProfileSetup for WmrDrives {
    fn build(setup: &DriveSetup<'_>) -> Result<WmrDrives, ProfileError> {
        Ok(WmrDrives::new(setup.plan, setup.scale)?)
    }

    fn bus_load(plan: &Plan, _wheels: &Wheels) -> Result<BusLoad, ProfileError> {
        Ok(BusLoad::of(plan))
    }

    /// The encoder frames' single-turn angle signals.
    fn position_lsb(plan: &Plan, _wheels: &Wheels) -> Result<[Option<PositionLsb>; 2], PlanError> {
        let lsb = |msg: &str, sig: &str| -> Result<Option<PositionLsb>, PlanError> {
            let m = &plan.messages[plan.message(msg)?];
            Ok(Some(PositionLsb {
                source: format!("{msg}.{sig}"),
                lsb_rad: m.signals[m.signal(sig)?].factor.abs(),
            }))
        };
        Ok([
            lsb("WMR_EncR", "EncR_Angle")?,
            lsb("WMR_EncL", "EncL_Angle")?,
        ])
    }
}

impl DriveProfile for WmrDrives {
    fn name(&self) -> &'static str {
        "wmr"
    }

    fn rx_ids(&self, out: &mut Vec<CanId>) {
        out.extend(self.enc.iter().map(Protected::id));
    }

    fn on_frame(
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

    fn health(&self, now_us: u64) -> Health {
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
    fn take_cycle(&mut self) -> Option<u64> {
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

    fn wheels(&mut self) -> [WheelState; 2] {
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
    fn command(
        &mut self,
        plan: &Plan,
        cmd: Command,
        _now_us: u64,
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

    /// The torques of the frame with mode 1 (run).
    fn run_torques(&self, plan: &Plan, frames: &[Frame]) -> Option<[f64; 2]> {
        frames.iter().find_map(|f| self.run_torques_of(plan, f))
    }

    fn resync(&mut self) {
        for e in &mut self.enc {
            e.resync();
        }
        self.fresh = [false; 2];
    }
}

impl WmrDrives {
    /// The wheel torques a command frame the gateway sent carries when it runs the law
    /// (mode 1); `None` for any other frame.
    fn run_torques_of(&self, plan: &Plan, f: &Frame) -> Option<[f64; 2]> {
        let t = self.sig.torque;
        let m = plan.messages.get(t.msg)?;
        let mut v = [0.0; crate::can::protocol::MAX_SIGNALS];
        if f.id != m.id || m.decode(f.bytes(), &mut v).is_err() || v[t.mode] != 1.0 {
            return None;
        }
        Some([v[t.right], v[t.left]])
    }
}
