//! candump logs of every frame in and out, with the gateway's ticks (their replay through a
//! law is `can::replay`).

mod candump;

pub use candump::{Entry, FrameDirection, LogError, LogLine, LogWriter, TICK_DEVICE, read_log};
