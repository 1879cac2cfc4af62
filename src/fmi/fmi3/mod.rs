//! FMI 3.0 co-simulation: the C types and the exported functions.

pub mod exports;
pub mod types;
