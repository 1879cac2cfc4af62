//! One control instant of a run, as the simulator and a CAN gateway record it: the pose, the
//! target, the errors, the torques, what the network and the estimator said.

use nalgebra::{Vector2, Vector3};

use crate::estimation::EstimateStd;
use crate::laws::{Adaptation, ControlInput, ControlOutput};
use crate::model::Pose;
use crate::sensors::SensorFrame;

/// One control instant of a run. In the simulator the pose, e, s and wheel speeds are the
/// plant's true ones (what the robot did), whatever the law measured; a gateway's record has
/// only what the law measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The control instant \[s\].
    pub t_s: f64,
    /// The pose of M.
    pub pose: Pose,
    /// The target's position [x_D, y_D] \[m\].
    pub target_m: Vector2<f64>,
    /// The tracking error e = [e1, e2] (2.9) in the robot's frame \[m\].
    pub e_m: Vector2<f64>,
    /// s = v − v_c [rad/s] with v_c the law's command; NaN for a law without one (and while
    /// the estimator waits for its first pose).
    pub s_rad_s: Vector2<f64>,
    /// The law's command [N·m].
    pub torque_nm: Vector2<f64>,
    /// What the actuators deliver (after their limit) [N·m].
    pub applied_torque_nm: Vector2<f64>,
    /// What the law asked before its actuators' limit [N·m].
    pub demand_nm: Vector2<f64>,
    /// φ̇_R, φ̇_L [rad/s].
    pub wheel_speed_rad_s: Vector2<f64>,
    /// The command was at the actuators' limit.
    pub saturated: bool,
    /// The law's network learned at this step.
    pub learned: bool,
    /// f̂: the law's network output (N·m; m/s² for ch2); NaN without a network.
    pub f_hat: Vector2<f64>,
    /// The error the network's tuning law used (s, e_c or φ); NaN without a network.
    pub learning_error: Vector2<f64>,
    /// The function f̂ stands for, computed from the true plant and slip after the run
    /// (`sim::truth`); NaN where it cannot be (the last sample, a law without a network).
    pub f_true: Vector2<f64>,
    /// τ_d as it enters the same error equation (`sim::truth`): the network's error signal is
    /// driven by f_true + f_disturbance. NaN where f_true is.
    pub f_disturbance: Vector2<f64>,
    /// The law's adapted quantities after this step.
    pub adaptation: Adaptation,
    /// What the estimator said, beside the truth, when one runs.
    pub estimate: Option<EstimateSample>,
    /// What the sensors delivered at this instant, when an estimator runs (what an
    /// independent implementation of the estimator is fed from the CSV).
    pub frame: Option<SensorFrame>,
}

/// The estimator's state at an instant beside the plant's truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateSample {
    /// The estimated pose of M.
    pub pose: Pose,
    /// The estimated φ̇_R, φ̇_L [rad/s].
    pub wheel_speed_rad_s: Vector2<f64>,
    /// γ̇_R, γ̇_L, η̇ [m/s].
    pub slip_m_s: Vector3<f64>,
    /// The estimated gyro bias [rad/s].
    pub gyro_bias_rad_s: f64,
    /// The standard deviations of the estimate.
    pub std: EstimateStd,
    /// The plant's slip velocities and the gyro's bias at the instant.
    pub true_slip_m_s: Vector3<f64>,
    /// The gyro's true bias [rad/s].
    pub true_gyro_bias_rad_s: f64,
    /// Normalized estimation error squared of the pose filter (7 degrees of freedom).
    pub nees: f64,
}

/// Both components NaN: a quantity that does not exist for this law or instant.
pub(crate) const NAN2: Vector2<f64> = Vector2::new(f64::NAN, f64::NAN);

impl Sample {
    /// The instant `input` → `out`, with `applied` the torque the wheels get.
    pub fn of(
        input: &ControlInput,
        out: &ControlOutput,
        applied: Vector2<f64>,
        adaptation: Adaptation,
    ) -> Sample {
        let m = &input.measurement;
        Sample {
            t_s: m.t_s,
            pose: m.pose,
            target_m: input.target.pos_m,
            e_m: out.e_m,
            s_rad_s: out.s_rad_s.unwrap_or(NAN2),
            torque_nm: out.torque_nm,
            applied_torque_nm: applied,
            demand_nm: out.demand_nm,
            wheel_speed_rad_s: m.wheel_speed_rad_s,
            saturated: out.saturated,
            learned: out.learning.is_some_and(|l| l.learned),
            f_hat: out.learning.map_or(NAN2, |l| l.f_hat),
            learning_error: out.learning.map_or(NAN2, |l| l.error),
            f_true: NAN2,
            f_disturbance: NAN2,
            adaptation,
            estimate: None,
            frame: None,
        }
    }
}
