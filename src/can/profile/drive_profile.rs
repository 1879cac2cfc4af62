//! What every drive profile does on the gateway's side, as one trait: the gateway core is
//! generic over it ([`crate::can::gateway::GatewayCore`]), and `can::drives` registers each
//! profile once (its master here, its emulated drives on the robot node).

use super::{
    Command, DriveRx, DriveStatus, Health, ProfileError, SyncProducer, Wheel, WheelState, Wheels,
};
use crate::can::protocol::{BusLoad, BusLoadRow, CodecError, Plan, PlanError};
use crate::can::supervision::RejectCounts;
use crate::can::{CanId, Frame, TxFrames};

/// What a profile's drives are built from: the bus's plan, the wheels' configs and the timing.
#[derive(Debug, Clone, Copy)]
pub struct DriveSetup<'a> {
    /// The bus's protocol plan.
    pub plan: &'a Plan,
    /// The wheels' drives.
    pub wheels: &'a Wheels,
    /// Timeouts stretched this many times (a slow bus under emulation; 1 is the real thing).
    pub scale: u32,
    /// Who produces SYNC on a CANopen bus.
    pub sync: SyncProducer,
    /// Drives that cannot report both position and speed every cycle report the position
    /// (CiA 402: position actual in TPDO1, velocity in TPDO2), for the estimator, which reads
    /// the encoder count every cycle.
    pub counts_every_cycle: bool,
}

impl<'a> DriveSetup<'a> {
    /// The real timing, the gateway producing SYNC, speed feedback every cycle.
    pub fn new(plan: &'a Plan, wheels: &'a Wheels) -> DriveSetup<'a> {
        DriveSetup {
            plan,
            wheels,
            scale: 1,
            sync: SyncProducer::Gateway,
            counts_every_cycle: false,
        }
    }

    /// Timeouts stretched `scale` times.
    pub fn scaled(self, scale: u32) -> DriveSetup<'a> {
        DriveSetup { scale, ..self }
    }

    /// `sync` produces SYNC on a CANopen bus.
    pub fn with_sync(self, sync: SyncProducer) -> DriveSetup<'a> {
        DriveSetup { sync, ..self }
    }
}

/// The finest wheel angle one drive's position feedback resolves, and where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionLsb {
    /// What carries the position (a DBC signal, a drive's increments), for an error message.
    pub source: String,
    /// The resolution \[rad\].
    pub lsb_rad: f64,
}

/// What one profile's master is built from, and what its drives give the bus before they
/// exist: implemented by each registered profile (`can::drives` chooses among them by their
/// [`ProfileKind`](crate::can::drives::ProfileKind)), not by the registry's `Drives`, which is
/// one of them.
pub trait ProfileSetup: DriveProfile + Sized {
    /// The drives of `setup` (its wheel configs validated by the caller).
    fn build(setup: &DriveSetup<'_>) -> Result<Self, ProfileError>;

    /// The bus load with these drives: the sensors' and the gateway's messages of `plan` and
    /// the drives' cyclic frames at the control rate `plan` sets.
    fn bus_load(plan: &Plan, wheels: &Wheels) -> Result<BusLoad, ProfileError>;

    /// Each wheel's position resolution at the wheel (right, left), where the drives report a
    /// position the gateway reads an encoder count back from; `None` where it is not known.
    fn position_lsb(plan: &Plan, wheels: &Wheels) -> Result<[Option<PositionLsb>; 2], PlanError>;
}

/// The gateway's side of one profile's two drives: frames in, feedback of whole drive cycles
/// out, the law's commands as frames, start-up, health and the safe and quick stops. No
/// allocation in any method the gateway calls per frame or per period.
pub trait DriveProfile {
    /// The profile's name, as configs and reports say it.
    fn name(&self) -> &'static str;

    /// The ids the drives send (what the kernel filters pass).
    fn rx_ids(&self, out: &mut Vec<CanId>);

    /// A received frame at `t_us`: feedback checked (rejects counted in `counts`), answers to
    /// send in `out`.
    fn on_frame(
        &mut self,
        plan: &Plan,
        t_us: u64,
        f: &Frame,
        counts: &mut RejectCounts,
        out: &mut TxFrames,
    ) -> DriveRx;

    /// Every control period (not during a bus fault): start-up steps, SYNC, supervision.
    fn on_tick(&mut self, _now_us: u64, _out: &mut TxFrames) -> Result<(), CodecError> {
        Ok(())
    }

    /// Right, left: each drive's state, error and what else its protocol reports.
    fn status(&self) -> [DriveStatus; 2] {
        [DriveStatus::UNKNOWN; 2]
    }

    /// The drives' feedback health at `now_us` \[µs\]: stale, invalid, faulted.
    fn health(&self, now_us: u64) -> Health;

    /// When both wheels' feedback of a new drive cycle is in: by how many control periods the
    /// drives' time moved on (≥ 1).
    fn take_cycle(&mut self) -> Option<u64>;

    /// The wheels' feedback of the last cycle, in wheel units (angles continuous).
    fn wheels(&mut self) -> [WheelState; 2];

    /// What the core asks of the drives, as frames.
    fn command(
        &mut self,
        plan: &Plan,
        cmd: Command,
        now_us: u64,
        out: &mut TxFrames,
    ) -> Result<(), CodecError>;

    /// The law's wheel torques [N·m] that the command frames the gateway sent for one control
    /// step carry, when they ran the law (for `wmr replay`); `None` otherwise.
    fn run_torques(&self, plan: &Plan, frames: &[Frame]) -> Option<[f64; 2]>;

    /// What keeps a drive from running that the status frame cannot say (a failed start-up
    /// step), for the report: one line per drive.
    fn problems(&self) -> Vec<String> {
        Vec::new()
    }

    /// After a bus fault: only frames received after it count.
    fn resync(&mut self);
}

/// Each wheel's position resolution from its encoder's counts through the gear; a drive whose
/// config gives no counts has `unknown` (None: not known; Some(c): c increments per motor turn).
pub(crate) fn increments_lsb(wheels: &Wheels, unknown: Option<u32>) -> [Option<PositionLsb>; 2] {
    Wheel::BOTH.map(|w| {
        let c = wheels.get(w);
        c.encoder_counts_per_rev.or(unknown).map(|cpr| PositionLsb {
            source: format!("the {} drive's position increment", w.name()),
            lsb_rad: std::f64::consts::TAU / (f64::from(cpr) * c.gear_ratio),
        })
    })
}

/// The bus load with a profile's drives beside the `wmr` bus's sensors and gateway: `plan`'s
/// messages but the `wmr` drives' own, and the drives' cyclic frames `rows`.
pub(crate) fn load_beside_sensors(plan: &Plan, rows: Vec<BusLoadRow>) -> BusLoad {
    let wmr_drive = |n: &str| matches!(n, "WMR_EncR" | "WMR_EncL" | "WMR_TorqueCmd");
    BusLoad::of_messages(plan, |n| !wmr_drive(n), rows)
}
