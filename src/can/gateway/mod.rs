//! The gateway: input supervision and the frames ↔ measurement mapping (pure logic), the
//! gateway's state machine (frames and times in, frames out; no sockets, so it is unit-tested
//! and replayed bit for bit), and its SocketCAN loop.

mod core;
mod io;
mod mapping;
mod supervision;

pub use core::{Fault, GatewayCore, GatewayState, TxFrames};
pub use io::{GatewayConfig, GatewayOptions, run_gateway};
pub use mapping::{AngleUnwrap, FeedbackMap, wrap_two_pi};
pub use supervision::{Input, Reject, RejectCounts, Supervisor};
