//! Frames ↔ measurement: where each reading of the core's measurement layout
//! ([`Reading`]) travels (the drives' feedback for the wheels, a `wmr.dbc` signal for the
//! pose and the IMU), which signal of which message carries which command or status field,
//! looked up by name in the plan once into named structs, and the unwrapping of the
//! single-turn angles the bus carries.

use std::f64::consts::{PI, TAU};

use super::supervision::Input;
use crate::can::profile::Wheel;
use crate::can::protocol::{MAX_SIGNALS, MessagePlan, Plan, PlanError, Values};
use crate::model::{Measurement, Reading};

/// `x` modulo 2π in [0, 2π).
pub fn wrap_two_pi(x: f64) -> f64 {
    let w = x.rem_euclid(TAU);
    if w >= TAU { 0.0 } else { w }
}

/// Turns a single-turn angle in [0, 2π) back into a continuous one (the change between two
/// samples is taken in (−π, π]); the first sample is taken in (−π, π].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AngleUnwrap {
    last: Option<(f64, f64)>,
}

impl AngleUnwrap {
    pub fn update(&mut self, wrapped: f64) -> f64 {
        let out = match self.last {
            None => {
                if wrapped > PI {
                    wrapped - TAU
                } else {
                    wrapped
                }
            }
            Some((w0, c0)) => {
                let mut d = wrapped - w0;
                if d > PI {
                    d -= TAU;
                } else if d <= -PI {
                    d += TAU;
                }
                c0 + d
            }
        };
        self.last = Some((wrapped, out));
        out
    }
}

/// One message and the signal index of each named field, resolved once.
pub(crate) fn lookup<const N: usize>(
    plan: &Plan,
    message: &str,
    signals: [&str; N],
) -> Result<(usize, [usize; N]), PlanError> {
    let msg = plan.message(message)?;
    let m = &plan.messages[msg];
    let mut idx = [0; N];
    for (i, s) in idx.iter_mut().zip(signals) {
        *i = m.signal(s)?;
    }
    Ok((msg, idx))
}

/// A wheel encoder message of the `wmr` drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderSignals {
    pub msg: usize,
    pub speed: usize,
    pub angle: usize,
}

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
    /// From the pose's measurement to its frame's transmission [µs].
    pub age: usize,
}

/// The IMU's message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImuSignals {
    pub msg: usize,
    pub yaw_rate: usize,
}

/// The `wmr` drives' torque command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TorqueSignals {
    pub msg: usize,
    pub mode: usize,
    pub right: usize,
    pub left: usize,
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

/// Every sensor reading and command of `wmr.dbc`, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WmrSignals {
    /// Right, left.
    pub enc: [EncoderSignals; 2],
    pub pose: PoseSignals,
    pub pose_age: PoseAgeSignals,
    pub imu: ImuSignals,
    pub torque: TorqueSignals,
    pub commander: CommanderSignals,
    pub status: StatusSignals,
    /// Per reading of the core's measurement layout, in [`Reading`] order.
    pub readings: [ReadingSource; Reading::COUNT],
}

impl WmrSignals {
    pub fn new(plan: &Plan) -> Result<WmrSignals, PlanError> {
        let enc = |name: &str, p: &str| -> Result<EncoderSignals, PlanError> {
            let (msg, [speed, angle]) =
                lookup(plan, name, [&format!("{p}_Speed"), &format!("{p}_Angle")])?;
            Ok(EncoderSignals { msg, speed, angle })
        };
        let (msg, [x, y, theta]) = lookup(plan, "WMR_Pose", ["Pose_X", "Pose_Y", "Pose_Theta"])?;
        let pose = PoseSignals { msg, x, y, theta };
        let (msg, [age]) = lookup(plan, "WMR_PoseAge", ["PoseAge_Age"])?;
        let pose_age = PoseAgeSignals { msg, age };
        let (msg, [yaw_rate]) = lookup(plan, "WMR_Imu", ["Imu_YawRate"])?;
        let imu = ImuSignals { msg, yaw_rate };
        let (msg, [mode, right, left]) = lookup(
            plan,
            "WMR_TorqueCmd",
            ["Torque_Mode", "Torque_R", "Torque_L"],
        )?;
        let torque = TorqueSignals {
            msg,
            mode,
            right,
            left,
        };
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
            enc: [enc("WMR_EncR", "EncR")?, enc("WMR_EncL", "EncL")?],
            pose,
            pose_age,
            imu,
            torque,
            commander,
            status,
            readings,
        })
    }
}

/// A single-turn angle ready to encode: wrapped into [0, 2π); one just below 2π, which would
/// round up to the raw value 2^n (one past the last), goes out as 0.
pub fn single_turn(m: &MessagePlan, signal: usize, x: f64) -> f64 {
    let w = wrap_two_pi(x);
    match m.signals.get(signal) {
        Some(s) if s.to_raw(w) > s.raw_max => 0.0,
        _ => w,
    }
}

/// The values of a `wmr` sensor message for a measurement (the robot side).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorValues {
    pub enc: [Values; 2],
    pub pose: Values,
    pub imu: Values,
}

impl WmrSignals {
    pub fn sensor_values(&self, plan: &Plan, m: &Measurement) -> SensorValues {
        let mut v = SensorValues {
            enc: [[0.0; MAX_SIGNALS]; 2],
            pose: [0.0; MAX_SIGNALS],
            imu: [0.0; MAX_SIGNALS],
        };
        for (w, (vals, e)) in v.enc.iter_mut().zip(self.enc).enumerate() {
            vals[e.speed] = m.wheel_speed_rad_s[w];
            vals[e.angle] = single_turn(&plan.messages[e.msg], e.angle, m.wheel_angle_rad[w]);
        }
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

    pub fn torque_values(&self, torque_nm: Option<[f64; 2]>) -> Values {
        let t = self.torque;
        let mut v = [0.0; MAX_SIGNALS];
        if let Some([r, l]) = torque_nm {
            v[t.mode] = 1.0;
            v[t.right] = r;
            v[t.left] = l;
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwrap_follows_turns() {
        let mut u = AngleUnwrap::default();
        let mut x = 1.0_f64;
        let mut last = u.update(wrap_two_pi(x));
        for _ in 0..2000 {
            x += 0.01;
            last = u.update(wrap_two_pi(x));
        }
        assert!((last - x).abs() < 1e-9);
        let mut u = AngleUnwrap::default();
        assert!((u.update(wrap_two_pi(-0.001)) + 0.001).abs() < 1e-12);
    }
}
