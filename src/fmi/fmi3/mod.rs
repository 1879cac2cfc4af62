//! FMI 3.0 co-simulation: the C types and the exported functions.

// The `#[no_mangle]` C functions: with the feature `fmi` alone (not `fmi-models`), so that
// only a library meant as the FMU binary (fmu/) exports them.
#[cfg(feature = "fmi")]
pub mod exports;
pub mod types;
