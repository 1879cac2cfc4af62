//! What can go wrong behind the FMI, as typed errors; [`Fail`](super::instance::Fail) turns
//! them into a status and the message the importer's logger gets. Numbers print in their
//! shortest round-trip form (`{:?}`), never positionally.

use std::path::PathBuf;

use crate::config::ScenarioError;
use crate::laws::{LawError, StepError};
use crate::model::ModelError;
use crate::state::StateError;

#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("parameter `scenario` = `{name}`: {reason}")]
    ScenarioName { name: String, reason: String },
    #[error("cannot encode the scenario: {0}")]
    Encode(#[from] toml::ser::Error),
    #[error("nominal robot: {0}")]
    Nominal(ModelError),
    #[error(transparent)]
    Law(#[from] LawError),
    #[error(transparent)]
    Step(#[from] StepError),
    #[error("`{name}` = {value} is outside its declared range [{min}, {max}]")]
    OutOfRange {
        name: &'static str,
        value: String,
        min: String,
        max: String,
    },
    #[error(
        "`{name}` = {stamp_s:?} s is after the controller's time {now_s:?} s: a reading cannot be stamped in the future"
    )]
    FutureStamp {
        name: &'static str,
        stamp_s: f64,
        now_s: f64,
    },
    #[error("the model has no output number {0}")]
    NoSuchOutput(usize),
    #[error("the plant's state would not be finite at t = {t_s:?} s")]
    PlantNotFinite { t_s: f64 },
    #[error("cannot restore FMU state: {0}")]
    State(#[from] StateFormatError),
    #[error("cannot {what} `{path}`: {source}")]
    Io {
        what: &'static str,
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    NoLibrary(String),
    #[error("SOURCE_DATE_EPOCH = `{0}` is not a whole number of seconds")]
    SourceDateEpoch(String),
}

/// A serialized FMU state that does not fit this FMU.
#[derive(Debug, thiserror::Error)]
pub enum StateFormatError {
    #[error("serialized FMU state is truncated")]
    Truncated,
    #[error("not a serialized wmr FMU state (bad magic)")]
    BadMagic,
    #[error("format version {found}, this FMU reads {expected}")]
    Version { found: u32, expected: u32 },
    #[error("state of model code {found}, this instance is {expected}")]
    WrongModel { found: u32, expected: &'static str },
    #[error("bad mode code {0}")]
    BadMode(u32),
    #[error(
        "serialized FMU state is damaged (CRC-32 {stored:#010x}, its bytes give {computed:#010x})"
    )]
    Checksum { stored: u32, computed: u32 },
    #[error("bad UTF-8 in FMU state")]
    Utf8,
    #[error("{0} stray bytes after the FMU state")]
    Stray(usize),
    #[error("{what} configuration has {got} numbers, expected {expected}")]
    ConfigLength {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("bad law code {0:?}")]
    LawCode(f64),
    #[error("controller state: {0}")]
    Controller(&'static str),
    #[error("robot state: {0}")]
    Robot(&'static str),
    #[error("bad inputs")]
    Inputs,
    #[error("scenario: {0}")]
    Scenario(#[from] toml::de::Error),
    #[error(transparent)]
    Words(#[from] StateError),
}
