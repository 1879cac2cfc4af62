//! The simulated robot node: the plant model plays both motor drivers, the IMU and
//! localization on the bus, so the gateway can be tried (and tested) without hardware.

mod faults;
mod node;

pub use faults::{FaultKind, FaultPlan};
pub use node::{RobotOptions, run_robot};
