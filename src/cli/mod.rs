//! The binary's commands that are more than a call into the library (kept out of the library:
//! the FMU and Python libraries link neither clap nor a progress bar for them).

pub(crate) mod campaign;
