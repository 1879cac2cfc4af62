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
//! Each profile also has its drive side ([`DriveSim`]), which the robot node plays, so that a
//! gateway with any profile closes the loop on a bus without hardware.

pub mod wheel;
pub mod wmr;

use serde::Deserialize;

use crate::can::gateway::TxFrames;
use crate::can::gateway::supervision::RejectCounts;
use crate::can::protocol::{CodecError, Plan, PlanError};
use crate::can::{CanId, Frame};
pub use wheel::{Direction, Wheel, WheelConfig, WheelState, Wheels};

/// Which drives the robot has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProfileKind {
    #[default]
    Wmr,
    Odrive,
    Cia402,
}

impl ProfileKind {
    pub fn name(self) -> &'static str {
        match self {
            ProfileKind::Wmr => "wmr",
            ProfileKind::Odrive => "odrive",
            ProfileKind::Cia402 => "cia402",
        }
    }
}

impl std::str::FromStr for ProfileKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "wmr" => Ok(ProfileKind::Wmr),
            "odrive" => Ok(ProfileKind::Odrive),
            "cia402" => Ok(ProfileKind::Cia402),
            _ => Err(format!("unknown profile `{s}` (wmr, odrive, cia402)")),
        }
    }
}

/// A drive configuration this profile cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("wheels.{wheel}.{field}: {reason}")]
    Wheel {
        wheel: &'static str,
        field: &'static str,
        reason: String,
    },
    #[error("{0}")]
    Setup(String),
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
    pub stale: u8,
    pub invalid: u8,
    pub fault: u8,
    /// Both drives accept torque now (CiA 402 operation enabled, ODrive closed loop).
    pub ready: bool,
}

/// The gateway's side of the drives: one of the profiles (static dispatch, no allocation).
#[derive(Debug, Clone)]
pub enum Drives {
    Wmr(wmr::WmrDrives),
}

impl Drives {
    /// The drives of `kind` with the wheels' configs; timeouts stretched `scale` times.
    pub fn new(
        kind: ProfileKind,
        plan: &Plan,
        wheels: &Wheels,
        scale: u32,
    ) -> Result<Drives, ProfileError> {
        for w in Wheel::BOTH {
            let name = ["right", "left"][w.index()];
            wheels
                .get(w)
                .validate()
                .map_err(|(field, reason)| ProfileError::Wheel {
                    wheel: name,
                    field,
                    reason,
                })?;
        }
        match kind {
            ProfileKind::Wmr => Ok(Drives::Wmr(wmr::WmrDrives::new(plan, scale)?)),
            other => Err(ProfileError::Setup(format!(
                "profile `{}` is not available",
                other.name()
            ))),
        }
    }

    pub fn kind(&self) -> ProfileKind {
        match self {
            Drives::Wmr(_) => ProfileKind::Wmr,
        }
    }

    /// The ids the drives send (what the kernel filters pass).
    pub fn rx_ids(&self, out: &mut Vec<CanId>) {
        match self {
            Drives::Wmr(d) => d.rx_ids(out),
        }
    }

    pub fn on_frame(
        &mut self,
        plan: &Plan,
        t_us: u64,
        f: &Frame,
        counts: &mut RejectCounts,
        out: &mut TxFrames,
    ) -> DriveRx {
        match self {
            Drives::Wmr(d) => d.on_frame(plan, t_us, f, counts, out),
        }
    }

    /// Every control period (not during a bus fault): start-up steps, SYNC, supervision.
    pub fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) {
        match self {
            Drives::Wmr(_) => {
                let _ = (now_us, out);
            }
        }
    }

    pub fn health(&self, now_us: u64) -> Health {
        match self {
            Drives::Wmr(d) => d.health(now_us),
        }
    }

    /// When both wheels' feedback of a new drive cycle is in: by how many control periods the
    /// drives' time moved on (≥ 1).
    pub fn take_cycle(&mut self) -> Option<u64> {
        match self {
            Drives::Wmr(d) => d.take_cycle(),
        }
    }

    /// The wheels' feedback of the last cycle, in wheel units (angles continuous).
    pub fn wheels(&mut self) -> [WheelState; 2] {
        match self {
            Drives::Wmr(d) => d.wheels(),
        }
    }

    pub fn command(
        &mut self,
        plan: &Plan,
        cmd: Command,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        match self {
            Drives::Wmr(d) => d.command(plan, cmd, out),
        }
    }

    /// The law's wheel torques [N·m] that the command frames the gateway sent for one control
    /// step carry, when they ran the law (for `wmr replay`); `None` otherwise.
    pub fn run_torques(&self, plan: &Plan, frames: &[Frame]) -> Option<[f64; 2]> {
        match self {
            Drives::Wmr(d) => frames.iter().find_map(|f| d.run_torques(plan, f)),
        }
    }

    /// After a bus fault: only frames received after it count.
    pub fn resync(&mut self) {
        match self {
            Drives::Wmr(d) => d.resync(),
        }
    }
}
