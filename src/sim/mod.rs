//! The simulator: the native closed loop, figures of merit, CSV and plots.

pub mod claims;
mod closed_loop;
mod metrics;
mod output;
pub mod plot;

pub use closed_loop::{Run, Sample, record_inputs, simulate};
pub use metrics::Figures;
pub use output::{compare_figure, figures_table, run_figure, write_csv};
