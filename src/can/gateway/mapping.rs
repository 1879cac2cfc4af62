//! Frames ↔ measurement: which signal of which message carries which sensor reading, looked up
//! by name in the plan once, and the unwrapping of the single-turn angles the bus carries.

use std::f64::consts::{PI, TAU};

use nalgebra::Vector2;

use super::supervision::{Input, Supervisor};
use crate::can::protocol::{Plan, PlanError, Values};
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

/// Where one reading of the measurement travels: a signal of a supervised input's message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadingSignal {
    pub input: Input,
    pub message: usize,
    pub signal: usize,
    /// The bus carries the angle modulo 2π; the gateway unwraps it.
    pub single_turn: bool,
}

/// Where the torque command's values go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TorqueMap {
    pub message: usize,
    pub mode: usize,
    pub right: usize,
    pub left: usize,
}

/// Signal indices of every sensor reading and command, resolved by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeedbackMap {
    /// Per reading of the core's measurement layout, in [`Reading`] order.
    pub readings: [ReadingSignal; Reading::COUNT],
    pub torque: TorqueMap,
    pub status: StatusMap,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatusMap {
    pub msg: usize,
    pub state: usize,
    pub stale: usize,
    pub invalid: usize,
    pub rejected: usize,
    pub fault: usize,
    pub overruns: usize,
}

/// The input and signal names that carry each reading in `can-dbc/wmr.dbc`, and whether the
/// bus wraps it to one turn.
const fn reading_signal(r: Reading) -> (Input, &'static str, bool) {
    match r {
        Reading::WheelAngleR => (Input::EncR, "EncR_Angle", true),
        Reading::WheelAngleL => (Input::EncL, "EncL_Angle", true),
        Reading::WheelSpeedR => (Input::EncR, "EncR_Speed", false),
        Reading::WheelSpeedL => (Input::EncL, "EncL_Speed", false),
        Reading::YawRate => (Input::Imu, "Imu_YawRate", false),
        Reading::X => (Input::Pose, "Pose_X", false),
        Reading::Y => (Input::Pose, "Pose_Y", false),
        Reading::Theta => (Input::Pose, "Pose_Theta", true),
    }
}

impl FeedbackMap {
    pub fn new(plan: &Plan) -> Result<FeedbackMap, PlanError> {
        let sig = |m: usize, s: &str| plan.messages[m].signal(s);
        let mut readings = [ReadingSignal {
            input: Input::EncR,
            message: 0,
            signal: 0,
            single_turn: false,
        }; Reading::COUNT];
        for (slot, r) in readings.iter_mut().zip(Reading::ALL) {
            let (input, name, single_turn) = reading_signal(r);
            let message = plan.message(Input::MESSAGES[input as usize])?;
            *slot = ReadingSignal {
                input,
                message,
                signal: sig(message, name)?,
                single_turn,
            };
        }
        let torque = plan.message("WMR_TorqueCmd")?;
        let status = plan.message("WMR_GatewayStatus")?;
        Ok(FeedbackMap {
            readings,
            torque: TorqueMap {
                message: torque,
                mode: sig(torque, "Torque_Mode")?,
                right: sig(torque, "Torque_R")?,
                left: sig(torque, "Torque_L")?,
            },
            status: StatusMap {
                msg: status,
                state: sig(status, "Status_State")?,
                stale: sig(status, "Status_StaleMask")?,
                invalid: sig(status, "Status_InvalidMask")?,
                rejected: sig(status, "Status_Rejected")?,
                fault: sig(status, "Status_Fault")?,
                overruns: sig(status, "Status_Overruns")?,
            },
        })
    }

    /// Where `r` travels.
    pub fn reading(&self, r: Reading) -> &ReadingSignal {
        &self.readings[r.index()]
    }

    /// The measurement the supervised inputs hold; the single-turn angles are unwrapped by
    /// `unwrap` (one per reading, used by those the bus wraps).
    pub fn measurement(
        &self,
        sup: &Supervisor,
        unwrap: &mut [AngleUnwrap; Reading::COUNT],
        t_s: f64,
    ) -> Measurement {
        let mut m = Measurement {
            t_s,
            ..Measurement::default()
        };
        for ((r, at), u) in Reading::ALL.into_iter().zip(&self.readings).zip(unwrap) {
            let value = sup.values(at.input)[at.signal];
            m.set(
                r,
                if at.single_turn {
                    u.update(value)
                } else {
                    value
                },
            );
        }
        m
    }

    /// The robot side: the values of each sensor message (in [`Input`] order) for a
    /// measurement.
    pub fn sensor_values(&self, plan: &Plan, m: &Measurement) -> [Values; 4] {
        let mut v = [[0.0; crate::can::protocol::MAX_SIGNALS]; 4];
        for (r, at) in Reading::ALL.into_iter().zip(&self.readings) {
            let x = m.get(r);
            v[at.input as usize][at.signal] = if at.single_turn {
                // An angle just below 2π rounds up to the raw value 2^n, one past the last:
                // send 0.
                let s = &plan.messages[at.message].signals[at.signal];
                let w = wrap_two_pi(x);
                if s.to_raw(w) > s.raw_max { 0.0 } else { w }
            } else {
                x
            };
        }
        v
    }

    /// Message indices of the sensor messages, in [`Input`] order.
    pub fn sensor_messages(&self) -> [usize; 4] {
        Input::ALL.map(|input| {
            self.readings
                .iter()
                .find(|at| at.input == input)
                .map_or(0, |at| at.message)
        })
    }

    pub fn torque_values(&self, run: bool, torque_nm: &Vector2<f64>) -> Values {
        let mut v = [0.0; crate::can::protocol::MAX_SIGNALS];
        v[self.torque.mode] = if run { 1.0 } else { 0.0 };
        if run {
            v[self.torque.right] = torque_nm[0];
            v[self.torque.left] = torque_nm[1];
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
