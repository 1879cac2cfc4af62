//! wmr: slip-compensating motion control for differential-drive robots.
//!
//! The control laws of Nguyen Van Tinh's dissertation (2018) — adaptive computed torque with a
//! three-layer network (ch. 2), robust adaptive backstepping with a Gaussian wavelet network
//! (ch. 3), finite-time backstepping with an RBF network (ch. 4) — and the Fierro–Lewis baseline
//! they are compared against, as one pure-Rust core (`model`, `nets`, `laws`) behind thin
//! adapters (`sim`; the FMU's `fmi` and the CAN gateway's `can` behind the features of those names,
//! on by default; `fmi-models` is the FMU's models without its exported C functions). Equation
//! numbers in comments refer to the dissertation.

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
pub mod record;
pub mod rule;
pub mod sensors;
pub mod sim;
pub mod state;
pub mod telemetry;
