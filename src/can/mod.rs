//! The CAN face: the protocol defined once in `can-dbc/wmr.dbc`, a SocketCAN gateway that runs
//! a law of the core on the bus, a simulated robot node, candump logs and their replay. Its
//! rooms, lowest first (`tests/house.rs` keeps the order):
//!
//! - `frame`, [`TxFrames`], `rt`, [`socket`]: frames, the frames one event sends, the
//!   real-time setup, SocketCAN;
//! - [`protocol`]: the DBC parsed (can-dbc) into a precompiled plan, its codec, AUTOSAR E2E
//!   profile 2 (CRC-8H2F + alive counter), the bus load, single-turn angles;
//! - [`supervision`]: every input's checks and timeout, frame pairs; [`log`]: candump lines
//!   (write and parse) with the gateway's ticks;
//! - [`profile`]: one [`profile::DriveProfile`] per kind of motor driver (wmr, odrive, cia402),
//!   the gateway's master side;
//! - [`robot::drives`]: each profile's emulated drives; [`drives`]: the one registration of
//!   both;
//! - `mapping`: frames ↔ the core's measurement (sensors, commander, status, target);
//!   `sensing`: what a scenario's sensor models ask of the bus;
//! - [`gateway`]: the gateway's state machine (pure: frames and times in, frames out), generic
//!   over its profile, its config, its SocketCAN loop and report; [`robot`]: the plant playing
//!   the drives, the IMU, localization and the planner;
//! - [`replay`]: a gateway's log through the same state machine and law.

pub mod drives;
pub(crate) mod frame;
pub mod gateway;
pub mod log;
pub(crate) mod mapping;
pub mod profile;
pub mod protocol;
pub mod replay;
pub mod robot;
pub(crate) mod rt;
pub(crate) mod sensing;
pub mod socket;
pub mod supervision;
mod tx;

pub use frame::{CanId, Frame};
pub use tx::TxFrames;
