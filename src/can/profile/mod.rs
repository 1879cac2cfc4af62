//! The drive-profile seam: what differs between the motor drivers a robot may carry. The
//! gateway core keeps supervision, the law and safety as one logic; a profile turns its
//! drives' frames into the wheels' feedback, the law's torques into drive frames, and owns the
//! drives' start-up, their health supervision and their safe stop.
//!
//! - [`wmr`]: the project's own protocol (`can-dbc/wmr.dbc`: E2E-protected encoder frames, one
//!   torque command for both wheels);
//! - [`odrive`]: ODrive's CANSimple (`can-dbc/odrive.dbc`);
//! - [`cia402`]: CANopen CiA 301 + CiA 402 drives in cyclic synchronous torque mode
//!   (`can-dbc/cia402/wmr-drive.eds`).
//!
//! Each profile is one [`DriveProfile`]; its drive side, which the robot node plays so that a
//! gateway with any profile closes the loop on a bus without hardware, is in
//! `can::robot::drives`, and `can::drives` registers both once.

pub mod cia402;
pub(crate) mod drive_profile;
pub mod odrive;
pub(crate) mod wheel;
pub mod wmr;

use serde::Deserialize;

use crate::can::protocol::PlanError;

pub use drive_profile::{DriveProfile, DriveSetup, PositionLsb, ProfileSetup};
pub use wheel::{Polarity, Wheel, WheelConfig, WheelState, Wheels};

/// A drive configuration this profile cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// The DBC does not carry the profile's messages.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A wheel's drive config this profile cannot use.
    #[error("wheels.{wheel}.{field}: {reason}")]
    Wheel {
        /// `right` or `left`.
        wheel: &'static str,
        /// The field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The setup cannot work (what).
    #[error("{0}")]
    Setup(String),
}

/// Who produces SYNC on a CANopen bus: the gateway (at its control rate), or another node
/// (the gateway counts the SYNCs it hears).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SyncProducer {
    /// `gateway`: the gateway sends SYNC.
    #[default]
    Gateway,
    /// `external`: another node does.
    External,
}

/// What the core asks of the drives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Apply these wheel torques [N·m] (right, left).
    Run([f64; 2]),
    /// Zero torque, drives stay ready.
    Zero,
    /// Safe stop (stale feedback, stopping): each profile's own way to bring its drives to a
    /// standstill without torque.
    Stop,
    /// Emergency stop (the commander's e-stop, or its heartbeat lost): each profile's quick
    /// stop (`wmr`: the zero-torque mode; CiA 402: the controlword's quick stop, the drive
    /// reacting by its quick stop option code 0x605A; ODrive: `Estop`). Released by the next
    /// `Run` or `Zero`, through the profile's normal enable path.
    QuickStop,
}

/// What a received frame meant to the drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveRx {
    /// Not a drive frame.
    NotMine,
    /// A drive frame with no feedback in it (a heartbeat, an SDO answer, …).
    Consumed,
    /// Accepted feedback of this wheel.
    Feedback(Wheel),
    /// A feedback frame of this wheel, rejected and counted.
    Rejected(Wheel),
}

/// The drives' health as the status frame reports it; bit 0 right, bit 1 left.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Health {
    /// Drives whose feedback stopped coming.
    pub stale: u8,
    /// Drives whose last feedback was rejected.
    pub invalid: u8,
    /// Drives in fault.
    pub fault: u8,
    /// Both drives accept torque now (CiA 402 operation enabled, ODrive closed loop).
    pub ready: bool,
}

/// One drive as the telemetry shows it, whatever its profile; NaN where the profile has no
/// such value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveStatus {
    /// The drive's state as its protocol names it: CiA 402 the statusword's state (0 not ready
    /// to switch on, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation
    /// enabled, 5 quick stop active, 6 fault reaction active, 7 fault), ODrive the axis state
    /// of its heartbeat (8 closed loop).
    pub state: f64,
    /// CiA 402: the last EMCY error code (0 none); ODrive: the axis error of its heartbeat.
    pub error: f64,
    /// ODrive's Get_Bus_Voltage_Current \[V\], \[A\], its Get_Torques estimate at the motor [N·m].
    pub bus_voltage_v: f64,
    /// ODrive's bus current \[A\].
    pub bus_current_a: f64,
    /// ODrive's torque estimate [N·m].
    pub torque_estimate_nm: f64,
}

impl DriveStatus {
    /// Nothing known.
    pub const UNKNOWN: DriveStatus = DriveStatus {
        state: f64::NAN,
        error: f64::NAN,
        bus_voltage_v: f64::NAN,
        bus_current_a: f64::NAN,
        torque_estimate_nm: f64::NAN,
    };
}

/// The law's torques [N·m] a cycle's frames carried, one per wheel: only when both wheels got
/// one and they are not the zero of a hold (for replay).
fn run_pair(torques: [Option<f64>; 2]) -> Option<[f64; 2]> {
    match torques {
        [Some(r), Some(l)] if r != 0.0 || l != 0.0 => Some([r, l]),
        _ => None,
    }
}
