//! The CAN face: the protocol defined once in `can-dbc/wmr.dbc`, a SocketCAN gateway that runs
//! a law of the core on the bus, a simulated robot node, candump logs and their replay.
//!
//! - [`protocol`]: the DBC parsed (can-dbc) into a precompiled plan, its codec, AUTOSAR E2E
//!   profile 2 (CRC-8H2F + alive counter), the bus load;
//! - [`gateway`]: input supervision and the frames ↔ measurement mapping (pure logic), the
//!   gateway's state machine (pure: frames and times in, frames out), its SocketCAN loop;
//! - [`robot`]: the plant playing both motor drivers, the IMU and localization;
//! - [`log`]: candump log lines (write and parse) and the replay of a log through a law;
//! - [`sensing`]: what a scenario's sensor models ask of the bus, checked before either side
//!   runs them.

pub mod drives;
pub mod frame;
pub mod gateway;
pub mod log;
pub mod mapping;
pub mod profile;
pub mod protocol;
pub mod robot;
pub mod rt;
pub mod sensing;
pub mod socket;
pub mod supervision;
mod tx;

pub use frame::{CanId, Frame};
pub use tx::TxFrames;
