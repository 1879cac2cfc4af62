//! The `cia402` profile: CANopen (CiA 301) with the CiA 402 drive profile, two drives in
//! cyclic synchronous torque mode. The drive is described by `can-dbc/cia402/wmr-drive.eds`,
//! which the robot node's emulated drives serve and which python-canopen reads too.
//!
//! Written here rather than on a CANopen crate: canopen-rs (0.6, the most complete Rust
//! stack) is a 0.x crate whose API changes with every minor release, has no CiA 402 layer and
//! no master-side start-up, and its node runtime is built on `heapless` containers with many
//! `unwrap`/`expect` calls the gateway would have to audit for its no-panic rule. The subset a
//! torque-controlled differential drive needs (NMT, heartbeat, SYNC, expedited SDO, PDOs by
//! mapping, EMCY, the 402 state machine) is a few hundred lines, allocation-free in the loop,
//! and tested against python-canopen both ways.

pub(crate) mod eds;
pub(crate) mod master;
pub(crate) mod pdo;
pub(crate) mod sdo;
pub(crate) mod state;

use crate::can::Frame;

/// The emulated drive's EDS, built in.
pub const DRIVE_EDS: &str = include_str!("../../../../can-dbc/cia402/wmr-drive.eds");

/// The NMT command's COB-ID.
pub const COB_NMT: u16 = 0x000;
/// The SYNC's COB-ID.
pub const COB_SYNC: u16 = 0x080;

/// NMT commands (CiA 301 §7.2.8.3.1).
pub const NMT_START: u8 = 0x01;
/// Stop remote node.
pub const NMT_STOP: u8 = 0x02;
/// Enter pre-operational.
pub const NMT_PRE_OPERATIONAL: u8 = 0x80;
/// Reset node.
pub const NMT_RESET_NODE: u8 = 0x81;
/// Reset communication.
pub const NMT_RESET_COMMUNICATION: u8 = 0x82;
/// NMT states as the heartbeat reports them.
pub const NMT_BOOT_UP: u8 = 0x00;
/// Stopped.
pub const NMT_STOPPED: u8 = 0x04;
/// Operational.
pub const NMT_OPERATIONAL: u8 = 0x05;
/// Pre-operational.
pub const NMT_STATE_PRE_OPERATIONAL: u8 = 0x7F;

/// 0x1000's low word for a CiA 402 device.
pub const DEVICE_TYPE_402: u32 = 0x0192;
/// Mode of operation 0x6060: cyclic synchronous torque.
pub const CST_MODE: i8 = 10;
/// 0x6502 bit for cyclic synchronous torque.
pub const SUPPORTED_CST: u32 = 0x0200;
/// The EMCY code of an error reset (no error).
pub const EMCY_NO_ERROR: u16 = 0x0000;
/// EMCY error codes the emulated drive raises (CiA 301 / 402).
pub const EMCY_RPDO_TIMEOUT: u16 = 0x8250;
/// Generic error.
pub const EMCY_GENERIC: u16 = 0x1000;

/// A node's predefined connection set (CiA 301 §7.3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cobs {
    /// The node id (1–127).
    pub node: u8,
    /// EMCY: 0x80 + node.
    pub emcy: u16,
    /// TPDO1: 0x180 + node.
    pub tpdo1: u16,
    /// RPDO1: 0x200 + node.
    pub rpdo1: u16,
    /// TPDO2: 0x280 + node.
    pub tpdo2: u16,
    /// Server → client (the drive's answers).
    pub sdo_rx: u16,
    /// Client → server (the master's requests).
    pub sdo_tx: u16,
    /// Heartbeat: 0x700 + node.
    pub heartbeat: u16,
}

impl Cobs {
    /// The set of node `node` (its low 7 bits).
    pub fn of(node: u8) -> Cobs {
        let n = u16::from(node & 0x7F);
        Cobs {
            node,
            emcy: 0x080 + n,
            tpdo1: 0x180 + n,
            rpdo1: 0x200 + n,
            tpdo2: 0x280 + n,
            sdo_rx: 0x580 + n,
            sdo_tx: 0x600 + n,
            heartbeat: 0x700 + n,
        }
    }
}

/// An NMT command to `node`.
pub fn nmt_frame(command: u8, node: u8) -> Frame {
    Frame::std(COB_NMT, &[command, node])
}
