//! Frames ↔ measurement: where each reading of the core's measurement layout
//! ([`Reading`]) travels (the drives' feedback for the wheels, a `wmr.dbc` signal for the
//! pose and the IMU), which signal of which message carries which command or status field,
//! looked up by name in the plan once into named structs. Shared by the gateway and the robot
//! node (its sensors' side).

use super::supervision::Input;
use crate::can::profile::Wheel;
use crate::can::protocol::{MAX_SIGNALS, Plan, PlanError, Values, lookup, single_turn};
use crate::model::{Measurement, Reading};

/// The localization's pose message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseSignals {
    pub msg: usize,
    pub x: usize,
    pub y: usize,
    pub theta: usize,
}

/// The age of a pose, sent by the localization after each pose frame with its alive counter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseAgeSignals {
    pub msg: usize,
    /// From the pose's measurement to its frame's transmission \[µs\].
    pub age: usize,
}

/// The IMU's message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImuSignals {
    pub msg: usize,
    pub yaw_rate: usize,
}

/// The commander's heartbeat and e-stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommanderSignals {
    pub msg: usize,
    /// 1 = emergency stop.
    pub estop: usize,
}

/// The gateway's status and heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatusSignals {
    pub msg: usize,
    pub state: usize,
    pub stale: usize,
    pub invalid: usize,
    pub rejected: usize,
    pub fault: usize,
    pub drive_fault: usize,
    pub overruns: usize,
}

/// A planner's target: `WMR_Target` (position, the sample's age) and `WMR_TargetMotion`
/// (velocity, acceleration), a pair by their alive counter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TargetSignals {
    pub target_msg: usize,
    pub motion_msg: usize,
    pub x: usize,
    pub y: usize,
    /// From the sample's instant to its frame's transmission \[µs\].
    pub age: usize,
    pub vx: usize,
    pub vy: usize,
    pub ax: usize,
    pub ay: usize,
}

impl TargetSignals {
    pub(crate) fn new(plan: &Plan) -> Result<TargetSignals, PlanError> {
        let (target_msg, [x, y, age]) =
            lookup(plan, "WMR_Target", ["Target_X", "Target_Y", "Target_Age"])?;
        let (motion_msg, [vx, vy, ax, ay]) = lookup(
            plan,
            "WMR_TargetMotion",
            [
                "TargetMotion_Vx",
                "TargetMotion_Vy",
                "TargetMotion_Ax",
                "TargetMotion_Ay",
            ],
        )?;
        Ok(TargetSignals {
            target_msg,
            motion_msg,
            x,
            y,
            age,
            vx,
            vy,
            ax,
            ay,
        })
    }
}

/// A sensor reading's signal on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SensorSignal {
    /// [`Input::Pose`] or [`Input::Imu`].
    pub input: Input,
    pub signal: usize,
    /// The bus carries the angle modulo 2π; the gateway unwraps it.
    pub single_turn: bool,
}

/// Where a reading of the measurement comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadingSource {
    /// A wheel's angle or speed, as the drive profile reports it.
    Drive {
        wheel: Wheel,
        speed: bool,
    },
    Sensor(SensorSignal),
}

/// The sensors', the commander's and the gateway's signals of `wmr.dbc`, by name (the `wmr`
/// drives' own are the profile's, `profile::wmr`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WmrSignals {
    pub pose: PoseSignals,
    pub pose_age: PoseAgeSignals,
    pub imu: ImuSignals,
    pub commander: CommanderSignals,
    pub status: StatusSignals,
    /// Per reading of the core's measurement layout, in [`Reading`] order.
    pub readings: [ReadingSource; Reading::COUNT],
}

impl WmrSignals {
    pub fn new(plan: &Plan) -> Result<WmrSignals, PlanError> {
        let (msg, [x, y, theta]) = lookup(plan, "WMR_Pose", ["Pose_X", "Pose_Y", "Pose_Theta"])?;
        let pose = PoseSignals { msg, x, y, theta };
        let (msg, [age]) = lookup(plan, "WMR_PoseAge", ["PoseAge_Age"])?;
        let pose_age = PoseAgeSignals { msg, age };
        let (msg, [yaw_rate]) = lookup(plan, "WMR_Imu", ["Imu_YawRate"])?;
        let imu = ImuSignals { msg, yaw_rate };
        let (msg, [estop]) = lookup(plan, "WMR_Commander", ["Cmd_EStop"])?;
        let commander = CommanderSignals { msg, estop };
        let (
            msg,
            [
                state,
                stale,
                invalid,
                rejected,
                fault,
                drive_fault,
                overruns,
            ],
        ) = lookup(
            plan,
            "WMR_GatewayStatus",
            [
                "Status_State",
                "Status_StaleMask",
                "Status_InvalidMask",
                "Status_Rejected",
                "Status_Fault",
                "Status_DriveFault",
                "Status_Overruns",
            ],
        )?;
        let status = StatusSignals {
            msg,
            state,
            stale,
            invalid,
            rejected,
            fault,
            drive_fault,
            overruns,
        };
        let readings = Reading::ALL.map(|r| {
            let sensor = |input, signal, single_turn| {
                ReadingSource::Sensor(SensorSignal {
                    input,
                    signal,
                    single_turn,
                })
            };
            let drive = |wheel, speed| ReadingSource::Drive { wheel, speed };
            match r {
                Reading::WheelAngleR => drive(Wheel::Right, false),
                Reading::WheelAngleL => drive(Wheel::Left, false),
                Reading::WheelSpeedR => drive(Wheel::Right, true),
                Reading::WheelSpeedL => drive(Wheel::Left, true),
                Reading::YawRate => sensor(Input::Imu, imu.yaw_rate, false),
                Reading::X => sensor(Input::Pose, pose.x, false),
                Reading::Y => sensor(Input::Pose, pose.y, false),
                Reading::Theta => sensor(Input::Pose, pose.theta, true),
            }
        });
        Ok(WmrSignals {
            pose,
            pose_age,
            imu,
            commander,
            status,
            readings,
        })
    }
}

/// The values of the pose and IMU messages for a measurement (the robot side).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorValues {
    pub pose: Values,
    pub imu: Values,
}

impl WmrSignals {
    pub fn sensor_values(&self, plan: &Plan, m: &Measurement) -> SensorValues {
        let mut v = SensorValues {
            pose: [0.0; MAX_SIGNALS],
            imu: [0.0; MAX_SIGNALS],
        };
        for (r, src) in Reading::ALL.into_iter().zip(self.readings) {
            let ReadingSource::Sensor(s) = src else {
                continue;
            };
            let (vals, msg) = match s.input {
                Input::Imu => (&mut v.imu, self.imu.msg),
                _ => (&mut v.pose, self.pose.msg),
            };
            vals[s.signal] = if s.single_turn {
                single_turn(&plan.messages[msg], s.signal, m.get(r))
            } else {
                m.get(r)
            };
        }
        v
    }
}
