//! Why a target file cannot be used, with the file and line (or the scenario field) at fault:
//! the one error of reading, parsing and checking a target file.

use std::path::PathBuf;

/// Why a target file cannot be used: the file and the 1-based line at fault, or the scenario
/// field.
#[derive(Debug, thiserror::Error)]
pub enum TargetFileError {
    /// The file cannot be read.
    #[error("cannot read target file `{file}`: {source}")]
    Read {
        /// The target file.
        file: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file has no rows.
    #[error("target file `{file}` is empty: it needs a header and at least two rows")]
    Empty {
        /// The target file.
        file: PathBuf,
    },
    /// The header is none of the forms.
    #[error(
        "`{file}` line {line}: header `{found}` is none of `t_s,x_m,y_m` (samples), `x_m,y_m` \
         (waypoints) or a ROS path with one `pose.position.x` and one `pose.position.y` column"
    )]
    Header {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
        /// The header as written.
        found: String,
    },
    /// A row has not as many fields as the header.
    #[error("`{file}` line {line}: {found} fields, the header has {expected}")]
    Width {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
        /// The header's field count.
        expected: usize,
        /// The row's field count.
        found: usize,
    },
    /// A field is not a number.
    #[error("`{file}` line {line}: `{column}` = `{text}` is not a number")]
    Number {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
        /// The column's name.
        column: String,
        /// The field as written.
        text: String,
    },
    /// A number is NaN or infinite.
    #[error("`{file}` line {line}: `{column}` must be finite, got {value}")]
    NonFinite {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
        /// The column's name.
        column: String,
        /// The value.
        value: f64,
    },
    /// A sample's time does not increase.
    #[error("`{file}` line {line}: time must increase, got t_s = {t_s} after {previous_s}")]
    Time {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
        /// The row's time \[s\].
        t_s: f64,
        /// The time of the row before \[s\].
        previous_s: f64,
    },
    /// A waypoint repeats the one before.
    #[error("`{file}` line {line}: waypoint repeats the previous one")]
    Repeated {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
    },
    /// Too few points for the form.
    #[error("`{file}` line {line}: {found} points, a {form} file needs at least {needed}")]
    TooFew {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
        /// How many points the file has.
        found: usize,
        /// The least the form needs.
        needed: usize,
        /// The file's form (samples, waypoints, ROS path).
        form: &'static str,
    },
    /// The path asks more than a limit of `target.limits`.
    #[error(
        "`{file}` line {line}: {quantity} {value:.4} at t = {t_s:.3} s exceeds `{field}` = {limit}"
    )]
    Limit {
        /// The target file.
        file: PathBuf,
        /// The 1-based line at fault.
        line: usize,
        /// The quantity (speed, acceleration, curvature).
        quantity: &'static str,
        /// The scenario field at fault.
        field: &'static str,
        /// The path's value (the limit's unit).
        value: f64,
        /// The limit.
        limit: f64,
        /// When the path exceeds it \[s\].
        t_s: f64,
    },
    /// A speed-profile field of the scenario cannot work.
    #[error("`{field}` {reason}")]
    Spec {
        /// The scenario field at fault.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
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
