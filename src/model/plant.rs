//! The plant: the robot with slip, integrated by fixed-step RK4, seen through its sensors.

use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};

use super::{
    Disturbance, Dynamics, Measurement, ModelError, Payload, Pose, RobotParams, Slip, SlipProfile,
    body_twist, finite, pose_rate,
};

/// The plant's state: pose of M, wheel angles φ_R, φ_L \[rad\] and wheel speeds v [rad/s].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantState {
    /// The pose of M.
    pub pose: Pose,
    /// φ_R, φ_L \[rad\].
    pub wheel_angle_rad: [f64; 2],
    /// φ̇_R, φ̇_L [rad/s].
    pub wheel_speed_rad_s: [f64; 2],
}

type StateVector = SVector<f64, 7>;

impl PlantState {
    fn to_vector(self) -> StateVector {
        StateVector::from([
            self.pose.x_m,
            self.pose.y_m,
            self.pose.theta_rad,
            self.wheel_angle_rad[0],
            self.wheel_angle_rad[1],
            self.wheel_speed_rad_s[0],
            self.wheel_speed_rad_s[1],
        ])
    }

    fn from_vector(x: &StateVector) -> Self {
        PlantState {
            pose: Pose {
                x_m: x[0],
                y_m: x[1],
                theta_rad: x[2],
            },
            wheel_angle_rad: [x[3], x[4]],
            wheel_speed_rad_s: [x[5], x[6]],
        }
    }

    /// Checks every number is finite (naming the field of `[initial]`).
    pub fn validate(&self) -> Result<(), ModelError> {
        finite("initial.pose.x_m", self.pose.x_m)?;
        finite("initial.pose.y_m", self.pose.y_m)?;
        finite("initial.pose.theta_rad", self.pose.theta_rad)?;
        for (field, v) in [
            ("initial.wheel_angle_rad", self.wheel_angle_rad),
            ("initial.wheel_speed_rad_s", self.wheel_speed_rad_s),
        ] {
            finite(field, v[0])?;
            finite(field, v[1])?;
        }
        Ok(())
    }
}

/// The robot with slip (1.8), (1.23), its environment and its actuators.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    nominal: Dynamics,
    /// The dynamics after the payload, and from when.
    loaded: Option<(f64, Dynamics)>,
    slip: SlipProfile,
    disturbance: Disturbance,
    torque_limit_nm: Option<f64>,
    state: StateVector,
    t_s: f64,
}

impl Plant {
    /// The plant of `robot` at `initial` (t = 0) with its environment.
    pub fn new(
        robot: RobotParams,
        slip: SlipProfile,
        disturbance: Disturbance,
        payload: Option<Payload>,
        torque_limit_nm: Option<f64>,
        initial: PlantState,
    ) -> Result<Self, ModelError> {
        robot.validate()?;
        slip.validate()?;
        disturbance.validate()?;
        initial.validate()?;
        if let Some(p) = &payload {
            p.validate()?;
        }
        if let Some(limit) = torque_limit_nm {
            super::positive("actuator.torque_limit_nm", limit)?;
        }
        Ok(Plant {
            nominal: Dynamics::new(robot),
            loaded: payload.map(|p| {
                (
                    p.time_s,
                    Dynamics::new(robot.scaled(p.mass_factor, p.inertia_factor)),
                )
            }),
            slip,
            disturbance,
            torque_limit_nm,
            state: initial.to_vector(),
            t_s: 0.0,
        })
    }

    /// The plant's time \[s\].
    pub fn t_s(&self) -> f64 {
        self.t_s
    }

    /// The plant's state now.
    pub fn state(&self) -> PlantState {
        PlantState::from_vector(&self.state)
    }

    /// Visits time \[s\] then the state [x, y, θ, φ_R, φ_L, φ̇_R, φ̇_L] (for saving and restoring).
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        f(&mut self.t_s);
        self.state.iter_mut().for_each(f);
    }

    /// Overwrites time and state (restoring a saved state).
    pub fn set_state(&mut self, t_s: f64, state: PlantState) {
        self.t_s = t_s;
        self.state = state.to_vector();
    }

    /// The robot's dynamics in force at `t_s` (the payload switches at its time).
    pub fn dynamics_at(&self, t_s: f64) -> &Dynamics {
        match &self.loaded {
            Some((t_load, loaded)) if t_s >= *t_load => loaded,
            _ => &self.nominal,
        }
    }

    /// The slip at `t_s` \[s\].
    pub fn slip_at(&self, t_s: f64) -> Slip {
        self.slip.at(t_s)
    }

    /// The disturbance torques [τ_dR, τ_dL] at `t_s` \[s\] [N·m].
    pub fn disturbance_at(&self, t_s: f64) -> Vector2<f64> {
        self.disturbance.at(t_s)
    }

    /// The torque the actuators deliver for a command [N·m].
    pub fn applied_torque(&self, command_nm: &Vector2<f64>) -> Vector2<f64> {
        match self.torque_limit_nm {
            Some(limit) => command_nm.map(|t| t.clamp(-limit, limit)),
            None => *command_nm,
        }
    }

    fn derivative(
        &self,
        dynamics: &Dynamics,
        t_s: f64,
        x: &StateVector,
        torque_nm: &Vector2<f64>,
    ) -> StateVector {
        let slip = self.slip.at(t_s);
        let v = Vector2::new(x[5], x[6]);
        let twist = body_twist(&dynamics.params, &v, &slip.velocity_m_s);
        let pose = pose_rate(x[2], &twist);
        let acc = dynamics.wheel_acceleration(&v, &slip, torque_nm, &self.disturbance.at(t_s));
        StateVector::from([pose[0], pose[1], pose[2], v[0], v[1], acc[0], acc[1]])
    }

    /// The state's derivative ẋ = f(t, x, τ) at time `t_s` \[s\], state `state` and torque
    /// command `command_nm` (the actuators' limit applied, as in [`Plant::step`]), with the
    /// `dynamics` in force ([`Plant::dynamics_at`]: a model-exchange importer switches them at
    /// the payload's time event). The integrator's own right-hand side, in the order of
    /// [`Plant::visit_state`]: [ẋ, ẏ, θ̇, φ̇_R, φ̇_L, φ̈_R, φ̈_L] (m/s, rad/s, rad/s²).
    pub fn state_derivative(
        &self,
        dynamics: &Dynamics,
        t_s: f64,
        state: &PlantState,
        command_nm: &Vector2<f64>,
    ) -> [f64; 7] {
        let torque = self.applied_torque(command_nm);
        self.derivative(dynamics, t_s, &state.to_vector(), &torque)
            .into()
    }

    /// Advances by `dt_s` with the command held (zero-order hold), by one RK4 step.
    /// The dynamics (payload) are those in force at the step's start for the whole step.
    pub fn step(&mut self, dt_s: f64, command_nm: &Vector2<f64>) {
        let t_s = self.t_s;
        let torque = self.applied_torque(command_nm);
        let dynamics = *self.dynamics_at(t_s);
        let x = self.state;
        let half = 0.5 * dt_s;
        let k1 = self.derivative(&dynamics, t_s, &x, &torque);
        let k2 = self.derivative(&dynamics, t_s + half, &(x + k1 * half), &torque);
        let k3 = self.derivative(&dynamics, t_s + half, &(x + k2 * half), &torque);
        let k4 = self.derivative(&dynamics, t_s + dt_s, &(x + k3 * dt_s), &torque);
        self.state = x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt_s / 6.0);
        self.t_s = t_s + dt_s;
    }

    /// What the sensors read now: encoders, gyro (slip included) and localization.
    pub fn measure(&self) -> Measurement {
        let s = PlantState::from_vector(&self.state);
        let v = Vector2::from(s.wheel_speed_rad_s);
        let dynamics = self.dynamics_at(self.t_s);
        let twist = body_twist(&dynamics.params, &v, &self.slip.at(self.t_s).velocity_m_s);
        Measurement {
            t_s: self.t_s,
            wheel_angle_rad: Vector2::from(s.wheel_angle_rad),
            wheel_speed_rad_s: v,
            yaw_rate_rad_s: twist.yaw_rate_rad_s,
            pose: s.pose,
        }
    }
}

impl crate::state::StateVisit for Plant {
    fn visit(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.visit_state(f);
    }
}
