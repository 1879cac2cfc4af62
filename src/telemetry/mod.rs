//! Telemetry to look at in a viewer one already uses: an MCAP file (Foxglove's container, also
//! rosbag2's) of JSON messages with JSON schemas, which Foxglove shows without plugins, and a
//! Foxglove layout to open beside it.
//!
//! This module knows channels, messages and the Foxglove schemas, nothing of what a face
//! records: `record::telemetry` declares the topics of a run's samples (a simulation's, a CAN
//! gateway's) and fills them, the gateway adds its own. Chunks are left uncompressed: no C
//! library joins the build (the FMU is linked from the same crate), and a reader needs nothing
//! beyond the MCAP format.

mod foxglove;
mod layout;
mod writer;

pub(crate) use foxglove::{FRAME_TRANSFORM, POSE_IN_FRAME, Pose2d, frame_transform, pose_in_frame};
pub(crate) use layout::{Layout, Plot};
pub(crate) use writer::{Channel, Fields, TelemetryError, TelemetryWriter, numbers_schema};
