//! What can go wrong behind the FMI, as typed errors; [`Fail`](super::instance::Fail) turns
//! them into a status and the message the importer's logger gets. Numbers print in their
//! shortest round-trip form (`{:?}`), never positionally.

use std::path::PathBuf;

use crate::config::ScenarioError;
use crate::laws::{LawError, StepError};
use crate::model::ModelError;
use crate::state::StateError;

/// Why an FMU call, its configuration or its packaging failed.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// The scenario cannot be used.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The `scenario` parameter names no usable scenario.
    #[error("parameter `scenario` = `{name}`: {reason}")]
    ScenarioName {
        /// The name given.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The scenario cannot be written as TOML (to bake it).
    #[error("cannot encode the scenario: {0}")]
    Encode(#[from] toml::ser::Error),
    /// The nominal robot cannot work.
    #[error("nominal robot: {0}")]
    Nominal(ModelError),
    /// The law cannot be built.
    #[error(transparent)]
    Law(#[from] LawError),
    /// The law's step failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// A value outside its variable's declared range.
    #[error("`{name}` = {value} is outside its declared range [{min}, {max}]")]
    OutOfRange {
        /// The variable's name.
        name: &'static str,
        /// The value, as printed.
        value: String,
        /// The declared minimum.
        min: String,
        /// The declared maximum.
        max: String,
    },
    /// A reading stamped after the controller's time.
    #[error(
        "`{name}` = {stamp_s:?} s is after the controller's time {now_s:?} s: a reading cannot be stamped in the future"
    )]
    FutureStamp {
        /// The variable's name.
        name: &'static str,
        /// The reading's stamp \[s\].
        stamp_s: f64,
        /// The controller's time \[s\].
        now_s: f64,
    },
    /// An output number the model does not have.
    #[error("the model has no output number {0}")]
    NoSuchOutput(usize),
    /// The plant's state would not be finite.
    #[error("the plant's state would not be finite at t = {t_s:?} s")]
    PlantNotFinite {
        /// The time \[s\].
        t_s: f64,
    },
    /// A serialized FMU state cannot be restored.
    #[error("cannot restore FMU state: {0}")]
    State(#[from] StateFormatError),
    /// A file cannot be read or written.
    #[error("cannot {what} `{path}`: {source}")]
    Io {
        /// What was being done (`read`, `write`).
        what: &'static str,
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The FMU binary to package is not found (where it was looked for).
    #[error("{0}")]
    NoLibrary(String),
    /// `SOURCE_DATE_EPOCH` is not a whole number of seconds.
    #[error("SOURCE_DATE_EPOCH = `{0}` is not a whole number of seconds")]
    SourceDateEpoch(String),
}

/// A serialized FMU state that does not fit this FMU.
#[derive(Debug, thiserror::Error)]
pub enum StateFormatError {
    /// Fewer bytes than the format needs.
    #[error("serialized FMU state is truncated")]
    Truncated,
    /// Not a wmr FMU state.
    #[error("not a serialized wmr FMU state (bad magic)")]
    BadMagic,
    /// Another format version.
    #[error("format version {found}, this FMU reads {expected}")]
    Version {
        /// What the state holds.
        found: u32,
        /// What this FMU expects.
        expected: u32,
    },
    /// The state of the other model.
    #[error("state of model code {found}, this instance is {expected}")]
    WrongModel {
        /// What the state holds.
        found: u32,
        /// What this FMU expects.
        expected: &'static str,
    },
    /// An unknown mode code.
    #[error("bad mode code {0}")]
    BadMode(u32),
    /// The bytes do not match their CRC-32.
    #[error(
        "serialized FMU state is damaged (CRC-32 {stored:#010x}, its bytes give {computed:#010x})"
    )]
    Checksum {
        /// The CRC-32 stored.
        stored: u32,
        /// The CRC-32 of the bytes.
        computed: u32,
    },
    /// A string that is not UTF-8.
    #[error("bad UTF-8 in FMU state")]
    Utf8,
    /// Bytes after the state.
    #[error("{0} stray bytes after the FMU state")]
    Stray(usize),
    /// A configuration with the wrong count of numbers.
    #[error("{what} configuration has {got} numbers, expected {expected}")]
    ConfigLength {
        /// Which configuration.
        what: &'static str,
        /// How many numbers it has.
        got: usize,
        /// What this FMU expects.
        expected: usize,
    },
    /// An unknown law code.
    #[error("bad law code {0:?}")]
    LawCode(f64),
    /// The controller's part is inconsistent (what).
    #[error("controller state: {0}")]
    Controller(&'static str),
    /// The robot's part is inconsistent (what).
    #[error("robot state: {0}")]
    Robot(&'static str),
    /// The inputs are inconsistent.
    #[error("bad inputs")]
    Inputs,
    /// The scenario text is not a scenario.
    #[error("scenario: {0}")]
    Scenario(#[from] toml::de::Error),
    /// A law's or the plant's numbers do not fit.
    #[error(transparent)]
    Words(#[from] StateError),
}
