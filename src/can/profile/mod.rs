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

pub mod cia402;
pub mod odrive;
pub mod wheel;
pub mod wmr;

use serde::Deserialize;

use crate::can::gateway::TxFrames;
use crate::can::gateway::supervision::RejectCounts;
use crate::can::protocol::{CodecError, Plan, PlanError};
use crate::can::{CanId, Frame};
pub use wheel::{Polarity, Wheel, WheelConfig, WheelState, Wheels};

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

/// A profile name that is none of the three.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown profile `{0}` (wmr, odrive, cia402)")]
pub struct UnknownProfile(pub String);

impl std::str::FromStr for ProfileKind {
    type Err = UnknownProfile;
    fn from_str(s: &str) -> Result<Self, UnknownProfile> {
        match s {
            "wmr" => Ok(ProfileKind::Wmr),
            "odrive" => Ok(ProfileKind::Odrive),
            "cia402" => Ok(ProfileKind::Cia402),
            _ => Err(UnknownProfile(s.to_string())),
        }
    }
}

/// The bus load with this profile's drives: the sensors and the status of `plan` (its `wmr`
/// drive messages only with the `wmr` profile) and the drives' cyclic frames at the control
/// rate `plan` sets.
pub fn bus_load(
    kind: ProfileKind,
    plan: &Plan,
    wheels: &Wheels,
) -> Result<crate::can::protocol::BusLoad, ProfileError> {
    use crate::can::protocol::{BusLoad, BusLoadRow};
    let rate = f64::from(plan.control_rate_hz);
    let b = plan.bitrate;
    let wmr_drive = |n: &str| matches!(n, "WMR_EncR" | "WMR_EncL" | "WMR_TorqueCmd");
    let mut rows = Vec::new();
    match kind {
        ProfileKind::Wmr => return Ok(BusLoad::of(plan)),
        ProfileKind::Odrive => {
            let (_, _, axes) = odrive::axes(wheels)?;
            for (w, a) in Wheel::BOTH.iter().zip(&axes) {
                for m in [
                    &a.estimates,
                    &a.set_torque,
                    &a.heartbeat,
                    &a.bus,
                    &a.torques,
                ] {
                    let hz = if m.cycle_us > 0 {
                        1e6 / f64::from(m.cycle_us)
                    } else {
                        rate
                    };
                    rows.push(BusLoadRow::new(
                        &format!("{} {}", w.name(), m.name),
                        m.id,
                        m.len,
                        hz,
                        b,
                    ));
                }
            }
        }
        ProfileKind::Cia402 => {
            rows.push(BusLoadRow::new(
                "SYNC",
                CanId::Standard(cia402::COB_SYNC),
                0,
                rate,
                b,
            ));
            for w in Wheel::BOTH {
                let c = cia402::Cobs::of(wheels.get(w).node_id);
                let every = f64::from(cia402::master::TPDO2_EVERY);
                for (name, id, len, hz) in [
                    ("TPDO1", c.tpdo1, 6, rate),
                    ("TPDO2", c.tpdo2, 4, rate / every),
                    ("RPDO1", c.rpdo1, 4, rate),
                    (
                        "heartbeat",
                        c.heartbeat,
                        1,
                        1000.0 / f64::from(cia402::master::HEARTBEAT_MS),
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
        }
    }
    Ok(BusLoad::of_messages(plan, |n| !wmr_drive(n), rows))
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
    #[error(transparent)]
    Sensing(#[from] crate::can::sensing::SensingError),
}

/// Who produces SYNC on a CANopen bus: the gateway (at its control rate), or another node
/// (the gateway counts the SYNCs it hears).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SyncProducer {
    #[default]
    Gateway,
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
    pub stale: u8,
    pub invalid: u8,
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
    /// ODrive's Get_Bus_Voltage_Current [V], [A], its Get_Torques estimate at the motor [N·m].
    pub bus_voltage_v: f64,
    pub bus_current_a: f64,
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

/// The gateway's side of the drives: one of the profiles (static dispatch, no allocation).
#[derive(Debug, Clone)]
// One value per gateway, built once; boxing the larger variants would add a pointer chase to
// every frame.
#[allow(clippy::large_enum_variant)]
pub enum Drives {
    Wmr(wmr::WmrDrives),
    Odrive(odrive::OdriveDrives),
    Cia402(cia402::master::Cia402Drives),
}

impl Drives {
    /// The drives of `kind` with the wheels' configs; timeouts stretched `scale` times.
    pub fn new(
        kind: ProfileKind,
        plan: &Plan,
        wheels: &Wheels,
        scale: u32,
    ) -> Result<Drives, ProfileError> {
        Self::with_sync(kind, plan, wheels, scale, SyncProducer::Gateway)
    }

    /// As [`Drives::new`], saying who produces SYNC on a CANopen bus.
    pub fn with_sync(
        kind: ProfileKind,
        plan: &Plan,
        wheels: &Wheels,
        scale: u32,
        sync: SyncProducer,
    ) -> Result<Drives, ProfileError> {
        Self::configured(kind, plan, wheels, scale, sync, false)
    }

    /// As [`Drives::with_sync`]; with `counts_every_cycle`, drives that cannot report both
    /// position and speed every cycle report the position (CiA 402: position actual in TPDO1,
    /// velocity in TPDO2), for the estimator, which reads the encoder count every cycle.
    pub fn configured(
        kind: ProfileKind,
        plan: &Plan,
        wheels: &Wheels,
        scale: u32,
        sync: SyncProducer,
        counts_every_cycle: bool,
    ) -> Result<Drives, ProfileError> {
        for w in Wheel::BOTH {
            wheels
                .get(w)
                .validate()
                .map_err(|(field, reason)| ProfileError::Wheel {
                    wheel: w.name(),
                    field,
                    reason,
                })?;
        }
        match kind {
            ProfileKind::Wmr => Ok(Drives::Wmr(wmr::WmrDrives::new(plan, scale)?)),
            ProfileKind::Odrive => Ok(Drives::Odrive(odrive::OdriveDrives::new(
                wheels,
                plan.control_period_us(),
                scale,
            )?)),
            ProfileKind::Cia402 => {
                let timing = cia402::master::Timing {
                    period_us: plan.control_period_us() * u64::from(scale.max(1)),
                    scale,
                    sync_producer: sync == SyncProducer::Gateway,
                    feedback: if counts_every_cycle {
                        cia402::master::PdoFeedback::Position
                    } else {
                        cia402::master::PdoFeedback::Velocity
                    },
                };
                Ok(Drives::Cia402(cia402::master::Cia402Drives::new(
                    wheels, timing,
                )?))
            }
        }
    }

    pub fn kind(&self) -> ProfileKind {
        match self {
            Drives::Wmr(_) => ProfileKind::Wmr,
            Drives::Odrive(_) => ProfileKind::Odrive,
            Drives::Cia402(_) => ProfileKind::Cia402,
        }
    }

    /// The ids the drives send (what the kernel filters pass).
    pub fn rx_ids(&self, out: &mut Vec<CanId>) {
        match self {
            Drives::Wmr(d) => d.rx_ids(out),
            Drives::Odrive(d) => d.rx_ids(out),
            Drives::Cia402(d) => d.rx_ids(out),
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
            Drives::Odrive(d) => d.on_frame(t_us, f, counts, out),
            Drives::Cia402(d) => d.on_frame(t_us, f, counts, out),
        }
    }

    /// Every control period (not during a bus fault): start-up steps, SYNC, supervision.
    pub fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) -> Result<(), CodecError> {
        match self {
            Drives::Wmr(_) => Ok(()),
            Drives::Odrive(d) => d.on_tick(now_us, out),
            Drives::Cia402(d) => {
                d.on_tick(now_us, out);
                Ok(())
            }
        }
    }

    /// Right, left: each drive's state, error and what else its protocol reports.
    pub fn status(&self) -> [DriveStatus; 2] {
        match self {
            // The `wmr` drives report feedback only.
            Drives::Wmr(_) => [DriveStatus::UNKNOWN; 2],
            Drives::Odrive(d) => d.status(),
            Drives::Cia402(d) => d.status(),
        }
    }

    pub fn health(&self, now_us: u64) -> Health {
        match self {
            Drives::Wmr(d) => d.health(now_us),
            Drives::Odrive(d) => d.health(now_us),
            Drives::Cia402(d) => d.health(now_us),
        }
    }

    /// When both wheels' feedback of a new drive cycle is in: by how many control periods the
    /// drives' time moved on (≥ 1).
    pub fn take_cycle(&mut self) -> Option<u64> {
        match self {
            Drives::Wmr(d) => d.take_cycle(),
            Drives::Odrive(d) => d.take_cycle(),
            Drives::Cia402(d) => d.take_cycle(),
        }
    }

    /// The wheels' feedback of the last cycle, in wheel units (angles continuous).
    pub fn wheels(&mut self) -> [WheelState; 2] {
        match self {
            Drives::Wmr(d) => d.wheels(),
            Drives::Odrive(d) => d.wheels(),
            Drives::Cia402(d) => d.wheels(),
        }
    }

    pub fn command(
        &mut self,
        plan: &Plan,
        cmd: Command,
        now_us: u64,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        match self {
            Drives::Wmr(d) => d.command(plan, cmd, out),
            Drives::Odrive(d) => d.command(cmd, out),
            Drives::Cia402(d) => {
                d.command(cmd, now_us, out);
                Ok(())
            }
        }
    }

    /// The law's wheel torques [N·m] that the command frames the gateway sent for one control
    /// step carry, when they ran the law (for `wmr replay`); `None` otherwise.
    pub fn run_torques(&self, plan: &Plan, frames: &[Frame]) -> Option<[f64; 2]> {
        match self {
            Drives::Wmr(d) => frames.iter().find_map(|f| d.run_torques(plan, f)),
            Drives::Odrive(d) => d.run_torques(frames),
            Drives::Cia402(d) => d.run_torques(frames),
        }
    }

    /// What keeps a drive from running that the status frame cannot say (a failed start-up
    /// step), for the report: one line per drive.
    pub fn problems(&self) -> Vec<String> {
        match self {
            Drives::Cia402(d) => d.problems().map(|p| p.to_string()).collect(),
            _ => Vec::new(),
        }
    }

    /// After a bus fault: only frames received after it count.
    pub fn resync(&mut self) {
        match self {
            Drives::Wmr(d) => d.resync(),
            Drives::Odrive(d) => d.resync(),
            Drives::Cia402(d) => d.resync(),
        }
    }
}

/// The law's torques [N·m] a cycle's frames carried, one per wheel: only when both wheels got
/// one and they are not the zero of a hold (for replay).
fn run_pair(torques: [Option<f64>; 2]) -> Option<[f64; 2]> {
    match torques {
        [Some(r), Some(l)] if r != 0.0 || l != 0.0 => Some([r, l]),
        _ => None,
    }
}
