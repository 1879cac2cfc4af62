//! The simulator: scenarios, the native closed loop, figures of merit, CSV and plots.

mod closed_loop;
mod metrics;
mod output;
pub mod plot;
mod scenario;

pub use closed_loop::{Run, Sample, record_inputs, simulate};
pub use metrics::Figures;
pub use output::{compare_figure, figures_table, run_figure, write_csv};
pub use scenario::{Actuator, MetricWindows, Scenario, ScenarioError, Uncertainty};
