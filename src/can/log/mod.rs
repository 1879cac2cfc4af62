//! candump logs of every frame in and out, and their replay through a law.

mod candump;
mod replay;

pub use candump::{Direction, Entry, LogError, LogLine, LogWriter, read_log};
pub use replay::{ReplayError, ReplayReport, replay};
