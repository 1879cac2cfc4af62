//! Frames ↔ measurement: which signal of which message carries which sensor reading, looked up
//! by name in the plan once, and the unwrapping of the single-turn angles the bus carries.

use std::f64::consts::{PI, TAU};

use nalgebra::Vector2;

use super::supervision::{Input, Supervisor};
use crate::can::protocol::{Plan, PlanError, Values};
use crate::model::{Measurement, Pose};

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

/// Signal indices of every sensor reading and command, resolved by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeedbackMap {
    pub enc: [(usize, usize, usize); 2], // (message, speed, angle) for R, L
    pub pose: (usize, usize, usize, usize), // (message, x, y, theta)
    pub imu: (usize, usize),             // (message, yaw rate)
    pub torque: (usize, usize, usize, usize), // (message, mode, τ_R, τ_L)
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

impl FeedbackMap {
    pub fn new(plan: &Plan) -> Result<FeedbackMap, PlanError> {
        let sig = |m: usize, s: &str| plan.messages[m].signal(s);
        let enc = |name: &str, p: &str| -> Result<(usize, usize, usize), PlanError> {
            let m = plan.message(name)?;
            Ok((
                m,
                sig(m, &format!("{p}_Speed"))?,
                sig(m, &format!("{p}_Angle"))?,
            ))
        };
        let pose = plan.message("WMR_Pose")?;
        let imu = plan.message("WMR_Imu")?;
        let torque = plan.message("WMR_TorqueCmd")?;
        let status = plan.message("WMR_GatewayStatus")?;
        Ok(FeedbackMap {
            enc: [enc("WMR_EncR", "EncR")?, enc("WMR_EncL", "EncL")?],
            pose: (
                pose,
                sig(pose, "Pose_X")?,
                sig(pose, "Pose_Y")?,
                sig(pose, "Pose_Theta")?,
            ),
            imu: (imu, sig(imu, "Imu_YawRate")?),
            torque: (
                torque,
                sig(torque, "Torque_Mode")?,
                sig(torque, "Torque_R")?,
                sig(torque, "Torque_L")?,
            ),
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

    /// The measurement the supervised inputs hold (angles unwrapped by `unwrap` = [φ_R, φ_L, θ]).
    pub fn measurement(
        &self,
        sup: &Supervisor,
        unwrap: &mut [AngleUnwrap; 3],
        t_s: f64,
    ) -> Measurement {
        let r = sup.values(Input::EncR);
        let l = sup.values(Input::EncL);
        let p = sup.values(Input::Pose);
        let i = sup.values(Input::Imu);
        let [er, el] = self.enc;
        Measurement {
            t_s,
            wheel_angle_rad: Vector2::new(unwrap[0].update(r[er.2]), unwrap[1].update(l[el.2])),
            wheel_speed_rad_s: Vector2::new(r[er.1], l[el.1]),
            yaw_rate_rad_s: i[self.imu.1],
            pose: Pose {
                x_m: p[self.pose.1],
                y_m: p[self.pose.2],
                theta_rad: unwrap[2].update(p[self.pose.3]),
            },
        }
    }

    /// The robot side: the values of each sensor message for a measurement.
    pub fn sensor_values(&self, plan: &Plan, m: &Measurement) -> [Values; 4] {
        // An angle just below 2π rounds up to the raw value 2^n, one past the last: send 0.
        let turn = |msg: usize, sig: usize, x: f64| {
            let s = &plan.messages[msg].signals[sig];
            let w = wrap_two_pi(x);
            if s.to_raw(w) > s.raw_max { 0.0 } else { w }
        };
        let mut v = [[0.0; crate::can::protocol::MAX_SIGNALS]; 4];
        for (w, (msg, speed, angle)) in self.enc.into_iter().enumerate() {
            v[w][speed] = m.wheel_speed_rad_s[w];
            v[w][angle] = turn(msg, angle, m.wheel_angle_rad[w]);
        }
        v[2][self.pose.1] = m.pose.x_m;
        v[2][self.pose.2] = m.pose.y_m;
        v[2][self.pose.3] = turn(self.pose.0, self.pose.3, m.pose.theta_rad);
        v[3][self.imu.1] = m.yaw_rate_rad_s;
        v
    }

    /// Message indices of the sensor messages, in [`Input`] order.
    pub fn sensor_messages(&self) -> [usize; 4] {
        [self.enc[0].0, self.enc[1].0, self.pose.0, self.imu.0]
    }

    pub fn torque_values(&self, run: bool, torque_nm: &Vector2<f64>) -> Values {
        let mut v = [0.0; crate::can::protocol::MAX_SIGNALS];
        v[self.torque.1] = if run { 1.0 } else { 0.0 };
        if run {
            v[self.torque.2] = torque_nm[0];
            v[self.torque.3] = torque_nm[1];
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
