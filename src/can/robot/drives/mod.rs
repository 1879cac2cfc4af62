//! The emulated drives of every profile, as the robot node plays them (apart from the
//! gateway's masters in `can::profile`): each profile's drive side is one [`DriveEmulator`],
//! registered with its master in `can::drives`.

pub mod cia402;
pub mod odrive;
pub mod wmr;

use crate::can::profile::{DriveSetup, ProfileError};
use crate::can::protocol::{CodecError, Plan};
use crate::can::{Frame, TxFrames};
use crate::model::Measurement;

/// What the robot node does wrong to its own drive frames this cycle (fault injection for the
/// tests; a profile applies those its protocol can carry).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FeedbackFaults {
    /// No feedback frame at all this cycle (counters still advance: frames were lost).
    pub drop: bool,
    /// A frame with a wrong CRC.
    pub bad_crc: bool,
    /// The alive counter does not advance.
    pub stale_counter: bool,
    /// A frame shorter than its message.
    pub bad_length: bool,
    /// A wheel speed beyond the DBC range (still encodable).
    pub out_of_range: bool,
}

/// The wheel torques the drives apply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Applied {
    /// Right, left [N·m].
    pub torque_nm: [f64; 2],
    /// A drive's watchdog zeroed them (no valid command in time).
    pub watchdog: bool,
}

/// The commands the drives took and refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CommandCounts {
    /// Commands taken.
    pub accepted: u64,
    /// Commands refused.
    pub rejected: u64,
}

/// How one profile's emulated drives are built: implemented by each registered profile's
/// emulator, not by the registry's `EmulatedDrives`, which is one of them.
pub trait EmulatorSetup: DriveEmulator + Sized {
    /// The drives of `setup` (`setup.sync` external: this node produces SYNC on a CANopen
    /// bus).
    fn build(setup: &DriveSetup<'_>) -> Result<Self, ProfileError>;
}

/// The drive side of one profile: the gateway's frames in, the drives' feedback out each
/// cycle, the torque they apply to the plant.
pub trait DriveEmulator {
    /// A frame on the bus at `t_us`; answers in `out`.
    fn on_frame(&mut self, plan: &Plan, t_us: u64, f: &Frame, out: &mut TxFrames);

    /// The wheel torques applied at `now_us`.
    fn applied(&mut self, now_us: u64) -> Applied;

    /// The drives accept torque (the robot's scenario time runs only then: a robot whose
    /// drives are not armed stands still).
    fn enabled(&self) -> bool {
        true
    }

    /// The gateway answered the last feedback (lockstep runs wait for it).
    fn answered(&self) -> bool;

    /// The drives' feedback frames of a cycle for the measurement `m`.
    fn feedback(
        &mut self,
        plan: &Plan,
        m: &Measurement,
        faults: FeedbackFaults,
        out: &mut TxFrames,
    ) -> Result<(), CodecError>;

    /// Whether `f`, a frame these drives sent, is drive feedback (what `repeat@…` sends twice):
    /// all of them, unless the drive side also produces frames of another kind (CiA 402's
    /// SYNC).
    fn is_feedback(&self, _f: &Frame) -> bool {
        true
    }

    /// The right drive's fault cause present (`drive-fault@…`) or gone.
    fn drive_fault(&mut self, _on: bool) {}

    /// The commands the drives took and refused so far.
    fn counts(&self) -> CommandCounts;

    /// A lockstep node must space these drives' cycles one real control period apart: their
    /// protocol carries no cycle counter, so the gateway tells a new cycle from a repeated
    /// frame by its receive time (ODrive's estimates).
    fn paced(&self) -> bool {
        false
    }
}
