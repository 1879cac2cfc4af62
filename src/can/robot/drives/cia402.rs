//! One emulated CiA 402 drive, as the robot node plays two of them: its object dictionary is
//! the EDS's (`$NODEID` resolved), served over expedited SDO with CiA 301's abort codes; NMT
//! (boot-up, pre-operational, operational, stopped, resets), heartbeat producer (0x1017),
//! PDOs by their mapping and transmission type (RPDO applied on arrival, TPDOs on SYNC), the
//! 402 power state machine on the controlword, EMCY on a fault, and the RPDO event timer
//! (0x1400:05) as its deadline: operation enabled without a command for that long is a fault
//! (EMCY 0x8250).
//!
//! Quick stop: the option codes it supports (0x605A; a write of another value is aborted with
//! 0x06090030, value range) are 2 (quick stop ramp, then switch on disabled) and 6 (quick stop
//! ramp, then stay in quick stop active, left by enable operation; with 2 enable operation
//! does not leave quick stop active, CiA 402's transition 16 being for 5..=8 only). The ramp:
//! a velocity reference from the motor's speed at the quick stop down to zero at the quick
//! stop deceleration (0x6085, increments/s²), followed by the drive's velocity loop
//! ([`QS_VELOCITY_GAIN`]) within the max torque (0x6072); standstill is the reference at zero
//! and the speed below [`STANDSTILL_INC_S`]. (CiA 402 leaves a torque-mode drive's quick stop
//! to the manufacturer: this one brakes the motor, as a drive that switches its torque loop
//! under a velocity loop does; one that only ramps its torque to zero would let the robot
//! coast.)

use super::{Applied, CommandCounts, DriveEmulator, EmulatorSetup, FeedbackFaults};
use crate::can::profile::cia402::eds::{self, DataType, EdsError, Entry};
use crate::can::profile::cia402::pdo::{Mapped, Mapping, signed};
use crate::can::profile::cia402::sdo::{Address, Request, Response, abort};
use crate::can::profile::cia402::state::State;
use crate::can::profile::cia402::{
    COB_NMT, COB_SYNC, CST_MODE, Cobs, EMCY_NO_ERROR, EMCY_RPDO_TIMEOUT, NMT_BOOT_UP,
    NMT_OPERATIONAL, NMT_PRE_OPERATIONAL, NMT_RESET_COMMUNICATION, NMT_RESET_NODE, NMT_START,
    NMT_STATE_PRE_OPERATIONAL, NMT_STOP, NMT_STOPPED,
};
use crate::can::profile::cia402::{DRIVE_EDS, EMCY_GENERIC};
use crate::can::profile::{DriveSetup, ProfileError, SyncProducer, Wheel, WheelConfig};
use crate::can::protocol::{CodecError, Plan};
use crate::can::{CanId, Frame, TxFrames};
use crate::model::Measurement;

/// The emulated drive's velocity loop in a quick stop: per mille of the rated torque per
/// 10⁶ increments/s of speed error. Tuned for the project's reference robot (16384
/// increments per motor turn, gear 15: about 20 N·m at the wheel per rad/s, a time constant
/// of a few ms with the robot's inertia per wheel, inside the 1 ms loop's stability, and a
/// proportional loop's standstill error under the scenario's 0.5 N·m disturbance of about
/// 0.025 rad/s).
pub const QS_VELOCITY_GAIN: f64 = 34000.0;
/// Standstill: the motor below this speed [increments/s] (0.1 % of a turn per second per
/// increment count… about 0.026 rad/s at the wheel with the reference gearing).
pub const STANDSTILL_INC_S: f64 = 1000.0;
/// The quick stop option codes this drive supports.
pub const QUICK_STOP_OPTIONS: [i16; 2] = [2, 6];

/// One drive.
#[derive(Debug, Clone)]
pub struct Drive {
    cobs: Cobs,
    defaults: Vec<Entry>,
    od: Vec<Entry>,
    nmt: u8,
    state: State,
    last_cw: u16,
    booted: bool,
    since_heartbeat: u64,
    period_us: u64,
    scale: u64,
    wheel: WheelConfig,
    last_rpdo_us: Option<u64>,
    rpdo_since_sync: bool,
    syncs: u64,
    emcy: Option<u16>,
    /// A fault's cause is present (injected); a reset does not clear the fault while it is.
    fault_cause: bool,
    /// In a quick stop: the ramp's velocity reference [increments/s].
    qs_ref_inc_s: Option<f64>,
    /// SDO requests answered.
    pub sdo_requests: u64,
    /// RPDOs (torque commands) received.
    pub rpdos: u64,
}

fn find(od: &[Entry], index: u16, sub: u8) -> Option<usize> {
    od.iter().position(|e| e.index == index && e.sub == sub)
}

impl Drive {
    /// A drive at `node_id` with the EDS `eds`; its rated torque (0x6076) is the wheel
    /// config's when it gives one.
    pub fn new(
        eds_text: &str,
        wheel: &WheelConfig,
        period_us: u64,
        scale: u32,
    ) -> Result<Drive, EdsError> {
        let mut defaults = eds::parse(eds_text, wheel.node_id)?;
        if let (Some(rated), Some(i)) = (wheel.rated_torque_nm, find(&defaults, 0x6076, 0)) {
            defaults[i].value = (rated * 1000.0).round() as u32;
        }
        Ok(Drive {
            cobs: Cobs::of(wheel.node_id),
            od: defaults.clone(),
            defaults,
            nmt: NMT_BOOT_UP,
            state: State::SwitchOnDisabled,
            last_cw: 0,
            booted: false,
            since_heartbeat: 0,
            period_us: period_us.max(1),
            scale: u64::from(scale.max(1)),
            wheel: *wheel,
            last_rpdo_us: None,
            rpdo_since_sync: false,
            syncs: 0,
            emcy: None,
            fault_cause: false,
            qs_ref_inc_s: None,
            sdo_requests: 0,
            rpdos: 0,
        })
    }

    fn get(&self, index: u16, sub: u8) -> u32 {
        find(&self.od, index, sub).map_or(0, |i| self.od[i].value)
    }

    fn set(&mut self, index: u16, sub: u8, value: u32) {
        if let Some(i) = find(&self.od, index, sub) {
            self.od[i].value = value;
        }
    }

    /// The drive's CiA 402 state now.
    pub fn state(&self) -> State {
        self.state
    }

    /// The drive's NMT state (its heartbeat byte).
    pub fn nmt(&self) -> u8 {
        self.nmt
    }

    /// Accepts torque: operation enabled in cyclic synchronous torque mode.
    pub fn enabled(&self) -> bool {
        self.state == State::OperationEnabled && self.get(0x6061, 0) as u8 as i8 == CST_MODE
    }

    /// Got its RPDO since the last SYNC (the answer to its TPDOs, in lockstep).
    pub fn answered(&self) -> bool {
        self.rpdo_since_sync
    }

    fn statusword(&self) -> u16 {
        self.state.statusword()
    }

    fn set_state(&mut self, s: State) {
        if s == State::QuickStopActive && self.state != s {
            self.qs_ref_inc_s = Some(self.velocity_inc_s());
        } else if s != State::QuickStopActive {
            self.qs_ref_inc_s = None;
        }
        self.state = s;
        self.set(0x6041, 0, u32::from(self.statusword()));
    }

    /// The quick stop option code (0x605A) in force.
    pub fn quick_stop_option(&self) -> i16 {
        self.get(0x605A, 0) as u16 as i16
    }

    fn velocity_inc_s(&self) -> f64 {
        f64::from(self.get(0x606C, 0) as i32)
    }

    fn on_controlword(&mut self, cw: u16) {
        let mut next = self.state.on_controlword(cw, self.last_cw);
        self.last_cw = cw;
        if self.state == State::QuickStopActive
            && next == State::OperationEnabled
            && !(5..=8).contains(&self.quick_stop_option())
        {
            next = State::QuickStopActive; // transition 16 is for option codes 5..=8 only
        }
        if self.state == State::Fault && next != State::Fault {
            if self.fault_cause {
                return; // the cause is still there: the reset does not take
            }
            self.emcy = Some(EMCY_NO_ERROR); // error reset
            self.set(0x603F, 0, 0);
            self.set(0x1001, 0, 0);
        }
        self.set_state(next);
    }

    /// A fault (its cause present until `clear_fault_cause`): EMCY `code`, state FAULT.
    pub fn fault(&mut self, code: u16) {
        self.fault_cause = true;
        self.raise(code);
    }

    fn raise(&mut self, code: u16) {
        if self.state != State::Fault {
            self.emcy = Some(code);
            self.set(0x603F, 0, u32::from(code));
            self.set(0x1001, 0, 0x01);
            self.set_state(State::Fault);
        }
    }

    /// Removes an injected fault's cause (a reset then clears the fault).
    pub fn clear_fault_cause(&mut self) {
        self.fault_cause = false;
    }

    fn reset(&mut self, communication_only: bool) {
        for (e, d) in self.od.iter_mut().zip(&self.defaults) {
            if !communication_only || (0x1000..0x2000).contains(&e.index) {
                e.value = d.value;
            }
        }
        if !communication_only {
            self.set_state(State::SwitchOnDisabled);
        }
        self.nmt = NMT_BOOT_UP;
        self.booted = false;
    }

    fn sdo(&mut self, req: Request) -> Response {
        match req {
            Request::Upload { at } => match self.entry(at) {
                Err(code) => Response::Aborted { at, code },
                Ok(e) if !e.readable => Response::Aborted {
                    at,
                    code: abort::READ_WRITE_ONLY,
                },
                Ok(e) => Response::Uploaded {
                    at,
                    value: e.value,
                    len: e.data_type.bytes() as u8,
                },
            },
            Request::Download { at, value, len } => match self.write(at, value, len) {
                Ok(()) => Response::Downloaded { at },
                Err(code) => Response::Aborted { at, code },
            },
        }
    }

    fn entry(&self, at: Address) -> Result<Entry, u32> {
        match find(&self.od, at.index, at.sub) {
            Some(i) => Ok(self.od[i]),
            None if self.od.iter().any(|e| e.index == at.index) => Err(abort::NO_SUB),
            None => Err(abort::NO_OBJECT),
        }
    }

    /// A mapping parameter's objects, each checked against the dictionary.
    fn mapping(&self, map_index: u16, count: u32) -> Result<Mapping, u32> {
        if count > 8 {
            return Err(abort::VALUE_RANGE);
        }
        let mut objs = [Mapped::new(0, 0, 0); 8];
        for (i, o) in objs.iter_mut().enumerate().take(count as usize) {
            let m = Mapped::of_word(self.get(map_index, i as u8 + 1));
            let e = self.entry(Address {
                index: m.index,
                sub: m.sub,
            });
            match e {
                Ok(e) if e.pdo_mappable && usize::from(m.bits) == 8 * e.data_type.bytes() => *o = m,
                _ => return Err(abort::CANNOT_MAP),
            }
        }
        let mapping = Mapping::of(&objs[..count as usize]);
        mapping.bytes().map(|_| mapping).ok_or(abort::PDO_LENGTH)
    }

    fn pdo_valid(&self, comm_index: u16) -> bool {
        self.get(comm_index, 1) & 0x8000_0000 == 0
    }

    fn write(&mut self, at: Address, value: u32, len: u8) -> Result<(), u32> {
        let e = self.entry(at)?;
        if !e.writable {
            return Err(abort::WRITE_READ_ONLY);
        }
        if usize::from(len) != e.data_type.bytes() {
            return Err(abort::LENGTH_MISMATCH);
        }
        let is_map = (0x1600..0x1800).contains(&at.index) || (0x1A00..0x1C00).contains(&at.index);
        if is_map {
            // CiA 301: a mapping changes only while its PDO is invalid, entries only while
            // sub 0 is 0, and sub 0 only to a mapping that fits.
            let comm = at.index - 0x0200;
            if self.pdo_valid(comm) {
                return Err(abort::DEVICE_STATE);
            }
            if at.sub == 0 {
                if value != 0 {
                    self.mapping(at.index, value)?;
                }
            } else if self.get(at.index, 0) != 0 {
                return Err(abort::DEVICE_STATE);
            }
        }
        if (at.index, at.sub) == (0x605A, 0) && !QUICK_STOP_OPTIONS.contains(&(value as u16 as i16))
        {
            return Err(abort::VALUE_RANGE);
        }
        self.set(at.index, at.sub, value);
        match (at.index, at.sub) {
            (0x6040, 0) => self.on_controlword(value as u16),
            (0x6060, 0) => self.set(0x6061, 0, value),
            _ => {}
        }
        Ok(())
    }

    /// Every cycle of the robot node: the boot-up message at first, the heartbeat at its
    /// producer time (in bus time: a control period is `scale` times longer in wall time),
    /// a pending EMCY.
    pub fn cycle(&mut self, out: &mut TxFrames) {
        if !self.booted {
            self.booted = true;
            out.push(Frame::std(self.cobs.heartbeat, &[NMT_BOOT_UP]));
            self.nmt = NMT_STATE_PRE_OPERATIONAL;
            self.since_heartbeat = 0;
        }
        if let Some(code) = self.emcy.take() {
            let [lo, hi] = code.to_le_bytes();
            let reg = self.get(0x1001, 0) as u8;
            out.push(Frame::std(self.cobs.emcy, &[lo, hi, reg, 0, 0, 0, 0, 0]));
        }
        let ms = u64::from(self.get(0x1017, 0) as u16);
        if ms > 0 {
            self.since_heartbeat += 1;
            let every = (ms * 1000 / (self.period_us * self.scale)).max(1);
            if self.since_heartbeat >= every {
                self.since_heartbeat = 0;
                out.push(Frame::std(self.cobs.heartbeat, &[self.nmt]));
            }
        }
    }

    /// What the encoder reads now (motor side, counts and counts/s).
    pub fn sense(&mut self, m: &Measurement, wheel_index: usize) {
        let c = &self.wheel;
        let cpr = f64::from(c.encoder_counts_per_rev.unwrap_or(1).max(1));
        let pos = (c.motor_rev(m.wheel_angle_rad[wheel_index]) * cpr).round();
        let vel = (c.motor_rev(m.wheel_speed_rad_s[wheel_index]) * cpr).round();
        // Position wraps like a 32-bit counter; velocity saturates.
        self.set(0x6064, 0, (pos.rem_euclid(4_294_967_296.0) as u64) as u32);
        self.set(
            0x606C,
            0,
            vel.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32 as u32,
        );
    }

    /// The wheel torque it applies at `now_us` [N·m]; checks the RPDO deadline first.
    pub fn applied(&mut self, now_us: u64) -> f64 {
        let deadline_ms = u64::from(self.get(0x1400, 5) as u16);
        if self.state == State::OperationEnabled
            && deadline_ms > 0
            && self
                .last_rpdo_us
                .is_none_or(|t| now_us.saturating_sub(t) > deadline_ms * 1000)
        {
            self.raise(EMCY_RPDO_TIMEOUT);
        }
        let max = f64::from(self.get(0x6072, 0) as u16);
        let permille = if self.state == State::QuickStopActive {
            self.quick_stop_permille(max)
        } else if self.enabled() {
            (signed(self.get(0x6071, 0), 16) as f64).clamp(-max, max)
        } else {
            return 0.0;
        };
        let rated_nm = f64::from(self.get(0x6076, 0)) / 1000.0;
        self.wheel.wheel_torque_nm(permille / 1000.0 * rated_nm)
    }

    /// One control period of the quick stop ramp: the torque [‰ of rated] the velocity loop
    /// applies toward the ramp's reference; at standstill, option code 2 ends in switch on
    /// disabled (no torque), 6 stays in quick stop active holding zero speed.
    fn quick_stop_permille(&mut self, max_permille: f64) -> f64 {
        let v = self.velocity_inc_s();
        let dec = f64::from(self.get(0x6085, 0)) * self.period_us as f64 * 1e-6;
        let r = self.qs_ref_inc_s.unwrap_or(v);
        let r = if r.abs() <= dec {
            0.0
        } else {
            r - dec * r.signum()
        };
        self.qs_ref_inc_s = Some(r);
        if r == 0.0 && v.abs() < STANDSTILL_INC_S && !(5..=8).contains(&self.quick_stop_option()) {
            self.set_state(State::SwitchOnDisabled);
            return 0.0;
        }
        (QS_VELOCITY_GAIN * (r - v) * 1e-6).clamp(-max_permille, max_permille)
    }

    fn on_nmt(&mut self, cmd: u8) {
        match cmd {
            NMT_START if self.nmt != NMT_BOOT_UP => self.nmt = NMT_OPERATIONAL,
            NMT_STOP => self.nmt = NMT_STOPPED,
            NMT_PRE_OPERATIONAL if self.nmt != NMT_BOOT_UP => self.nmt = NMT_STATE_PRE_OPERATIONAL,
            NMT_RESET_NODE => self.reset(false),
            NMT_RESET_COMMUNICATION => self.reset(true),
            _ => {}
        }
    }

    fn on_sync(&mut self, out: &mut TxFrames) {
        self.syncs += 1;
        self.rpdo_since_sync = false;
        if self.nmt != NMT_OPERATIONAL {
            return;
        }
        for (comm, map) in [(0x1800u16, 0x1A00u16), (0x1801, 0x1A01)] {
            let cob = self.get(comm, 1);
            let ttype = u64::from(self.get(comm, 2) as u8);
            if cob & 0x8000_0000 != 0
                || !(1..=240).contains(&ttype)
                || !self.syncs.is_multiple_of(ttype)
            {
                continue;
            }
            let Ok(mapping) = self.mapping(map, self.get(map, 0)) else {
                continue;
            };
            if let Some((data, len)) = mapping.pack(|o| self.get(o.index, o.sub)) {
                out.push(Frame::std(
                    (cob & 0x7FF) as u16,
                    data.get(..len).unwrap_or(&[]),
                ));
            }
        }
    }

    fn on_rpdo(&mut self, t_us: u64, data: &[u8]) {
        if self.nmt != NMT_OPERATIONAL {
            return;
        }
        let Ok(mapping) = self.mapping(0x1600, self.get(0x1600, 0)) else {
            return;
        };
        let Some(values) = mapping.unpack(data) else {
            return; // a length error: CiA 301 would raise EMCY 0x8210; ignored here
        };
        let mut cw = None;
        for (o, raw) in values {
            self.set(o.index, o.sub, raw);
            if (o.index, o.sub) == (0x6040, 0) {
                cw = Some(raw as u16);
            }
        }
        if let Some(cw) = cw {
            self.on_controlword(cw);
        }
        self.rpdos += 1;
        self.last_rpdo_us = Some(t_us);
        self.rpdo_since_sync = true;
    }

    /// A frame from the bus; what the drive answers goes to `out`.
    pub fn on_frame(&mut self, t_us: u64, f: &Frame, out: &mut TxFrames) {
        let CanId::Standard(id) = f.id else {
            return;
        };
        let data = f.bytes();
        let sync_cob = (self.get(0x1005, 0) & 0x7FF) as u16;
        if id == COB_NMT {
            if let [cmd, node] = data
                && (*node == 0 || *node == self.cobs.node)
            {
                self.on_nmt(*cmd);
            }
        } else if id == sync_cob || (sync_cob == 0 && id == COB_SYNC) {
            self.on_sync(out);
        } else if id == self.cobs.sdo_tx && self.nmt != NMT_STOPPED && self.nmt != NMT_BOOT_UP {
            self.sdo_requests += 1;
            let resp = match Request::decode(data) {
                Some(Ok(req)) => self.sdo(req),
                Some(Err((at, code))) => Response::Aborted { at, code },
                None => return,
            };
            out.push(Frame::std(self.cobs.sdo_rx, &resp.encode()));
        } else if u32::from(id) == self.get(0x1400, 1) & 0x7FF && self.pdo_valid(0x1400) {
            self.on_rpdo(t_us, data);
        }
    }

    /// Its data types, for the tests.
    pub fn data_type(&self, index: u16, sub: u8) -> Option<DataType> {
        find(&self.od, index, sub).map(|i| self.od[i].data_type)
    }
}

/// The two CiA 402 drives of the robot; with `sync`, the node also produces SYNC (as the
/// bus's external SYNC producer, one per cycle, before its drives answer).
#[derive(Debug, Clone)]
pub struct Cia402Emulator {
    /// Right, left.
    pub drives: [Drive; 2],
    sync: bool,
}

impl Cia402Emulator {
    /// Two drives described by the EDS `eds` (the project's, or another one: a different
    /// drive).
    pub fn with_eds(eds: &str, setup: &DriveSetup<'_>) -> Result<Cia402Emulator, ProfileError> {
        let period = setup.plan.control_period_us();
        let drive = |w: Wheel| {
            Drive::new(eds, setup.wheels.get(w), period, setup.scale)
                .map_err(|e| ProfileError::Setup(e.to_string()))
        };
        Ok(Cia402Emulator {
            drives: [drive(Wheel::Right)?, drive(Wheel::Left)?],
            sync: setup.sync == SyncProducer::External,
        })
    }
}

impl EmulatorSetup for Cia402Emulator {
    /// With the project's EDS.
    fn build(setup: &DriveSetup<'_>) -> Result<Cia402Emulator, ProfileError> {
        Cia402Emulator::with_eds(DRIVE_EDS, setup)
    }
}

impl DriveEmulator for Cia402Emulator {
    fn on_frame(&mut self, _plan: &Plan, t_us: u64, f: &Frame, out: &mut TxFrames) {
        for d in &mut self.drives {
            d.on_frame(t_us, f, out);
        }
    }

    /// No watchdog flag: a drive's RPDO deadline is a fault of its own (EMCY 0x8250).
    fn applied(&mut self, now_us: u64) -> Applied {
        let [r, l] = &mut self.drives;
        Applied {
            torque_nm: [r.applied(now_us), l.applied(now_us)],
            watchdog: false,
        }
    }

    fn enabled(&self) -> bool {
        self.drives.iter().all(Drive::enabled)
    }

    fn answered(&self) -> bool {
        self.drives.iter().all(Drive::answered)
    }

    /// Of the faults only `drop` (of the SYNC it produces): a CiA 402 drive's TPDOs carry no
    /// counter or CRC.
    fn feedback(
        &mut self,
        _plan: &Plan,
        m: &Measurement,
        faults: FeedbackFaults,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        for (i, d) in self.drives.iter_mut().enumerate() {
            d.sense(m, i);
            d.cycle(out);
        }
        if self.sync && !faults.drop {
            let s = Frame::std(COB_SYNC, &[]);
            out.push(s);
            for d in &mut self.drives {
                d.on_frame(0, &s, out);
            }
        }
        Ok(())
    }

    /// The SYNC this side produces is the bus's clock, not a drive's feedback.
    fn is_feedback(&self, f: &Frame) -> bool {
        f.id != CanId::Standard(COB_SYNC)
    }

    fn drive_fault(&mut self, on: bool) {
        if on {
            self.drives[0].fault(EMCY_GENERIC);
        } else {
            self.drives[0].clear_fault_cause();
        }
    }

    /// The RPDOs and SDO requests the drives took (they refuse none: a bad one is an SDO abort
    /// or a fault).
    fn counts(&self) -> CommandCounts {
        CommandCounts {
            accepted: self.drives.iter().map(|d| d.rpdos + d.sdo_requests).sum(),
            rejected: 0,
        }
    }
}
