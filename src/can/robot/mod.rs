//! The simulated robot node: the plant model plays both motor drivers (the drive side of the
//! configured profile), the IMU and localization on the bus (and, asked, the planner), so the gateway can be tried (and
//! tested) without hardware. A pure core ([`RobotCore`]) and its SocketCAN loop.
//!
//! "Robot" here is this emulated node on the bus; the plant it runs is `model::Plant`, the
//! same one the FMU exports as `WmrRobot` (`fmi::instance::robot`).

mod core;
pub mod drives;
mod faults;
mod node;
mod planner;

pub use core::{RobotCore, RobotReport, RobotSetupError};
pub use faults::{FaultKind, FaultParseError, FaultPlan};
pub use node::{RobotError, RobotOptions, run_robot};
