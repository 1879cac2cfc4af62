//! What the robot's sensors report, and the one flat layout of those readings (named channels,
//! to and from an array) that the FMU's variable tables, the CAN feedback mapping and the input
//! checks all use instead of keeping their own copies of the order.

use nalgebra::Vector2;

use super::{Pose, TargetState};

/// What the robot's sensors report at one instant; all a law ever sees of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// The instant \[s\].
    pub t_s: f64,
    /// Encoders: φ_R, φ_L \[rad\].
    pub wheel_angle_rad: Vector2<f64>,
    /// Encoders: φ̇_R, φ̇_L [rad/s].
    pub wheel_speed_rad_s: Vector2<f64>,
    /// Gyro: θ̇ = ω, slip included [rad/s].
    pub yaw_rate_rad_s: f64,
    /// Localization: pose of M.
    pub pose: Pose,
}

/// One sensor reading of a [`Measurement`] (time apart), in the layout's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reading {
    /// φ_R \[rad\].
    WheelAngleR,
    /// φ_L \[rad\].
    WheelAngleL,
    /// φ̇_R [rad/s].
    WheelSpeedR,
    /// φ̇_L [rad/s].
    WheelSpeedL,
    /// θ̇ [rad/s].
    YawRate,
    /// x of M \[m\].
    X,
    /// y of M \[m\].
    Y,
    /// θ \[rad\].
    Theta,
}

impl Reading {
    /// Every reading, in the layout's order (`Reading::ALL[r.index()] == r`).
    pub const ALL: [Reading; 8] = [
        Reading::WheelAngleR,
        Reading::WheelAngleL,
        Reading::WheelSpeedR,
        Reading::WheelSpeedL,
        Reading::YawRate,
        Reading::X,
        Reading::Y,
        Reading::Theta,
    ];
    /// How many readings there are.
    pub const COUNT: usize = Self::ALL.len();

    /// Position in the layout.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The reading's name with its unit, as errors and logs spell it.
    pub const fn name(self) -> &'static str {
        match self {
            Reading::WheelAngleR => "wheel_angle_r_rad",
            Reading::WheelAngleL => "wheel_angle_l_rad",
            Reading::WheelSpeedR => "wheel_speed_r_rad_s",
            Reading::WheelSpeedL => "wheel_speed_l_rad_s",
            Reading::YawRate => "yaw_rate_rad_s",
            Reading::X => "x_m",
            Reading::Y => "y_m",
            Reading::Theta => "theta_rad",
        }
    }
}

impl Measurement {
    /// The value of reading `r`.
    pub fn get(&self, r: Reading) -> f64 {
        match r {
            Reading::WheelAngleR => self.wheel_angle_rad[0],
            Reading::WheelAngleL => self.wheel_angle_rad[1],
            Reading::WheelSpeedR => self.wheel_speed_rad_s[0],
            Reading::WheelSpeedL => self.wheel_speed_rad_s[1],
            Reading::YawRate => self.yaw_rate_rad_s,
            Reading::X => self.pose.x_m,
            Reading::Y => self.pose.y_m,
            Reading::Theta => self.pose.theta_rad,
        }
    }

    /// Sets reading `r` to `value`.
    pub fn set(&mut self, r: Reading, value: f64) {
        let slot = match r {
            Reading::WheelAngleR => &mut self.wheel_angle_rad[0],
            Reading::WheelAngleL => &mut self.wheel_angle_rad[1],
            Reading::WheelSpeedR => &mut self.wheel_speed_rad_s[0],
            Reading::WheelSpeedL => &mut self.wheel_speed_rad_s[1],
            Reading::YawRate => &mut self.yaw_rate_rad_s,
            Reading::X => &mut self.pose.x_m,
            Reading::Y => &mut self.pose.y_m,
            Reading::Theta => &mut self.pose.theta_rad,
        };
        *slot = value;
    }

    /// The readings in the layout's order.
    pub fn to_array(&self) -> [f64; Reading::COUNT] {
        Reading::ALL.map(|r| self.get(r))
    }

    /// The measurement at `t_s` whose readings are `values`, in the layout's order.
    pub fn from_array(t_s: f64, values: &[f64; Reading::COUNT]) -> Measurement {
        let mut m = Measurement {
            t_s,
            ..Measurement::default()
        };
        for (r, &v) in Reading::ALL.iter().zip(values) {
            m.set(*r, v);
        }
        m
    }
}

/// One component of the target's known motion ([`TargetState`]), in the layout's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TargetComponent {
    /// x_D \[m\].
    X,
    /// y_D \[m\].
    Y,
    /// ẋ_D [m/s].
    Vx,
    /// ẏ_D [m/s].
    Vy,
    /// ẍ_D [m/s²].
    Ax,
    /// ÿ_D [m/s²].
    Ay,
}

impl TargetComponent {
    /// Every component, in the layout's order.
    pub const ALL: [TargetComponent; 6] = [
        TargetComponent::X,
        TargetComponent::Y,
        TargetComponent::Vx,
        TargetComponent::Vy,
        TargetComponent::Ax,
        TargetComponent::Ay,
    ];
    /// How many components there are.
    pub const COUNT: usize = Self::ALL.len();

    /// Position in the layout.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The component's variable name, unit included (`target_vx_m_s`).
    pub const fn name(self) -> &'static str {
        match self {
            TargetComponent::X => "target_x_m",
            TargetComponent::Y => "target_y_m",
            TargetComponent::Vx => "target_vx_m_s",
            TargetComponent::Vy => "target_vy_m_s",
            TargetComponent::Ax => "target_ax_m_s2",
            TargetComponent::Ay => "target_ay_m_s2",
        }
    }
}

impl TargetState {
    /// The value of component `c`.
    pub fn get(&self, c: TargetComponent) -> f64 {
        match c {
            TargetComponent::X => self.pos_m[0],
            TargetComponent::Y => self.pos_m[1],
            TargetComponent::Vx => self.vel_m_s[0],
            TargetComponent::Vy => self.vel_m_s[1],
            TargetComponent::Ax => self.acc_m_s2[0],
            TargetComponent::Ay => self.acc_m_s2[1],
        }
    }

    /// Sets component `c` to `value`.
    pub fn set(&mut self, c: TargetComponent, value: f64) {
        let slot = match c {
            TargetComponent::X => &mut self.pos_m[0],
            TargetComponent::Y => &mut self.pos_m[1],
            TargetComponent::Vx => &mut self.vel_m_s[0],
            TargetComponent::Vy => &mut self.vel_m_s[1],
            TargetComponent::Ax => &mut self.acc_m_s2[0],
            TargetComponent::Ay => &mut self.acc_m_s2[1],
        };
        *slot = value;
    }

    /// The components in the layout's order.
    pub fn to_array(&self) -> [f64; TargetComponent::COUNT] {
        TargetComponent::ALL.map(|c| self.get(c))
    }

    /// The state from its components in the layout's order.
    pub fn from_array(values: &[f64; TargetComponent::COUNT]) -> TargetState {
        let mut s = TargetState::default();
        for (c, &v) in TargetComponent::ALL.iter().zip(values) {
            s.set(*c, v);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_round_trips_and_every_channel_is_its_own() {
        let values: [f64; Reading::COUNT] = std::array::from_fn(|i| i as f64 + 0.5);
        let m = Measurement::from_array(2.0, &values);
        assert_eq!(m.to_array(), values);
        assert_eq!(m.t_s, 2.0);
        for (i, r) in Reading::ALL.iter().enumerate() {
            assert_eq!(r.index(), i);
            assert_eq!(m.get(*r), values[i], "{}", r.name());
        }
        assert_eq!(m.pose.theta_rad, 7.5);
        let t: [f64; TargetComponent::COUNT] = std::array::from_fn(|i| -(i as f64));
        let d = TargetState::from_array(&t);
        assert_eq!(d.to_array(), t);
        assert_eq!(d.acc_m_s2[1], -5.0);
        for (i, c) in TargetComponent::ALL.iter().enumerate() {
            assert_eq!(c.index(), i, "{}", c.name());
        }
    }
}
