//! Per wheel, what the gateway must know of its drive: node id, gear ratio, mounting direction,
//! torque scale and encoder resolution; and the conversions between the drive's motor-side
//! units and the wheel's (the law's) units.

use std::f64::consts::TAU;

use serde::Deserialize;

/// Which wheel (index into the law's vectors: 0 = right, 1 = left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wheel {
    /// The right wheel.
    Right = 0,
    /// The left wheel.
    Left = 1,
}

impl Wheel {
    /// Both, right first.
    pub const BOTH: [Wheel; 2] = [Wheel::Right, Wheel::Left];

    /// Its bit in the status frame's masks.
    pub fn bit(self) -> u8 {
        1 << self as u8
    }

    /// Its index into the law's vectors.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its name in the config (`wheels.right`, `wheels.left`).
    pub fn name(self) -> &'static str {
        match self {
            Wheel::Right => "right",
            Wheel::Left => "left",
        }
    }
}

/// How a motor is mounted: `1` turns the wheel forward for a positive motor angle, `-1` the
/// other way (the mirrored motor of a differential drive).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(try_from = "i8")]
pub struct Polarity(i8);

/// A mounting direction other than 1 or -1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("direction must be 1 or -1, not {0}")]
pub struct BadPolarity(pub i8);

impl TryFrom<i8> for Polarity {
    type Error = BadPolarity;
    fn try_from(v: i8) -> Result<Self, BadPolarity> {
        match v {
            1 | -1 => Ok(Polarity(v)),
            _ => Err(BadPolarity(v)),
        }
    }
}

impl Default for Polarity {
    fn default() -> Self {
        Polarity(1)
    }
}

impl Polarity {
    /// +1 or −1.
    pub fn sign(self) -> f64 {
        f64::from(self.0)
    }
}

/// The quick stop option code (0x605A) the master writes when the config gives none: ramp
/// down, then stay in quick stop active (released by enable operation).
pub(crate) const DEFAULT_QUICK_STOP_OPTION_CODE: i16 = 6;

/// ODrive's limits, as `Set_Limits` carries them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdriveLimits {
    pub velocity_limit_rev_s: f64,
    pub current_limit_a: f64,
}

/// One wheel's drive in the gateway config.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelConfig {
    /// The drive's node id on the bus (CANopen 1..=127, ODrive 0..=63; unused by `wmr`).
    #[serde(default)]
    pub node_id: u8,
    /// Motor turns per wheel turn (≥ 1 for a reduction).
    #[serde(default = "one")]
    pub gear_ratio: f64,
    /// +1, or −1 for a drive mounted the other way round.
    #[serde(default)]
    pub direction: Polarity,
    /// CiA 402: the motor's rated torque (0x6076) [N·m]; target torque is in per mille of it.
    pub rated_torque_nm: Option<f64>,
    /// ODrive: the motor's torque constant [N·m/A]: the drive turns torque into current, and
    /// the gateway turns `torque_limit_nm` into the current limit it sends in `Set_Limits`.
    pub torque_constant_nm_per_a: Option<f64>,
    /// ODrive: the motor torque limit [N·m] (sent as the current limit, over the torque
    /// constant, in `Set_Limits` at start-up, with `velocity_limit_rev_s`).
    pub torque_limit_nm: Option<f64>,
    /// ODrive: the motor velocity limit [rev/s] (`Set_Limits`; in torque control the drive
    /// cuts the torque beyond it).
    pub velocity_limit_rev_s: Option<f64>,
    /// CiA 402: the quick stop option code (0x605A) the master writes at start-up and reads
    /// back: what the drive does on a quick stop (CiA 402: 1/2 slow-down/quick-stop ramp then
    /// switch on disabled, 5/6 the same and stay in quick stop active, 0 disable the drive
    /// function, 3/4/7/8 current/voltage limit). Default 6.
    pub quick_stop_option_code: Option<i16>,
    /// CiA 402: position units per motor turn (0x6064 in increments, 0x606C in increments/s).
    pub encoder_counts_per_rev: Option<u32>,
}

fn one() -> f64 {
    1.0
}

impl Default for WheelConfig {
    fn default() -> Self {
        WheelConfig {
            node_id: 0,
            gear_ratio: 1.0,
            direction: Polarity::default(),
            rated_torque_nm: None,
            torque_constant_nm_per_a: None,
            torque_limit_nm: None,
            velocity_limit_rev_s: None,
            quick_stop_option_code: None,
            encoder_counts_per_rev: None,
        }
    }
}

/// The two wheels' drives.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheels {
    /// `[wheels.right]`.
    #[serde(default)]
    pub right: WheelConfig,
    /// `[wheels.left]`.
    #[serde(default)]
    pub left: WheelConfig,
}

impl Wheels {
    /// The config of wheel `w`.
    pub fn get(&self, w: Wheel) -> &WheelConfig {
        match w {
            Wheel::Right => &self.right,
            Wheel::Left => &self.left,
        }
    }
}

/// What a wheel's feedback says, in the law's units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelState {
    /// Continuous wheel angle \[rad\].
    pub angle_rad: f64,
    /// Wheel speed [rad/s].
    pub speed_rad_s: f64,
}

impl WheelConfig {
    /// Wheel angle \[rad\] of a motor angle \[rev\].
    pub fn wheel_angle_rad(&self, motor_rev: f64) -> f64 {
        self.direction.sign() * TAU * motor_rev / self.gear_ratio
    }

    /// Wheel speed [rad/s] of a motor speed [rev/s].
    pub fn wheel_speed_rad_s(&self, motor_rev_s: f64) -> f64 {
        self.direction.sign() * TAU * motor_rev_s / self.gear_ratio
    }

    /// Motor angle \[rev\] of a wheel angle \[rad\] (the drive's side).
    pub fn motor_rev(&self, wheel_rad: f64) -> f64 {
        self.direction.sign() * wheel_rad * self.gear_ratio / TAU
    }

    /// Motor torque [N·m] for a wheel torque [N·m] (an ideal gear).
    pub fn motor_torque_nm(&self, wheel_nm: f64) -> f64 {
        self.direction.sign() * wheel_nm / self.gear_ratio
    }

    /// Wheel torque [N·m] of a motor torque [N·m].
    pub fn wheel_torque_nm(&self, motor_nm: f64) -> f64 {
        self.direction.sign() * motor_nm * self.gear_ratio
    }

    /// ODrive's `Set_Limits` from the config: both limits or neither (a torque limit needs the
    /// torque constant); `Err` names the field.
    pub fn odrive_limits(&self) -> Result<Option<OdriveLimits>, (&'static str, String)> {
        match (self.velocity_limit_rev_s, self.torque_limit_nm) {
            (None, None) => Ok(None),
            (Some(_), None) => Err((
                "torque_limit_nm",
                "Set_Limits carries both limits: give it with velocity_limit_rev_s".into(),
            )),
            (None, Some(_)) => Err((
                "velocity_limit_rev_s",
                "Set_Limits carries both limits: give it with torque_limit_nm".into(),
            )),
            (Some(v), Some(t)) => {
                let kt = self.torque_constant_nm_per_a.ok_or((
                    "torque_constant_nm_per_a",
                    "needed to turn torque_limit_nm into a current limit".to_string(),
                ))?;
                Ok(Some(OdriveLimits {
                    velocity_limit_rev_s: v,
                    current_limit_a: t / kt,
                }))
            }
        }
    }

    /// Checks the values every profile needs; `Err` names the field.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.gear_ratio.is_finite() && self.gear_ratio > 0.0) {
            return Err((
                "gear_ratio",
                format!("must be positive, not {}", self.gear_ratio),
            ));
        }
        let positive = |v: Option<f64>| v.is_none_or(|x| x.is_finite() && x > 0.0);
        if !positive(self.rated_torque_nm) {
            return Err(("rated_torque_nm", "must be positive".into()));
        }
        if !positive(self.torque_constant_nm_per_a) {
            return Err(("torque_constant_nm_per_a", "must be positive".into()));
        }
        if !positive(self.torque_limit_nm) {
            return Err(("torque_limit_nm", "must be positive".into()));
        }
        if !positive(self.velocity_limit_rev_s) {
            return Err(("velocity_limit_rev_s", "must be positive".into()));
        }
        if self
            .quick_stop_option_code
            .is_some_and(|c| !(0..=8).contains(&c))
        {
            return Err((
                "quick_stop_option_code",
                "must be one of CiA 402's 0..=8".into(),
            ));
        }
        if self.encoder_counts_per_rev == Some(0) {
            return Err(("encoder_counts_per_rev", "must be positive".into()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_invert_each_other_and_respect_the_mirror() {
        let w = WheelConfig {
            gear_ratio: 15.0,
            direction: Polarity(-1),
            ..WheelConfig::default()
        };
        let rev = w.motor_rev(1.25);
        assert!((w.wheel_angle_rad(rev) - 1.25).abs() < 1e-12);
        assert!(rev < 0.0);
        assert!((w.wheel_torque_nm(w.motor_torque_nm(30.0)) - 30.0).abs() < 1e-12);
        assert!((w.motor_torque_nm(30.0) + 2.0).abs() < 1e-12);
    }
}
