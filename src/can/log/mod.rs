//! candump logs of every frame in and out, and their replay through a law.

mod candump;
mod replay;

pub use candump::{Entry, FrameDirection, LogError, LogLine, LogWriter, TICK_DEVICE, read_log};
pub use replay::{JUMP_PERIODS, ReplayError, ReplayReport, TimeJumps, replay};
