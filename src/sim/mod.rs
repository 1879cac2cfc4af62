//! The simulator: the native closed loop, figures of merit, CSV and plots.

pub mod claims;
mod claims_table;
mod closed_loop;
pub mod json;
mod output;
pub(crate) mod plot;
mod report;
mod status;
mod truth;

pub use claims_table::{ClaimsError, ConditionRow, claim_rows, claims_markdown, claims_text};
pub use closed_loop::{Run, record_frames, record_inputs, simulate, simulate_with};
pub use output::{
    compare_figure, estimator_table, figures_table, learning_table, run_figure, settling_table,
    write_csv,
};
pub use report::{Ablation, LawReport, RunEnd, run_with_ablation};
pub use status::{DIVERGED_EXIT_CODE, Divergence, DivergenceReason, RunStatus};
// What a run records lives below the faces (`record`, shared with the CAN gateway); the
// simulator's paths stay as they were.
pub use crate::record::{
    BadTelemetryRate, EstimateSample, Figures, Sample, TelemetryFileError, TelemetryRate,
    TelemetrySummary, telemetry_layout, write_telemetry, write_telemetry_file,
};
