//! The gateway's side of the `cia402` profile: a CANopen master for two CiA 402 drives in
//! cyclic synchronous torque mode.
//!
//! Start-up, per drive: NMT pre-operational; an SDO script (checks of the device type, the
//! supported modes and the rated torque against the config; the quick stop option code
//! 0x605A written from the config (default 6) and read back; mode of operation 0x6060 = 10
//! and its display; heartbeat producer time; RPDO1 = controlword + target torque, applied on
//! arrival (transmission type 255) with the RPDO event timer as the drive's deadline; TPDO1 =
//! statusword + velocity actual on every SYNC, TPDO2 = position actual on every tenth: the laws
//! use wheel speeds, not angles, and the bus has no room for both at 1 kHz; with the state
//! estimator, which reads the encoder count every cycle and the drive's speed only to start,
//! the other way round: [`PdoFeedback`]); NMT start.
//! Then the power state machine through RPDO1's controlword: shutdown, switch on, enable
//! operation; a fault is reset (a rising edge of bit 7) after a pause.
//!
//! Every control period (the tick) the master sends SYNC, unless another node produces it.
//! A drive cycle is complete when both drives' TPDO1 of a SYNC arrived (a TPDO1 with no SYNC
//! since the drive's last one is a repeat: counted, not a cycle); the law's torques go out in
//! RPDO1 (per mille of the rated torque 0x6076). Supervision: the drives' heartbeat
//! (consumer timeout), their TPDOs' age, their statusword's fault bit and their EMCY
//! messages. Stale feedback, an e-stop or stopping: quick stop (the drive reacts as 0x605A
//! says); recovery re-enables from quick stop active (option codes 5..=8) or from switch on
//! disabled (the others) through the normal enable walk.

use super::pdo::{Mapped, Mapping, signed};
use super::sdo::{Address, Request, Response};
use super::state::{State, controlword_toward, cw};
use super::{
    COB_SYNC, CST_MODE, Cobs, DEVICE_TYPE_402, EMCY_NO_ERROR, NMT_OPERATIONAL, NMT_PRE_OPERATIONAL,
    NMT_START, SUPPORTED_CST, nmt_frame,
};
use crate::can::profile::drive_profile::{increments_lsb, load_beside_sensors};
use crate::can::profile::{
    Command, DriveProfile, DriveRx, DriveSetup, DriveStatus, Health, PositionLsb, ProfileError,
    ProfileSetup, SyncProducer, Wheel, WheelState, Wheels,
};
use crate::can::protocol::{BusLoad, BusLoadRow, CodecError, Plan, PlanError};
use crate::can::supervision::{Freshness, Reject, RejectCounts};
use crate::can::{CanId, Frame, TxFrames};

/// The master's PDO layout (what it writes into the drives and then decodes).
pub(crate) const RPDO1: [Mapped; 2] = [Mapped::new(0x6040, 0, 16), Mapped::new(0x6071, 0, 16)];
pub(crate) const TPDO1: [Mapped; 2] = [Mapped::new(0x6041, 0, 16), Mapped::new(0x606C, 0, 32)];
pub(crate) const TPDO2: [Mapped; 1] = [Mapped::new(0x6064, 0, 32)];
/// With [`PdoFeedback::Position`]: TPDO1 = statusword + position actual, TPDO2 = velocity.
pub(crate) const TPDO1_POSITION: [Mapped; 2] =
    [Mapped::new(0x6041, 0, 16), Mapped::new(0x6064, 0, 32)];
pub(crate) const TPDO2_VELOCITY: [Mapped; 1] = [Mapped::new(0x606C, 0, 32)];
/// TPDO2 goes out on every this many SYNCs.
pub(crate) const TPDO2_EVERY: u8 = 10;

/// Which feedback goes out with the statusword on every SYNC (TPDO1, 6 bytes); the other goes
/// in TPDO2 on every tenth (both on every SYNC would put the bus at 81 %).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PdoFeedback {
    /// Velocity actual every SYNC: the laws read wheel speeds (exact sensing).
    #[default]
    Velocity,
    /// Position actual every SYNC: the estimator reads the encoder count every cycle, the
    /// drive's speed only to start its wheel filter.
    Position,
}

impl PdoFeedback {
    /// TPDO1's and TPDO2's objects.
    pub fn mappings(self) -> (&'static [Mapped], &'static [Mapped]) {
        match self {
            PdoFeedback::Velocity => (&TPDO1, &TPDO2),
            PdoFeedback::Position => (&TPDO1_POSITION, &TPDO2_VELOCITY),
        }
    }
}

/// One step of the start-up script.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Step {
    Write(Address, u32, u8),
    /// Read and check: `(value & mask) == expect`.
    Check {
        at: Address,
        mask: u32,
        expect: u32,
        what: &'static str,
    },
}

fn at(index: u16, sub: u8) -> Address {
    Address { index, sub }
}

/// The SDO script that configures a drive at `cobs` for this master.
fn script(
    cobs: &Cobs,
    rated_mnm: u32,
    quick_stop_option: i16,
    heartbeat_ms: u16,
    rpdo_deadline_ms: u16,
    feedback: PdoFeedback,
) -> Vec<Step> {
    const INVALID: u32 = 0x8000_0000;
    let mut s = vec![
        Step::Check {
            at: at(0x1000, 0),
            mask: 0xFFFF,
            expect: DEVICE_TYPE_402,
            what: "device type is not a CiA 402 drive (0x1000)",
        },
        Step::Check {
            at: at(0x6502, 0),
            mask: SUPPORTED_CST,
            expect: SUPPORTED_CST,
            what: "cyclic synchronous torque is not a supported mode (0x6502)",
        },
        Step::Check {
            at: at(0x6076, 0),
            mask: u32::MAX,
            expect: rated_mnm,
            what: "the motor rated torque (0x6076) differs from rated_torque_nm in the config",
        },
        // How the drive reacts to the quick stop the master commands on an e-stop or stale
        // feedback: written, then read back (a drive that keeps another value, e.g. one
        // that offers only some codes and ignores the rest, is refused).
        Step::Write(at(0x605A, 0), u32::from(quick_stop_option as u16), 2),
        Step::Check {
            at: at(0x605A, 0),
            mask: 0xFFFF,
            expect: u32::from(quick_stop_option as u16),
            what: "the drive reports another quick stop option code (0x605A) than the config's",
        },
        Step::Write(at(0x6060, 0), CST_MODE as u32, 1),
        Step::Check {
            at: at(0x6061, 0),
            mask: 0xFF,
            expect: CST_MODE as u32,
            what: "the drive does not show cyclic synchronous torque mode (0x6061)",
        },
        Step::Write(at(0x1017, 0), u32::from(heartbeat_ms), 2),
    ];
    let pdo = |s: &mut Vec<Step>, comm: u16, map: u16, cob: u16, objs: &[Mapped], ttype: u8| {
        s.push(Step::Write(at(comm, 1), INVALID | u32::from(cob), 4));
        s.push(Step::Write(at(map, 0), 0, 1));
        for (i, o) in objs.iter().enumerate() {
            s.push(Step::Write(at(map, i as u8 + 1), o.word(), 4));
        }
        s.push(Step::Write(at(map, 0), objs.len() as u32, 1));
        s.push(Step::Write(at(comm, 2), u32::from(ttype), 1));
    };
    pdo(&mut s, 0x1400, 0x1600, cobs.rpdo1, &RPDO1, 255);
    s.push(Step::Write(at(0x1400, 5), u32::from(rpdo_deadline_ms), 2));
    s.push(Step::Write(at(0x1400, 1), u32::from(cobs.rpdo1), 4));
    let (tpdo1, tpdo2) = feedback.mappings();
    pdo(&mut s, 0x1800, 0x1A00, cobs.tpdo1, tpdo1, 1);
    s.push(Step::Write(at(0x1800, 1), u32::from(cobs.tpdo1), 4));
    pdo(&mut s, 0x1801, 0x1A01, cobs.tpdo2, tpdo2, TPDO2_EVERY);
    s.push(Step::Write(at(0x1801, 1), u32::from(cobs.tpdo2), 4));
    s
}

/// Where the master is with one drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The next tick starts configuring (NMT pre-operational, then the script).
    Boot,
    Configuring {
        step: usize,
        sent_us: u64,
        tries: u8,
    },
    /// NMT start sent; operational once its first TPDO arrives.
    Starting,
    Operational,
    /// The drive cannot be used as configured; retried after a pause.
    Failed {
        since_us: u64,
        reason: &'static str,
        /// The object of the step that failed, and the drive's SDO abort code when it gave one.
        at: Option<Address>,
        abort_code: Option<u32>,
    },
}

#[derive(Debug, Clone)]
struct Node {
    cobs: Cobs,
    script: Vec<Step>,
    phase: Phase,
    state: Option<State>,
    emcy: u16,
    tpdo: Freshness,
    heartbeat: Freshness,
    heartbeat_state: Option<u8>,
    /// TPDO1 (statusword, velocity) since the last cycle.
    got: bool,
    /// A SYNC came since this drive's last TPDO1 taken: its next TPDO1 is that SYNC's sample
    /// (TPDO1 goes out on every SYNC, transmission type 1); without one it is a repeat.
    synced: bool,
    last_pos: Option<i32>,
    counts: i64,
    vel: i32,
    fault_since: Option<u64>,
    reset_edge: bool,
    last_cw: u16,
}

/// Why a drive is not usable, for the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DriveProblem {
    pub wheel: Wheel,
    pub reason: &'static str,
    pub at: Option<Address>,
    pub abort_code: Option<u32>,
}

impl std::fmt::Display for DriveProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} drive: {}", self.wheel.name(), self.reason)?;
        if let Some(a) = self.at {
            write!(f, " (object 0x{:04X}:{:02X}", a.index, a.sub)?;
            if let Some(c) = self.abort_code {
                write!(f, ", abort code 0x{c:08X}")?;
            }
            write!(f, ")")?;
        }
        Ok(())
    }
}

/// The CANopen master of two CiA 402 drives.
#[derive(Debug, Clone)]
pub struct Cia402Drives {
    wheels: Wheels,
    nodes: [Node; 2],
    sync_producer: bool,
    syncs: u64,
    sdo_timeout_us: u64,
    retry_us: u64,
    rpdo1: Mapping,
    tpdo1: Mapping,
    tpdo2: Mapping,
}

/// The master's timing, from the control period (scaled).
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    pub period_us: u64,
    pub scale: u32,
    pub sync_producer: bool,
    /// What TPDO1 carries with the statusword.
    pub feedback: PdoFeedback,
}

const SDO_TRIES: u8 = 3;
/// The drives' heartbeat producer time \[ms\] the master configures, before scaling.
pub(crate) const HEARTBEAT_MS: u16 = 100;

impl Cia402Drives {
    pub fn new(wheels: &Wheels, timing: Timing) -> Result<Cia402Drives, ProfileError> {
        let scale = u64::from(timing.scale.max(1));
        if wheels.right.node_id == wheels.left.node_id {
            return Err(ProfileError::Setup(
                "both wheels have the same node_id".into(),
            ));
        }
        let heartbeat_ms = u16::try_from(u64::from(HEARTBEAT_MS) * scale).unwrap_or(u16::MAX);
        // The drive's RPDO deadline: 10 control periods without a command (at least 1 ms).
        let rpdo_deadline_ms =
            u16::try_from((10 * timing.period_us).div_ceil(1000).max(1)).unwrap_or(u16::MAX);
        let node = |w: Wheel| -> Result<Node, ProfileError> {
            let c = wheels.get(w);
            let wheel_err = |field: &'static str, reason: &str| ProfileError::Wheel {
                wheel: w.name(),
                field,
                reason: reason.to_string(),
            };
            if !(1..=127).contains(&c.node_id) {
                return Err(wheel_err("node_id", "a CANopen node id is 1..=127"));
            }
            let rated = c
                .rated_torque_nm
                .ok_or_else(|| wheel_err("rated_torque_nm", "the cia402 profile needs it"))?;
            if c.encoder_counts_per_rev.is_none() {
                return Err(wheel_err(
                    "encoder_counts_per_rev",
                    "the cia402 profile needs it",
                ));
            }
            let cobs = Cobs::of(c.node_id);
            Ok(Node {
                script: script(
                    &cobs,
                    (rated * 1000.0).round() as u32,
                    c.quick_stop_option_code
                        .unwrap_or(crate::can::profile::wheel::DEFAULT_QUICK_STOP_OPTION_CODE),
                    heartbeat_ms,
                    rpdo_deadline_ms,
                    timing.feedback,
                ),
                cobs,
                phase: Phase::Boot,
                state: None,
                emcy: EMCY_NO_ERROR,
                // Feedback older than 2.5 periods is stale (as the wmr encoders' 2.5 ms).
                tpdo: Freshness::new(timing.period_us * 5 / 2),
                heartbeat: Freshness::new(3 * u64::from(heartbeat_ms) * 1000),
                heartbeat_state: None,
                got: false,
                synced: false,
                last_pos: None,
                counts: 0,
                vel: 0,
                fault_since: None,
                reset_edge: false,
                last_cw: 0,
            })
        };
        Ok(Cia402Drives {
            wheels: *wheels,
            nodes: [node(Wheel::Right)?, node(Wheel::Left)?],
            sync_producer: timing.sync_producer,
            syncs: 0,
            sdo_timeout_us: 100_000 * scale,
            retry_us: 500_000 * scale,
            rpdo1: Mapping::of(&RPDO1),
            tpdo1: Mapping::of(timing.feedback.mappings().0),
            tpdo2: Mapping::of(timing.feedback.mappings().1),
        })
    }

    /// Problems that keep a drive from running (a failed start-up step), for the report.
    pub fn drive_problems(&self) -> impl Iterator<Item = DriveProblem> + '_ {
        Wheel::BOTH
            .into_iter()
            .filter_map(|w| match self.nodes[w.index()].phase {
                Phase::Failed {
                    reason,
                    at,
                    abort_code,
                    ..
                } => Some(DriveProblem {
                    wheel: w,
                    reason,
                    at,
                    abort_code,
                }),
                _ => None,
            })
    }

    fn send_step(&mut self, w: Wheel, step: usize, tries: u8, now_us: u64, out: &mut TxFrames) {
        let n = &mut self.nodes[w.index()];
        let Some(s) = n.script.get(step) else {
            out.push(nmt_frame(NMT_START, n.cobs.node));
            n.phase = Phase::Starting;
            // Only heartbeats after the start say whether it is operational.
            n.heartbeat_state = None;
            return;
        };
        let req = match *s {
            Step::Write(at, value, len) => Request::Download { at, value, len },
            Step::Check { at, .. } => Request::Upload { at },
        };
        out.push(Frame::std(n.cobs.sdo_tx, &req.encode()));
        n.phase = Phase::Configuring {
            step,
            sent_us: now_us,
            tries,
        };
    }

    /// The start-up of drive `w` failed at the object `at` (with the drive's abort code).
    fn fail(
        &mut self,
        w: Wheel,
        now_us: u64,
        reason: &'static str,
        at: Option<Address>,
        abort_code: Option<u32>,
    ) {
        self.nodes[w.index()].phase = Phase::Failed {
            since_us: now_us,
            reason,
            at,
            abort_code,
        };
    }

    fn on_sdo(&mut self, w: Wheel, t_us: u64, data: &[u8], out: &mut TxFrames) {
        let n = &self.nodes[w.index()];
        let Phase::Configuring { step, .. } = n.phase else {
            return;
        };
        let (Some(resp), Some(s)) = (Response::decode(data), n.script.get(step).copied()) else {
            return;
        };
        match (s, resp) {
            (Step::Write(a, ..), Response::Downloaded { at }) if a == at => {
                self.send_step(w, step + 1, 0, t_us, out)
            }
            (
                Step::Check {
                    at: a,
                    mask,
                    expect,
                    what,
                },
                Response::Uploaded { at, value, .. },
            ) if a == at => {
                if value & mask == expect {
                    self.send_step(w, step + 1, 0, t_us, out);
                } else {
                    self.fail(w, t_us, what, Some(at), None);
                }
            }
            (_, Response::Aborted { at, code }) => self.fail(
                w,
                t_us,
                "the drive aborted an SDO of the start-up",
                Some(at),
                Some(code),
            ),
            _ => {}
        }
    }

    fn on_tpdo(
        &mut self,
        w: Wheel,
        which: usize,
        t_us: u64,
        data: &[u8],
        counts: &mut RejectCounts,
    ) -> DriveRx {
        let map = if which == 0 { &self.tpdo1 } else { &self.tpdo2 };
        let n = &mut self.nodes[w.index()];
        let Some(values) = map.unpack(data) else {
            counts.add(Reject::Length);
            n.tpdo.rejected();
            return DriveRx::Rejected(w);
        };
        if which == 0 && !n.synced {
            // A TPDO1 with no SYNC since this drive's last one (an RTR answer, a bridge's
            // echo, a drive that also sends on an event): not a new sample. Counted, its values
            // not taken, no cycle; the input stays valid (the frame is not corrupt) and ages.
            counts.add(Reject::Repeated);
            return DriveRx::Rejected(w);
        }
        for (o, raw) in values {
            match o.index {
                0x6041 => {
                    n.state = State::of_statusword(raw as u16);
                    // An EMCY's fault holds while the statusword confirms it; a drive that
                    // reports no fault after it has none (an error reset, or a stray frame).
                    if !matches!(n.state, Some(State::Fault | State::FaultReactionActive)) {
                        n.emcy = EMCY_NO_ERROR;
                    }
                }
                0x6064 => {
                    let p = raw as i32;
                    n.counts += n.last_pos.map_or(0, |l| i64::from(p.wrapping_sub(l)));
                    if n.last_pos.is_none() {
                        n.counts = i64::from(p);
                    }
                    n.last_pos = Some(p);
                }
                0x606C => n.vel = signed(raw, o.bits) as i32,
                _ => {}
            }
        }
        if n.phase == Phase::Starting {
            n.phase = Phase::Operational;
        }
        if which == 0 {
            n.got = true;
            n.synced = false;
            n.tpdo.valid(t_us);
            DriveRx::Feedback(w)
        } else {
            DriveRx::Consumed
        }
    }

    /// A SYNC sent or heard: control time moves by one period, and each drive's next TPDO1 is
    /// this SYNC's sample.
    fn on_sync(&mut self) {
        self.syncs += 1;
        for n in &mut self.nodes {
            n.synced = true;
        }
    }
}

impl ProfileSetup for Cia402Drives {
    fn build(setup: &DriveSetup<'_>) -> Result<Cia402Drives, ProfileError> {
        let timing = Timing {
            period_us: setup.plan.control_period_us() * u64::from(setup.scale.max(1)),
            scale: setup.scale,
            sync_producer: setup.sync == SyncProducer::Gateway,
            feedback: if setup.counts_every_cycle {
                PdoFeedback::Position
            } else {
                PdoFeedback::Velocity
            },
        };
        Cia402Drives::new(setup.wheels, timing)
    }

    /// SYNC at the control rate; per drive TPDO1 and RPDO1 each cycle, TPDO2 every
    /// [`TPDO2_EVERY`], its heartbeat.
    fn bus_load(plan: &Plan, wheels: &Wheels) -> Result<BusLoad, ProfileError> {
        let rate = f64::from(plan.control_rate_hz);
        let b = plan.bitrate;
        let mut rows = Vec::new();
        rows.push(BusLoadRow::new(
            "SYNC",
            CanId::Standard(COB_SYNC),
            0,
            rate,
            b,
        ));
        for w in Wheel::BOTH {
            let c = Cobs::of(wheels.get(w).node_id);
            let every = f64::from(TPDO2_EVERY);
            for (name, id, len, hz) in [
                ("TPDO1", c.tpdo1, 6, rate),
                ("TPDO2", c.tpdo2, 4, rate / every),
                ("RPDO1", c.rpdo1, 4, rate),
                (
                    "heartbeat",
                    c.heartbeat,
                    1,
                    1000.0 / f64::from(HEARTBEAT_MS),
                ),
            ] {
                rows.push(BusLoadRow::new(
                    &format!("{} {name}", w.name()),
                    CanId::Standard(id),
                    len,
                    hz,
                    b,
                ));
            }
        }

        Ok(load_beside_sensors(plan, rows))
    }

    /// The drives' position increments through the gear (one per motor turn where the wheel
    /// config gives none).
    fn position_lsb(_plan: &Plan, wheels: &Wheels) -> Result<[Option<PositionLsb>; 2], PlanError> {
        Ok(increments_lsb(wheels, Some(1)))
    }
}

impl DriveProfile for Cia402Drives {
    fn name(&self) -> &'static str {
        "cia402"
    }

    fn problems(&self) -> Vec<String> {
        self.drive_problems().map(|p| p.to_string()).collect()
    }

    /// Right, left: each drive's state (NaN before its first statusword) and last EMCY code.
    fn status(&self) -> [DriveStatus; 2] {
        std::array::from_fn(|i| {
            let n = &self.nodes[i];
            crate::can::profile::DriveStatus {
                state: n.state.map_or(f64::NAN, |s| f64::from(s as u8)),
                error: f64::from(n.emcy),
                ..crate::can::profile::DriveStatus::UNKNOWN
            }
        })
    }

    fn rx_ids(&self, out: &mut Vec<CanId>) {
        for n in &self.nodes {
            let c = &n.cobs;
            out.extend([c.sdo_rx, c.tpdo1, c.tpdo2, c.emcy, c.heartbeat].map(CanId::Standard));
        }
        if !self.sync_producer {
            out.push(CanId::Standard(super::COB_SYNC));
        }
    }

    fn on_frame(
        &mut self,
        _plan: &Plan,
        t_us: u64,
        f: &Frame,
        counts: &mut RejectCounts,
        out: &mut TxFrames,
    ) -> DriveRx {
        let CanId::Standard(id) = f.id else {
            return DriveRx::NotMine;
        };
        if id == super::COB_SYNC && !self.sync_producer {
            self.on_sync();
            return DriveRx::Consumed;
        }
        for w in Wheel::BOTH {
            let c = self.nodes[w.index()].cobs;
            let data = f.bytes();
            if id == c.tpdo1 || id == c.tpdo2 {
                return self.on_tpdo(w, usize::from(id == c.tpdo2), t_us, data, counts);
            }
            if id == c.sdo_rx {
                self.on_sdo(w, t_us, data, out);
                return DriveRx::Consumed;
            }
            if id == c.heartbeat {
                let n = &mut self.nodes[w.index()];
                let [state] = data else {
                    counts.add(Reject::Length);
                    n.heartbeat.rejected();
                    return DriveRx::Rejected(w);
                };
                n.heartbeat.valid(t_us);
                n.heartbeat_state = Some(state & 0x7F);
                // A boot-up message: the drive (re)started and lost its configuration.
                if *state == 0
                    && !matches!(n.phase, Phase::Boot | Phase::Configuring { step: 0, .. })
                {
                    n.phase = Phase::Boot;
                }
                return DriveRx::Consumed;
            }
            if id == c.emcy {
                let n = &mut self.nodes[w.index()];
                let [lo, hi, ..] = data else {
                    counts.add(Reject::Length);
                    return DriveRx::Rejected(w);
                };
                n.emcy = u16::from_le_bytes([*lo, *hi]);
                return DriveRx::Consumed;
            }
        }
        DriveRx::NotMine
    }

    /// Start-up and supervision per drive, and SYNC when this master produces it.
    fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) -> Result<(), CodecError> {
        for w in Wheel::BOTH {
            let n = &self.nodes[w.index()];
            match n.phase {
                Phase::Boot => {
                    out.push(nmt_frame(NMT_PRE_OPERATIONAL, n.cobs.node));
                    self.send_step(w, 0, 0, now_us, out);
                }
                Phase::Configuring {
                    step,
                    sent_us,
                    tries,
                } if now_us.saturating_sub(sent_us) >= self.sdo_timeout_us => {
                    if tries + 1 >= SDO_TRIES {
                        let at = n.script.get(step).map(|s| match *s {
                            Step::Write(at, ..) | Step::Check { at, .. } => at,
                        });
                        self.fail(
                            w,
                            now_us,
                            "the drive does not answer SDO requests",
                            at,
                            None,
                        );
                    } else {
                        self.send_step(w, step, tries + 1, now_us, out);
                    }
                }
                Phase::Operational if n.heartbeat_state.is_some_and(|s| s != NMT_OPERATIONAL) => {
                    // It left operational (stopped, or reset without a boot-up seen).
                    self.nodes[w.index()].phase = Phase::Boot;
                }
                Phase::Failed { since_us, .. }
                    if now_us.saturating_sub(since_us) >= self.retry_us =>
                {
                    self.nodes[w.index()].phase = Phase::Boot;
                }
                _ => {}
            }
            let n = &mut self.nodes[w.index()];
            let faulted = matches!(n.state, Some(State::Fault | State::FaultReactionActive));
            n.fault_since = match (faulted, n.fault_since) {
                (true, None) => Some(now_us),
                (true, s) => s,
                (false, _) => None,
            };
        }
        if self.sync_producer {
            out.push(Frame::std(COB_SYNC, &[]));
            self.on_sync();
        }
        Ok(())
    }

    fn health(&self, now_us: u64) -> Health {
        let mut h = Health {
            ready: true,
            ..Health::default()
        };
        for w in Wheel::BOTH {
            let n = &self.nodes[w.index()];
            let configured = matches!(n.phase, Phase::Operational | Phase::Starting);
            if n.tpdo.stale(now_us) || (configured && n.heartbeat.stale(now_us)) {
                h.stale |= w.bit();
            }
            if n.tpdo.invalid() || n.heartbeat.invalid() {
                h.invalid |= w.bit();
            }
            let faulted = matches!(n.state, Some(State::Fault | State::FaultReactionActive))
                || n.emcy != EMCY_NO_ERROR
                || matches!(n.phase, Phase::Failed { .. });
            if faulted {
                h.fault |= w.bit();
            }
            h.ready &= n.phase == Phase::Operational && n.state == Some(State::OperationEnabled);
        }
        h
    }

    /// Both drives' TPDO1 after a SYNC: by how many SYNCs control time moved. A cycle is a
    /// SYNC's: each drive's first TPDO1 after a SYNC is taken, any other TPDO1 before the next
    /// SYNC is a repeat ([`Reject::Repeated`], in `on_tpdo`), so a doubled TPDO1 (an RTR
    /// answer, an echo) cannot double the control rate. The pair that completes a cycle always
    /// has a SYNC since the last cycle (the second drive's TPDO1 of the last one needs a new
    /// SYNC); only after a bus fault's resync, which forgets the count, can it have none: one.
    fn take_cycle(&mut self) -> Option<u64> {
        if !self.nodes.iter().all(|n| n.got) {
            return None;
        }
        for n in &mut self.nodes {
            n.got = false;
        }
        let dk = self.syncs.max(1);
        self.syncs = 0;
        Some(dk)
    }

    fn wheels(&mut self) -> [WheelState; 2] {
        Wheel::BOTH.map(|w| {
            let (c, n) = (self.wheels.get(w), &self.nodes[w.index()]);
            let cpr = f64::from(c.encoder_counts_per_rev.unwrap_or(1).max(1));
            WheelState {
                angle_rad: c.wheel_angle_rad(n.counts as f64 / cpr),
                speed_rad_s: c.wheel_speed_rad_s(f64::from(n.vel) / cpr),
            }
        })
    }

    /// RPDO1 to each operational drive: the controlword toward operation enabled (run, zero)
    /// or quick stop (stop), and the target torque in per mille of the rated torque.
    fn command(
        &mut self,
        _plan: &Plan,
        cmd: Command,
        now_us: u64,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        let retry = self.retry_us;
        for w in Wheel::BOTH {
            let c = *self.wheels.get(w);
            let n = &mut self.nodes[w.index()];
            if !matches!(n.phase, Phase::Operational | Phase::Starting) {
                continue;
            }
            let enable = !matches!(cmd, Command::Stop | Command::QuickStop);
            // A fault is reset after a pause, as one rising edge of bit 7.
            let reset_due = enable
                && n.fault_since
                    .is_some_and(|s| now_us.saturating_sub(s) >= retry);
            let edge = reset_due && !n.reset_edge;
            let word = match n.state {
                Some(State::Fault | State::FaultReactionActive) => {
                    if edge {
                        cw::FAULT_RESET
                    } else {
                        cw::DISABLE_VOLTAGE
                    }
                }
                s => controlword_toward(s, enable, false),
            };
            n.reset_edge = word == cw::FAULT_RESET;
            if n.reset_edge {
                n.fault_since = Some(now_us);
            }
            let torque_permille = match cmd {
                Command::Run(t) if word == cw::ENABLE_OPERATION => {
                    let rated = c.rated_torque_nm.unwrap_or(1.0);
                    (c.motor_torque_nm(t[w.index()]) / rated * 1000.0)
                        .round()
                        .clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
                }
                _ => 0,
            };
            n.last_cw = word;
            if let Some((data, len)) = self.rpdo1.pack(|o| match o.index {
                0x6040 => u32::from(word),
                _ => u32::from(torque_permille as u16),
            }) {
                out.push(Frame::std(n.cobs.rpdo1, data.get(..len).unwrap_or(&[])));
            }
        }
        Ok(())
    }

    /// The wheel torques [N·m] two RPDO1s carry when they run the law (for replay).
    fn run_torques(&self, _plan: &Plan, frames: &[Frame]) -> Option<[f64; 2]> {
        let mut t = [None; 2];
        for f in frames {
            for w in Wheel::BOTH {
                let n = &self.nodes[w.index()];
                if f.id != CanId::Standard(n.cobs.rpdo1) {
                    continue;
                }
                let Some(mut v) = self.rpdo1.unpack(f.bytes()) else {
                    continue;
                };
                let (word, torque) = (v.next()?.1 as u16, signed(v.next()?.1, 16));
                let c = self.wheels.get(w);
                if word == cw::ENABLE_OPERATION {
                    let motor = torque as f64 / 1000.0 * c.rated_torque_nm.unwrap_or(1.0);
                    t[w.index()] = Some(c.wheel_torque_nm(motor));
                }
            }
        }
        crate::can::profile::run_pair(t)
    }

    fn resync(&mut self) {
        for n in &mut self.nodes {
            n.tpdo.forget();
            n.heartbeat.forget();
            n.got = false;
        }
        self.syncs = 0;
    }
}
