//! The simulated robot node: the plant model plays both motor drivers (the drive side of the
//! configured profile), the IMU and localization on the bus (and, asked, the planner), so the gateway can be tried (and
//! tested) without hardware. A pure core ([`RobotCore`]) and its SocketCAN loop.

mod core;
mod faults;
mod node;
mod planner;

pub use core::{DriveSim, RobotCore, RobotReport};
pub use faults::{FaultKind, FaultParseError, FaultPlan};
pub use node::{RobotError, RobotOptions, run_robot};
