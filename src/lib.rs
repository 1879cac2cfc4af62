//! wmr: slip-compensating motion control for differential-drive robots.
//!
//! The control laws of Nguyen Van Tinh's dissertation (2018) — adaptive computed torque with a
//! three-layer network (ch. 2), robust adaptive backstepping with a Gaussian wavelet network
//! (ch. 3), finite-time backstepping with an RBF network (ch. 4) — and the Fierro–Lewis baseline
//! they are compared against, as one pure-Rust core (`model`, `nets`, `laws`) behind thin
//! adapters (`sim`; the FMU's `fmi` and the CAN gateway's `can` behind the features of those names,
//! on by default; `fmi-models` is the FMU's models without its exported C functions). Equation
//! numbers in comments refer to the dissertation.
//!
//! # Example
//!
//! The circle of examples 2.1, 3.1 and 4.1 (a shipped scenario), run with the finite-time law of
//! ch. 4 and with the baseline, and their figures of merit over the scenario's windows:
//!
//! ```
//! use std::path::Path;
//!
//! use wmr::config::Scenario;
//! use wmr::laws::LawKind;
//! use wmr::sim::{RunStatus, simulate};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Paths are the package root's (scenarios/); a scenario is checked when it is loaded.
//! let mut scenario = Scenario::load(Path::new("scenarios/circle.toml"))?;
//! assert_eq!(scenario.default_law, LawKind::Ch4);
//!
//! let ch4 = simulate(&scenario, LawKind::Ch4)?;
//! assert_eq!(ch4.status, RunStatus::Completed);
//! let figures = ch4.figures(&scenario.metrics);
//! // Steady-state tracking error of the reference point M (README: 1.140e-3 m).
//! assert!(figures.ss_max_norm_e_m < 2e-3, "{figures:?}");
//!
//! // The baseline does not compensate the slip: a larger steady error on the same circle.
//! let baseline = simulate(&scenario, LawKind::Baseline)?;
//! let baseline_e_m = baseline.figures(&scenario.metrics).ss_max_norm_e_m;
//! assert!(baseline_e_m > figures.ss_max_norm_e_m, "{baseline_e_m} m");
//!
//! // A scenario is plain data: shorter runs for a sweep, the same law.
//! scenario.duration_s = 5.0;
//! let short = simulate(&scenario, LawKind::Ch4)?;
//! assert_eq!(short.samples.len(), 5000); // t = 0, 1 ms, …, 4.999 s
//! # Ok(())
//! # }
//! ```

// What is `pub` is the API of a user of the library, of the FMU binary (fmu/), of the Python
// extension (python/) and of the CAN face; everything else is `pub(crate)` or a private module
// whose public items are re-exported (`rule`, `record`, `telemetry`: by `config` and `sim`).
// Tests, benches and python/ use this API only (no back door: what they need is public and
// documented). `unreachable_pub` and `missing_docs` (Cargo.toml) and tests/house.rs (the list
// of public modules) keep it; docs/layout.md, "The public API".
pub mod campaign;
#[cfg(feature = "can")]
pub mod can;
pub mod config;
pub mod control;
pub mod estimation;
#[cfg(feature = "fmi-models")]
pub mod fmi;
pub mod laws;
pub mod model;
pub mod nets;
mod record;
mod rule;
pub mod sensors;
pub mod sim;
pub mod state;
mod telemetry;
