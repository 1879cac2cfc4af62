//! A target read from a file (a planner's output): time-stamped samples, or waypoints timed by
//! the scenario's speed profile, interpolated by a cubic spline in x(t), y(t) and checked
//! against the motion the robot can follow (`[target.limits]`).
//!
//! Before the first knot the target holds the first point at rest, after the last knot the
//! last one. Waypoint files start and end at rest (ends "at rest", y' = 0: the held ends join
//! the spline with continuous position and velocity; the acceleration steps to 0 there).
//! Sample files take natural ends (y'' = 0 at both): the spline follows the planner's own
//! speed to the last sample; if that is not 0, the velocity steps to 0 where the hold begins.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::TargetState;
use super::csv::{self, Form, Row};
use super::error::TargetFileError;
use super::spline::{Axis, Ends, locate};
use super::timing::waypoint_times;
use crate::rule::Rule;

/// What the robot can follow: the target's file is refused where its spline asks for more.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathLimits {
    /// ‖ṗ_D‖ [m/s].
    pub max_speed_m_s: f64,
    /// ‖p̈_D‖, tangential and centripetal together [m/s²].
    pub max_acceleration_m_s2: f64,
    /// κ = |ẋÿ − ẏẍ|/‖ṗ‖³ [1/m], checked where the target moves at ≥ 10 % of
    /// `max_speed_m_s` (near a stop the spline's direction is not the path's: the velocity
    /// leaving a knot at rest points along its acceleration).
    pub max_curvature_per_m: f64,
}

/// The `[target]` table of `shape = "file"`: the file, the speed profile of a waypoint file,
/// the limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileSpec {
    /// The CSV file; relative to the scenario file that names it.
    pub path: PathBuf,
    /// Cruise speed of a waypoint file [m/s] (waypoint and ROS path files only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cruise_m_s: Option<f64>,
    /// Tangential acceleration and braking of a waypoint file [m/s²].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel_m_s2: Option<f64>,
    /// The file's timing stretched by this factor (> 0; 1 when absent): its path kept, its
    /// speeds divided by it. The scenario loader raises it where the target asks more than
    /// the wheels' `[wheel_limits]` give, and says so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_scale: Option<f64>,
    /// What the path must not exceed (`[target.limits]`), checked at load.
    pub limits: PathLimits,
}

/// The speed profile of a waypoint file, checked.
#[derive(Debug, Clone, Copy)]
struct Profile {
    cruise_m_s: f64,
    accel_m_s2: f64,
}

/// The margin the waypoint timing keeps below the lateral acceleration the limits leave, for
/// the spline's overshoot around the profile it interpolates.
const LATERAL_MARGIN: f64 = 0.8;
/// Curvature is checked where the target moves at least this fraction of the speed limit.
const CURVATURE_MIN_SPEED: f64 = 0.1;
/// Points per segment the limits are checked at, besides the knots.
const CHECKS_PER_SEGMENT: u32 = 16;

/// The spline through the file's points.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PathSpline {
    t_s: Vec<f64>,
    /// The knots' times as the file gives them (before `time_scale`): a re-timing starts
    /// from these, so that it equals loading the file at the new scale bit for bit.
    file_t_s: Vec<f64>,
    x: Axis,
    y: Axis,
    ends: Ends,
}

/// A file target: its declaration and its spline, shared (a clone allocates nothing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FileSpec", into = "FileSpec")]
pub struct FileTarget {
    shared: Arc<Loaded>,
}

#[derive(Debug, PartialEq)]
struct Loaded {
    spec: FileSpec,
    spline: PathSpline,
}

impl From<FileTarget> for FileSpec {
    fn from(t: FileTarget) -> FileSpec {
        t.shared.spec.clone()
    }
}

impl TryFrom<FileSpec> for FileTarget {
    type Error = TargetFileError;
    fn try_from(spec: FileSpec) -> Result<FileTarget, TargetFileError> {
        FileTarget::load(spec)
    }
}

impl FileTarget {
    /// Reads and checks `spec.path` (as given: the scenario loader resolves it against the
    /// scenario's folder).
    pub fn load(spec: FileSpec) -> Result<FileTarget, TargetFileError> {
        // The declaration first: a bad limit is named even when the file is missing.
        check_spec(&spec)?;
        let file = spec.path.clone();
        let text = std::fs::read_to_string(&file).map_err(|source| TargetFileError::Read {
            file: file.clone(),
            source,
        })?;
        Self::from_text(spec, &text)
    }

    /// As [`FileTarget::load`], with the file's contents given.
    pub fn from_text(spec: FileSpec, text: &str) -> Result<FileTarget, TargetFileError> {
        let file = spec.path.as_path();
        let profile = check_spec(&spec)?;
        let table = csv::parse(file, text)?;
        let too_few = |needed: usize, form: &'static str| TargetFileError::TooFew {
            file: file.into(),
            line: table.last_line,
            found: table.rows.len(),
            needed,
            form,
        };
        let (times, ends) = match (table.form, profile) {
            (Form::Samples, None) => {
                if table.rows.len() < 2 {
                    return Err(too_few(2, "samples"));
                }
                check_times(file, &table.rows)?;
                let t: Vec<f64> = table.rows.iter().map(|r| r.t_s).collect();
                (t, Ends::Natural)
            }
            (Form::Samples, Some(_)) => {
                return Err(TargetFileError::Spec {
                    field: "target.cruise_m_s",
                    reason: format!(
                        "applies to waypoint files; `{}` holds time-stamped samples",
                        file.display()
                    ),
                });
            }
            (Form::Waypoints | Form::RosPath, None) => {
                return Err(TargetFileError::Spec {
                    field: "target.cruise_m_s",
                    reason: format!(
                        "is needed (with `target.accel_m_s2`): `{}` holds waypoints",
                        file.display()
                    ),
                });
            }
            (Form::Waypoints | Form::RosPath, Some(p)) => {
                let form = if table.form == Form::RosPath {
                    "ROS path"
                } else {
                    "waypoints"
                };
                if table.rows.len() < 3 {
                    return Err(too_few(3, form));
                }
                check_distinct(file, &table.rows)?;
                let points: Vec<[f64; 2]> = table.rows.iter().map(|r| [r.x_m, r.y_m]).collect();
                let a = spec.limits.max_acceleration_m_s2;
                let lateral = LATERAL_MARGIN * (a * a - p.accel_m_s2 * p.accel_m_s2).sqrt();
                let t = waypoint_times(&points, p.cruise_m_s, p.accel_m_s2, lateral);
                (t, Ends::AtRest)
            }
        };
        let xs: Vec<f64> = table.rows.iter().map(|r| r.x_m).collect();
        let ys: Vec<f64> = table.rows.iter().map(|r| r.y_m).collect();
        let spline = PathSpline::new(times, spec.time_scale.unwrap_or(1.0), &xs, &ys, ends);
        let lines: Vec<usize> = table.rows.iter().map(|r| r.line).collect();
        spline.check_limits(file, &lines, &spec.limits)?;
        Ok(FileTarget {
            shared: Arc::new(Loaded { spec, spline }),
        })
    }

    /// The declaration (the file's path as resolved).
    pub fn spec(&self) -> &FileSpec {
        &self.shared.spec
    }

    /// The same target declared at another path (an FMU packs the file under its own name).
    pub fn relocated(&self, path: PathBuf) -> FileTarget {
        let spec = FileSpec {
            path,
            ..self.shared.spec.clone()
        };
        FileTarget {
            shared: Arc::new(Loaded {
                spec,
                spline: self.shared.spline.clone(),
            }),
        }
    }

    /// The same path with its timing stretched to `time_scale` (of the file's own timing):
    /// knot times scaled, the spline rebuilt through the same points with the same ends, so
    /// the path is the same curve and every speed is divided by the change. Equal to loading
    /// the file with `time_scale` declared.
    pub fn retimed(&self, time_scale: f64) -> FileTarget {
        let old = &self.shared.spline;
        let n = old.t_s.len();
        let xs: Vec<f64> = (0..n).map(|k| old.x.knot(k)).collect();
        let ys: Vec<f64> = (0..n).map(|k| old.y.knot(k)).collect();
        FileTarget {
            shared: Arc::new(Loaded {
                spec: FileSpec {
                    time_scale: Some(time_scale),
                    ..self.shared.spec.clone()
                },
                spline: PathSpline::new(old.file_t_s.clone(), time_scale, &xs, &ys, old.ends),
            }),
        }
    }

    /// The factor the file's timing is stretched by (1 when not).
    pub fn time_scale(&self) -> f64 {
        self.shared.spec.time_scale.unwrap_or(1.0)
    }

    /// The knots' times \[s\]: the first and last bound the spline.
    pub fn knot_times_s(&self) -> &[f64] {
        &self.shared.spline.t_s
    }

    /// Position, velocity and acceleration at `t_s`; no allocation.
    pub fn at(&self, t_s: f64) -> TargetState {
        self.shared.spline.at(t_s)
    }
}

impl PathSpline {
    /// The spline through (`file_t_s` × `time_scale`, `xs`, `ys`).
    fn new(file_t_s: Vec<f64>, time_scale: f64, xs: &[f64], ys: &[f64], ends: Ends) -> PathSpline {
        let t_s: Vec<f64> = if time_scale == 1.0 {
            file_t_s.clone()
        } else {
            file_t_s.iter().map(|t| t * time_scale).collect()
        };
        PathSpline {
            x: Axis::new(&t_s, xs, ends),
            y: Axis::new(&t_s, ys, ends),
            t_s,
            file_t_s,
            ends,
        }
    }

    fn at(&self, t_s: f64) -> TargetState {
        let last = self.t_s.len() - 1;
        let Some((i, b)) = locate(&self.t_s, t_s) else {
            let k = if t_s < self.t_s[0] { 0 } else { last };
            return TargetState {
                pos_m: Vector2::new(self.x.knot(k), self.y.knot(k)),
                ..TargetState::default()
            };
        };
        let (x, y) = (self.x.eval(i, b), self.y.eval(i, b));
        let pos_m = if t_s == self.t_s[last] {
            // The last knot exactly, not the last segment's cubic evaluated at its end.
            Vector2::new(self.x.knot(last), self.y.knot(last))
        } else {
            Vector2::new(x.value, y.value)
        };
        TargetState {
            pos_m,
            vel_m_s: Vector2::new(x.rate, y.rate),
            acc_m_s2: Vector2::new(x.accel, y.accel),
        }
    }

    /// Speed, acceleration and curvature at the knots and between them against `limits`;
    /// a violation names the line of the nearer knot.
    fn check_limits(
        &self,
        file: &Path,
        lines: &[usize],
        limits: &PathLimits,
    ) -> Result<(), TargetFileError> {
        for i in 0..self.t_s.len() - 1 {
            let h = self.t_s[i + 1] - self.t_s[i];
            for k in 0..=CHECKS_PER_SEGMENT {
                let b = h * f64::from(k) / f64::from(CHECKS_PER_SEGMENT);
                let (x, y) = (self.x.eval(i, b), self.y.eval(i, b));
                let speed = x.rate.hypot(y.rate);
                let acc = x.accel.hypot(y.accel);
                let curvature = if speed >= CURVATURE_MIN_SPEED * limits.max_speed_m_s {
                    (x.rate * y.accel - y.rate * x.accel).abs() / speed.powi(3)
                } else {
                    0.0
                };
                let checks = [
                    (
                        "speed",
                        "target.limits.max_speed_m_s",
                        speed,
                        limits.max_speed_m_s,
                    ),
                    (
                        "acceleration",
                        "target.limits.max_acceleration_m_s2",
                        acc,
                        limits.max_acceleration_m_s2,
                    ),
                    (
                        "curvature",
                        "target.limits.max_curvature_per_m",
                        curvature,
                        limits.max_curvature_per_m,
                    ),
                ];
                for (quantity, field, value, limit) in checks {
                    // Not `value > limit`: a spline through points near f64::MAX overflows
                    // to NaN, which compares false (found by tests/target_fuzz.rs).
                    #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must fail, as said above.
                    if !(value <= limit) {
                        let line = if 2.0 * b < h { lines[i] } else { lines[i + 1] };
                        return Err(TargetFileError::Limit {
                            file: file.into(),
                            line,
                            quantity,
                            field,
                            value,
                            limit,
                            t_s: self.t_s[i] + b,
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// The limits and speed profile as declared: positive, the profile within the limits.
fn check_spec(spec: &FileSpec) -> Result<Option<Profile>, TargetFileError> {
    let l = &spec.limits;
    let value = |field: &'static str, v: f64| {
        if Rule::Positive.holds(v) {
            Ok(())
        } else {
            Err(TargetFileError::Spec {
                field,
                reason: format!("{}, got {v}", Rule::Positive),
            })
        }
    };
    value("target.limits.max_speed_m_s", l.max_speed_m_s)?;
    value(
        "target.limits.max_acceleration_m_s2",
        l.max_acceleration_m_s2,
    )?;
    value("target.limits.max_curvature_per_m", l.max_curvature_per_m)?;
    if let Some(k) = spec.time_scale {
        value("target.time_scale", k)?;
    }
    let (cruise, accel) = match (spec.cruise_m_s, spec.accel_m_s2) {
        (None, None) => return Ok(None),
        (Some(c), Some(a)) => (c, a),
        (_, None) => {
            return Err(TargetFileError::Spec {
                field: "target.accel_m_s2",
                reason: "is needed with `target.cruise_m_s`".into(),
            });
        }
        (None, _) => {
            return Err(TargetFileError::Spec {
                field: "target.cruise_m_s",
                reason: "is needed with `target.accel_m_s2`".into(),
            });
        }
    };
    value("target.cruise_m_s", cruise)?;
    value("target.accel_m_s2", accel)?;
    if cruise > l.max_speed_m_s {
        return Err(TargetFileError::Spec {
            field: "target.cruise_m_s",
            reason: format!(
                "{cruise} exceeds `target.limits.max_speed_m_s` = {}",
                l.max_speed_m_s
            ),
        });
    }
    if accel >= l.max_acceleration_m_s2 {
        return Err(TargetFileError::Spec {
            field: "target.accel_m_s2",
            reason: format!(
                "{accel} leaves no centripetal acceleration below \
                 `target.limits.max_acceleration_m_s2` = {}",
                l.max_acceleration_m_s2
            ),
        });
    }
    Ok(Some(Profile {
        cruise_m_s: cruise,
        accel_m_s2: accel,
    }))
}

/// Sample times strictly increasing.
fn check_times(file: &Path, rows: &[Row]) -> Result<(), TargetFileError> {
    for w in rows.windows(2) {
        if w[1].t_s <= w[0].t_s {
            return Err(TargetFileError::Time {
                file: file.into(),
                line: w[1].line,
                t_s: w[1].t_s,
                previous_s: w[0].t_s,
            });
        }
    }
    Ok(())
}

/// No waypoint equal to the one before it (a segment of length 0 has no direction).
fn check_distinct(file: &Path, rows: &[Row]) -> Result<(), TargetFileError> {
    for w in rows.windows(2) {
        if w[1].x_m == w[0].x_m && w[1].y_m == w[0].y_m {
            return Err(TargetFileError::Repeated {
                file: file.into(),
                line: w[1].line,
            });
        }
    }
    Ok(())
}
