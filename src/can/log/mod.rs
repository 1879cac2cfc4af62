//! candump logs of every frame in and out, and their replay through a law.

mod candump;
mod replay;

pub use candump::{Direction, LogLine, LogWriter, parse_line};
pub use replay::{ReplayReport, replay};
