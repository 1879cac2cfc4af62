//! The FMU binary: a cdylib of the core with its `fmi` face. It adds no code: rustc exports
//! from a cdylib every `#[no_mangle]` function of the crates it links, here the FMI 2.0 and 3.0
//! functions of `wmr::fmi::fmi2::exports` and `wmr::fmi::fmi3::exports` (scripts/test-fmu
//! checks the symbol list against the FMI headers' functions). The `use` links the core: a
//! dependency nothing names is not linked at all.

use wmr as _;
