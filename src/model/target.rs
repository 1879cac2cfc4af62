//! Target trajectories (2.1) with analytic derivatives.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::{ModelError, finite};

/// The target D's position [m], velocity [m/s] and acceleration [m/s²] at one instant: the
/// "known motion" every law may use.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TargetState {
    pub pos_m: Vector2<f64>,
    pub vel_m_s: Vector2<f64>,
    pub acc_m_s2: Vector2<f64>,
}

/// (2.1): x_D = T_D t − R cos(υt) + x0,  y_D = β T_D t + R sin(υt) + y0.
///
/// The dissertation's examples (2.36), (3.51), (4.49) are R = 3 m, υ = 0.2 rad/s, T_D = 0,
/// x0 = 0, y0 = 0.5 m: a clockwise circle at 0.6 m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trajectory {
    /// T_D: drift speed along x [m/s].
    pub drift_m_s: f64,
    /// β: slope of the drift (y drift = β T_D) [-].
    pub drift_slope: f64,
    /// R: radius of the circular part [m].
    pub radius_m: f64,
    /// υ: angular rate of the circular part [rad/s].
    pub rate_rad_s: f64,
    pub x0_m: f64,
    pub y0_m: f64,
}

impl Trajectory {
    /// The circle of examples 2.1, 3.1 and 4.1.
    pub const CIRCLE: Trajectory = Trajectory {
        drift_m_s: 0.0,
        drift_slope: 0.0,
        radius_m: 3.0,
        rate_rad_s: 0.2,
        x0_m: 0.0,
        y0_m: 0.5,
    };

    pub fn validate(&self) -> Result<(), ModelError> {
        finite("target.drift_m_s", self.drift_m_s)?;
        finite("target.drift_slope", self.drift_slope)?;
        finite("target.radius_m", self.radius_m)?;
        finite("target.rate_rad_s", self.rate_rad_s)?;
        finite("target.x0_m", self.x0_m)?;
        finite("target.y0_m", self.y0_m)
    }

    /// Position, velocity and acceleration at `t_s`.
    pub fn at(&self, t_s: f64) -> TargetState {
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
