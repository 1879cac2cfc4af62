//! The robot: parameters, slip kinematics (1.8), the target in the body frame (2.6–2.8),
//! the dynamics (1.23), slip and disturbance profiles, target trajectories and the plant.
//!
//! Pure functions of state and time: no I/O, no allocation.

mod dynamics;
mod kinematics;
mod measurement;
mod params;
mod plant;
mod profiles;
mod target;

pub use dynamics::{Dynamics, velocity_terms};
pub use kinematics::{
    BodyTwist, body_twist, chi, h_inverse, h_matrix, h_rate, pose_rate, psi1, psi2, rotate_to_body,
    yaw_rotation_rate, zeta, zeta_rate, zeta_rate_of_motion,
};
pub use measurement::{Measurement, Reading, TargetComponent};
pub use params::RobotParams;
pub use plant::{Plant, PlantState};
pub use profiles::{Disturbance, Payload, SlipPatch, SlipProfile};
pub use target::{
    DriftCircle, FigureEight, FileSpec, FileTarget, PathLimits, StreamDemand, StreamError,
    TargetFileError, TargetSample, TargetState, TargetStream, TrackingGeometry, Trajectory,
    WheelDemand, WheelLimits, WheelMotion, wheel_demand, wheel_motion,
};

use nalgebra::Vector3;

use crate::rule::{BadValue, Rule};

/// Planar pose of the axle midpoint M: position \[m\] and heading θ \[rad\].
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// x of M \[m\].
    pub x_m: f64,
    /// y of M \[m\].
    pub y_m: f64,
    /// θ, the heading \[rad\].
    pub theta_rad: f64,
}

/// Slip at time t: velocities [γ̇_R, γ̇_L, η̇] in m/s (right and left longitudinal, lateral,
/// (1.9–1.11)) and their time derivatives in m/s². Known to the plant only, never to a law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Slip {
    /// [γ̇_R, γ̇_L, η̇] [m/s].
    pub velocity_m_s: Vector3<f64>,
    /// Their time derivatives [m/s²].
    pub acceleration_m_s2: Vector3<f64>,
}

/// A model parameter that is not physical.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A number outside its rule.
    #[error(transparent)]
    Value(#[from] BadValue),
    /// A combination of fields that cannot work.
    #[error("`{field}`: {reason}")]
    Invalid {
        /// The field's dotted name.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
}

/// Checks that `value` is finite, naming `field` otherwise.
pub(crate) fn finite(field: &str, value: f64) -> Result<(), ModelError> {
    Ok(Rule::Finite.check(field, value)?)
}

/// Checks that `value` is finite and > 0, naming `field` otherwise.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), ModelError> {
    Ok(Rule::Positive.check(field, value)?)
}
