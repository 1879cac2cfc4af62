//! What the environment does to the robot, as functions of time: slip (Fig. 2.4 shape),
//! the disturbance torque τ_d, and an unannounced payload.

use std::f64::consts::PI;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::{ModelError, Slip, finite, positive};

/// Slip velocities rising as amp·(1 − e^(−t/τ)) (bounded, with bounded derivatives), optionally
/// scaled up while the robot crosses a wet patch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipProfile {
    /// Final γ̇_R, right longitudinal slip speed [m/s].
    pub right_m_s: f64,
    /// Final γ̇_L, left longitudinal slip speed [m/s].
    pub left_m_s: f64,
    /// Final η̇, lateral slip speed [m/s].
    pub lateral_m_s: f64,
    /// τ: time constant of the rise \[s\].
    pub rise_time_s: f64,
    /// A stretch where slip is scaled up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patch: Option<SlipPatch>,
}

/// A wet patch: slip is multiplied by 1 + (gain − 1)·w(t), with w rising smoothly (raised
/// cosine over `ramp_s`) from `start_s`, 1 until `end_s`, then falling over `ramp_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipPatch {
    /// When the patch starts (w begins to rise) \[s\].
    pub start_s: f64,
    /// When w begins to fall \[s\].
    pub end_s: f64,
    /// The length of each ramp \[s\].
    pub ramp_s: f64,
    /// Slip multiplier on the patch [-].
    pub gain: f64,
}

impl SlipProfile {
    /// Checks every number is finite and the patch, if any, physical (naming the field).
    pub fn validate(&self) -> Result<(), ModelError> {
        finite("slip.right_m_s", self.right_m_s)?;
        finite("slip.left_m_s", self.left_m_s)?;
        finite("slip.lateral_m_s", self.lateral_m_s)?;
        positive("slip.rise_time_s", self.rise_time_s)?;
        if let Some(p) = &self.patch {
            finite("slip.patch.start_s", p.start_s)?;
            finite("slip.patch.end_s", p.end_s)?;
            positive("slip.patch.ramp_s", p.ramp_s)?;
            finite("slip.patch.gain", p.gain)?;
            if p.end_s < p.start_s {
                return Err(ModelError::Invalid {
                    field: "slip.patch.end_s",
                    reason: "must not be before start_s",
                });
            }
        }
        Ok(())
    }

    /// Slip velocities and accelerations at `t_s` (zero before t = 0). At t = 0 the profile
    /// takes its right-hand limit (zero velocity, acceleration amp/τ): the plant's first step
    /// integrates over [0, h], where the rise has begun.
    pub fn at(&self, t_s: f64) -> Slip {
        if t_s < 0.0 {
            return Slip::default();
        }
        let amp = Vector3::new(self.right_m_s, self.left_m_s, self.lateral_m_s);
        let decay = (-t_s / self.rise_time_s).exp();
        let (rise, rise_rate) = (1.0 - decay, decay / self.rise_time_s);
        let (scale, scale_rate) = self.patch.map_or((1.0, 0.0), |p| p.scale(t_s));
        Slip {
            velocity_m_s: amp * (rise * scale),
            acceleration_m_s2: amp * (rise_rate * scale + rise * scale_rate),
        }
    }
}

impl SlipPatch {
    /// The multiplier and its time derivative [1/s] at `t_s`.
    fn scale(&self, t_s: f64) -> (f64, f64) {
        let (w, w_rate) = if t_s < self.start_s {
            (0.0, 0.0)
        } else if t_s < self.start_s + self.ramp_s {
            raised_cosine((t_s - self.start_s) / self.ramp_s, self.ramp_s)
        } else if t_s < self.end_s {
            (1.0, 0.0)
        } else if t_s < self.end_s + self.ramp_s {
            let (w, w_rate) = raised_cosine((t_s - self.end_s) / self.ramp_s, self.ramp_s);
            (1.0 - w, -w_rate)
        } else {
            (0.0, 0.0)
        };
        (1.0 + (self.gain - 1.0) * w, (self.gain - 1.0) * w_rate)
    }
}

/// (1 − cos πu)/2 for u in [0, 1] and its derivative with respect to time (u = t/ramp):
/// C¹ at both ends, so the slip acceleration stays continuous.
fn raised_cosine(u: f64, ramp_s: f64) -> (f64, f64) {
    (
        (1.0 - (PI * u).cos()) / 2.0,
        PI * (PI * u).sin() / (2.0 * ramp_s),
    )
}

/// τ_d of (1.23): a bounded external torque [N·m] on each wheel,
/// τ_d = [A_R sin(Ω_d t + φ_R), A_L sin(Ω_d t + φ_L)]ᵀ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// A_R [N·m].
    pub right_amplitude_nm: f64,
    /// A_L [N·m].
    pub left_amplitude_nm: f64,
    /// Ω_d [rad/s].
    pub frequency_rad_s: f64,
    /// φ_R \[rad\].
    pub right_phase_rad: f64,
    /// φ_L \[rad\].
    pub left_phase_rad: f64,
}

impl Disturbance {
    /// No disturbance.
    pub const NONE: Disturbance = Disturbance {
        right_amplitude_nm: 0.0,
        left_amplitude_nm: 0.0,
        frequency_rad_s: 0.0,
        right_phase_rad: 0.0,
        left_phase_rad: 0.0,
    };

    /// Checks every number is finite (naming the field).
    pub fn validate(&self) -> Result<(), ModelError> {
        finite("disturbance.right_amplitude_nm", self.right_amplitude_nm)?;
        finite("disturbance.left_amplitude_nm", self.left_amplitude_nm)?;
        finite("disturbance.frequency_rad_s", self.frequency_rad_s)?;
        finite("disturbance.right_phase_rad", self.right_phase_rad)?;
        finite("disturbance.left_phase_rad", self.left_phase_rad)
    }

    /// τ_d at `t_s` \[s\] [N·m].
    pub fn at(&self, t_s: f64) -> Vector2<f64> {
        let wt = self.frequency_rad_s * t_s;
        Vector2::new(
            self.right_amplitude_nm * (wt + self.right_phase_rad).sin(),
            self.left_amplitude_nm * (wt + self.left_phase_rad).sin(),
        )
    }
}

/// A payload the controller is not told about: from `time_s` on, mass and yaw inertia are
/// multiplied by the factors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// When the payload is put on \[s\].
    pub time_s: f64,
    /// The mass's factor \[-\].
    pub mass_factor: f64,
    /// The yaw inertia's factor (1 when absent) \[-\].
    #[serde(default = "one")]
    pub inertia_factor: f64,
}

fn one() -> f64 {
    1.0
}

impl Payload {
    /// Checks the time is finite and the factors positive (naming the field).
    pub fn validate(&self) -> Result<(), ModelError> {
        finite("payload.time_s", self.time_s)?;
        positive("payload.mass_factor", self.mass_factor)?;
        positive("payload.inertia_factor", self.inertia_factor)
    }
}
