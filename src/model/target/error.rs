//! Why a target file cannot be used, with the file and line (or the scenario field) at fault:
//! the one error of reading, parsing and checking a target file.

use std::path::PathBuf;

/// Why a target file cannot be used: the file and the 1-based line at fault, or the scenario
/// field.
#[derive(Debug, thiserror::Error)]
pub enum TargetFileError {
    #[error("cannot read target file `{file}`: {source}")]
    Read {
        file: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    #[error("target file `{file}` is empty: it needs a header and at least two rows")]
    Empty { file: PathBuf },
    #[error(
        "`{file}` line {line}: header `{found}` is none of `t_s,x_m,y_m` (samples), `x_m,y_m` \
         (waypoints) or a ROS path with one `pose.position.x` and one `pose.position.y` column"
    )]
    Header {
        file: PathBuf,
        line: usize,
        found: String,
    },
    #[error("`{file}` line {line}: {found} fields, the header has {expected}")]
    Width {
        file: PathBuf,
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("`{file}` line {line}: `{column}` = `{text}` is not a number")]
    Number {
        file: PathBuf,
        line: usize,
        column: String,
        text: String,
    },
    #[error("`{file}` line {line}: `{column}` must be finite, got {value}")]
    NonFinite {
        file: PathBuf,
        line: usize,
        column: String,
        value: f64,
    },
    #[error("`{file}` line {line}: time must increase, got t_s = {t_s} after {previous_s}")]
    Time {
        file: PathBuf,
        line: usize,
        t_s: f64,
        previous_s: f64,
    },
    #[error("`{file}` line {line}: waypoint repeats the previous one")]
    Repeated { file: PathBuf, line: usize },
    #[error("`{file}` line {line}: {found} points, a {form} file needs at least {needed}")]
    TooFew {
        file: PathBuf,
        line: usize,
        found: usize,
        needed: usize,
        form: &'static str,
    },
    #[error(
        "`{file}` line {line}: {quantity} {value:.4} at t = {t_s:.3} s exceeds `{field}` = {limit}"
    )]
    Limit {
        file: PathBuf,
        line: usize,
        quantity: &'static str,
        field: &'static str,
        value: f64,
        limit: f64,
        t_s: f64,
    },
    #[error("`{field}` {reason}")]
    Spec { field: &'static str, reason: String },
}

impl TargetFileError {
    /// The scenario field at fault: a limit or a speed-profile field, else `target.path`.
    pub fn field(&self) -> &'static str {
        match self {
            TargetFileError::Limit { field, .. } | TargetFileError::Spec { field, .. } => field,
            _ => "target.path",
        }
    }

    /// The 1-based line of the file at fault, if a line is.
    pub fn line(&self) -> Option<usize> {
        match self {
            TargetFileError::Header { line, .. }
            | TargetFileError::Width { line, .. }
            | TargetFileError::Number { line, .. }
            | TargetFileError::NonFinite { line, .. }
            | TargetFileError::Time { line, .. }
            | TargetFileError::Repeated { line, .. }
            | TargetFileError::TooFew { line, .. }
            | TargetFileError::Limit { line, .. } => Some(*line),
            _ => None,
        }
    }
}
