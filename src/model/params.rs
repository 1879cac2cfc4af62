//! Robot parameters and the constant matrices of the dynamics (1.23).

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use super::ModelError;

/// Physical parameters of a differential-drive robot with a caster (Fig. 1.1).
///
/// M is the midpoint of the wheel axle, G the centre of mass, `com_offset_m` ahead of M.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotParams {
    /// m: total mass \[kg\].
    pub mass_kg: f64,
    /// I_G: yaw inertia about the centre of mass G [kg·m²].
    pub yaw_inertia_kg_m2: f64,
    /// a: distance from M forward to G \[m\].
    pub com_offset_m: f64,
    /// r: wheel radius \[m\].
    pub wheel_radius_m: f64,
    /// b: half of the axle length \[m\].
    pub half_track_m: f64,
    /// I_w: spin inertia of one wheel with its rotor [kg·m²].
    pub wheel_inertia_kg_m2: f64,
}

impl RobotParams {
    /// The project's reference robot (`shared/spec/reference-scenario.md`): chosen values,
    /// not the dissertation's, which are not available.
    pub const REFERENCE: RobotParams = RobotParams {
        mass_kg: 12.0,
        yaw_inertia_kg_m2: 0.6,
        com_offset_m: 0.05,
        wheel_radius_m: 0.10,
        half_track_m: 0.20,
        wheel_inertia_kg_m2: 0.01,
    };

    /// Rejects non-finite or non-physical values, naming the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = [
            ("mass_kg", self.mass_kg),
            ("yaw_inertia_kg_m2", self.yaw_inertia_kg_m2),
            ("wheel_radius_m", self.wheel_radius_m),
            ("half_track_m", self.half_track_m),
            ("wheel_inertia_kg_m2", self.wheel_inertia_kg_m2),
        ];
        for (field, value) in positive {
            super::positive(field, value)?;
        }
        super::finite("com_offset_m", self.com_offset_m)
    }

    /// The same robot with mass and yaw inertia scaled, e.g. the nominal model a law assumes.
    pub fn scaled(&self, mass_factor: f64, inertia_factor: f64) -> RobotParams {
        RobotParams {
            mass_kg: self.mass_kg * mass_factor,
            yaw_inertia_kg_m2: self.yaw_inertia_kg_m2 * inertia_factor,
            ..*self
        }
    }

    /// I = I_G + m a²: yaw inertia about M [kg·m²].
    pub fn inertia_about_axle_kg_m2(&self) -> f64 {
        self.yaw_inertia_kg_m2 + self.mass_kg * self.com_offset_m * self.com_offset_m
    }

    /// M of (1.23): wheel-space inertia matrix [kg·m²], symmetric positive definite (Property 1).
    pub fn mass_matrix(&self) -> Matrix2<f64> {
        let (m, r, b) = (self.mass_kg, self.wheel_radius_m, self.half_track_m);
        let i = self.inertia_about_axle_kg_m2();
        let common = m * r * r / 4.0;
        let yaw = i * r * r / (4.0 * b * b);
        let diag = common + yaw + self.wheel_inertia_kg_m2;
        let off = common - yaw;
        Matrix2::new(diag, off, off, diag)
    }

    /// Q of (1.23): how longitudinal slip accelerations γ̈ load the wheels [kg·m].
    /// Q = (M − I_w·𝟙)/r.
    pub fn slip_coupling(&self) -> Matrix2<f64> {
        let (m, r, b) = (self.mass_kg, self.wheel_radius_m, self.half_track_m);
        let i = self.inertia_about_axle_kg_m2();
        let common = m * r / 4.0;
        let yaw = i * r / (4.0 * b * b);
        Matrix2::new(common + yaw, common - yaw, common - yaw, common + yaw)
    }

    /// G of (1.23): how the lateral slip acceleration η̈ loads the wheels [kg·m].
    pub fn lateral_coupling(&self) -> Vector2<f64> {
        let g = self.mass_kg * self.com_offset_m * self.wheel_radius_m / (2.0 * self.half_track_m);
        Vector2::new(g, -g)
    }
}

impl Default for RobotParams {
    fn default() -> Self {
        Self::REFERENCE
    }
}
