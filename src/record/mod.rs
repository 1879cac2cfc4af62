//! What a run records, whichever face ran it: one [`Sample`] per control instant (the
//! simulator's closed loop, the steps a CAN gateway ran), the figures of merit computed from
//! them, the time series' columns, and the MCAP telemetry file both faces write. Below the
//! faces, so that neither imports the other.

pub(crate) mod columns;
mod figures;
mod sample;
mod telemetry;

pub use figures::Figures;
pub(crate) use sample::NAN2;
pub use sample::{EstimateSample, Sample};
pub use telemetry::{
    BadTelemetryRate, TelemetryFileError, TelemetryRate, TelemetrySummary, telemetry_layout,
    write_telemetry, write_telemetry_file,
};
#[cfg(feature = "can")]
pub(crate) use telemetry::{SampleChannels, TelemetryFile, layout, ns, write_file};
