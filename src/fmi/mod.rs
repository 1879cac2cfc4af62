//! The FMU face: FMI 2.0 and FMI 3.0 co-simulation of two models, `WmrController` (the laws)
//! and `WmrRobot` (the plant with slip), from the one library (the cdylib of `fmu/`, which links
//! this face with the feature `fmi`; `fmi-models` leaves out the exported C functions).
//!
//! - `variables/`: one table per model, the single source of names, value references,
//!   units, causalities and start values;
//! - `xml/`: modelDescription.xml (2.0 and 3.0) and documentation/index.html from the tables;
//! - `instance/`: an instance's configuration, inputs, mode, logger and running core, and the
//!   serialized FMU state;
//! - `fmi2/`, `fmi3/`: the hand-declared C types and the `extern "C"` functions;
//! - `package/`: zipping the four `.fmu` files.
//!
//! Control logic stays in the core (`laws`, `model`); this is glue.

pub mod error;
pub mod fmi2;
pub mod fmi3;
// The C functions' guard and their shared bodies: only the exports (feature `fmi`) call them.
#[cfg(feature = "fmi")]
pub(crate) mod guard;
pub mod identity;
pub mod instance;
pub mod package;
pub mod scenario;
#[cfg(feature = "fmi")]
pub(crate) mod shared;
pub mod variables;
pub(crate) mod xml;
