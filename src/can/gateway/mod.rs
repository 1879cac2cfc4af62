//! The gateway: input supervision and the frames ↔ measurement mapping (pure logic), the
//! gateway's state machine (frames and times in, frames out; no sockets, so it is unit-tested
//! and replayed bit for bit), its config, its SocketCAN loop and its report.

mod config;
mod core;
mod io;
mod report;
pub(crate) mod sensing;
mod state;
mod stops;
mod target;
mod telemetry;

pub use config::{ConfigError, GatewayConfig, Loaded, TargetFrom};
pub use core::{CycleStatus, Fault, GatewayCore, GatewayState, Masks, TargetSource, TxFrames};
pub use io::{GatewayError, GatewayOptions, IoCounts, run_gateway};
pub use report::{FiguresReport, GatewayReport, Histogram, PosesReport, Quantiles};
pub use sensing::PoseFrameCounts;
pub use stops::{DEFAULT_RESTART_AFTER_STOP_MS, StopCounts};
pub use target::{TargetFrameCounts, TargetInput};
pub use telemetry::{
    StreamedTelemetry, TelemetryRequest, TelemetryStream, WhenFull, write_gateway_telemetry,
};
