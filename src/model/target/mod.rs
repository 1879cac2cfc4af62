//! Target trajectories with analytic derivatives: the dissertation's family (2.1) and a
//! figure-eight whose speed and curvature vary, so that the dynamics the networks stand for are
//! excited (beyond the dissertation); and a target read from a file, a planner's output
//! (beyond the dissertation: [`file`]), or streamed by a planner ([`stream`]).

mod csv;
mod error;
mod file;
mod spline;
mod stream;
mod timing;
mod wheels;

pub use error::TargetFileError;
pub use file::{FileSpec, FileTarget, PathLimits};
pub use stream::{StreamError, TargetSample, TargetStream};
pub use wheels::{
    StreamDemand, TrackingGeometry, WheelDemand, WheelLimits, WheelMotion, wheel_demand,
    wheel_motion,
};

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::{ModelError, finite, positive};

/// The target D's position \[m\], velocity [m/s] and acceleration [m/s²] at one instant: the
/// "known motion" every law may use.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TargetState {
    /// [x_D, y_D] \[m\].
    pub pos_m: Vector2<f64>,
    /// [ẋ_D, ẏ_D] [m/s].
    pub vel_m_s: Vector2<f64>,
    /// [ẍ_D, ÿ_D] [m/s²].
    pub acc_m_s2: Vector2<f64>,
}

/// The target's motion, by shape (`shape = "drift-circle"`, `"figure-eight"` or `"file"` in
/// a scenario's `[target]` table). Not `Copy`: a file target shares its spline by reference
/// count, so a clone stays cheap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "kebab-case")]
pub enum Trajectory {
    /// `drift-circle`: the family (2.1).
    DriftCircle(DriftCircle),
    /// `figure-eight`: a lemniscate.
    FigureEight(FigureEight),
    /// `file`: samples or waypoints from a file.
    File(FileTarget),
}

/// (2.1): x_D = T_D t − R cos(υt) + x0,  y_D = β T_D t + R sin(υt) + y0.
///
/// The dissertation's examples (2.36), (3.51), (4.49) are R = 3 m, υ = 0.2 rad/s, T_D = 0,
/// x0 = 0, y0 = 0.5 m: a clockwise circle at 0.6 m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriftCircle {
    /// T_D: drift speed along x [m/s].
    pub drift_m_s: f64,
    /// β: slope of the drift (y drift = β T_D) [-].
    pub drift_slope: f64,
    /// R: radius of the circular part \[m\].
    pub radius_m: f64,
    /// υ: angular rate of the circular part [rad/s].
    pub rate_rad_s: f64,
    /// x of the centre \[m\].
    pub x0_m: f64,
    /// y of the centre \[m\].
    pub y0_m: f64,
}

/// A figure-eight (lemniscate of Gerono): x_D = x0 + A sin(ωt), y_D = y0 + B sin(2ωt).
///
/// Its speed ω·√(A² cos²ωt + 4B² cos²2ωt) and its curvature vary along the path: with A = 3 m,
/// B = 0.5 m the speed spans a factor √10 (0.32–1.0 m/s at ω = 0.316 rad/s) and the radius of
/// curvature falls to 1/3 m at the ends (x = x0 ± A).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureEight {
    /// A: half-length along x \[m\].
    pub half_length_m: f64,
    /// B: half-width along y \[m\].
    pub half_width_m: f64,
    /// ω: rate of the x motion (one figure per 2π/ω seconds) [rad/s].
    pub rate_rad_s: f64,
    /// x of the centre \[m\].
    pub x0_m: f64,
    /// y of the centre \[m\].
    pub y0_m: f64,
}

impl Trajectory {
    /// Its `shape` as a scenario names it.
    pub fn shape(&self) -> &'static str {
        match self {
            Trajectory::DriftCircle(_) => "drift-circle",
            Trajectory::FigureEight(_) => "figure-eight",
            Trajectory::File(_) => "file",
        }
    }

    /// The circle of examples 2.1, 3.1 and 4.1.
    pub const CIRCLE: Trajectory = Trajectory::DriftCircle(DriftCircle {
        drift_m_s: 0.0,
        drift_slope: 0.0,
        radius_m: 3.0,
        rate_rad_s: 0.2,
        x0_m: 0.0,
        y0_m: 0.5,
    });

    /// Checks the shape's numbers (finite, a positive radius or size, naming the field).
    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            Trajectory::DriftCircle(c) => {
                finite("target.drift_m_s", c.drift_m_s)?;
                finite("target.drift_slope", c.drift_slope)?;
                finite("target.radius_m", c.radius_m)?;
                finite("target.rate_rad_s", c.rate_rad_s)?;
                finite("target.x0_m", c.x0_m)?;
                finite("target.y0_m", c.y0_m)
            }
            Trajectory::FigureEight(f) => {
                positive("target.half_length_m", f.half_length_m)?;
                positive("target.half_width_m", f.half_width_m)?;
                finite("target.rate_rad_s", f.rate_rad_s)?;
                finite("target.x0_m", f.x0_m)?;
                finite("target.y0_m", f.y0_m)
            }
            // Checked when its file was read (FileTarget::load): there is no unchecked one.
            Trajectory::File(_) => Ok(()),
        }
    }

    /// Position, velocity and acceleration at `t_s`.
    pub fn at(&self, t_s: f64) -> TargetState {
        match self {
            Trajectory::DriftCircle(c) => c.at(t_s),
            Trajectory::FigureEight(f) => f.at(t_s),
            Trajectory::File(f) => f.at(t_s),
        }
    }
}

impl DriftCircle {
    fn at(&self, t_s: f64) -> TargetState {
        let (r, w, td) = (self.radius_m, self.rate_rad_s, self.drift_m_s);
        let (s, c) = (w * t_s).sin_cos();
        TargetState {
            pos_m: Vector2::new(
                td * t_s - r * c + self.x0_m,
                self.drift_slope * td * t_s + r * s + self.y0_m,
            ),
            vel_m_s: Vector2::new(td + r * w * s, self.drift_slope * td + r * w * c),
            acc_m_s2: Vector2::new(r * w * w * c, -r * w * w * s),
        }
    }
}

impl FigureEight {
    fn at(&self, t_s: f64) -> TargetState {
        let (a, b, w) = (self.half_length_m, self.half_width_m, self.rate_rad_s);
        let (s1, c1) = (w * t_s).sin_cos();
        let (s2, c2) = (2.0 * w * t_s).sin_cos();
        TargetState {
            pos_m: Vector2::new(self.x0_m + a * s1, self.y0_m + b * s2),
            vel_m_s: Vector2::new(a * w * c1, 2.0 * b * w * c2),
            acc_m_s2: Vector2::new(-a * w * w * s1, -4.0 * b * w * w * s2),
        }
    }
}
