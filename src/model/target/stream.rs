//! A target streamed by a planner (beyond the dissertation, whose target is a known curve):
//! samples of D's position, velocity and acceleration at instants of their own, arriving at
//! the planner's rate (tens of hertz), while the law steps at the control rate. Between two
//! samples the latest is carried forward at constant acceleration, so the law keeps a target
//! whose velocity and acceleration are the planner's own; a sample older than the stream's
//! horizon carries nothing (the planner is lost: the face stops the robot).
//!
//! Pure: the CAN gateway turns frames into samples on its control clock and asks [`at`] every
//! cycle.
//!
//! [`at`]: TargetStream::at

use super::TargetState;

/// D's motion at one instant, as a planner sent it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetSample {
    /// The instant the sample is for, on the control clock \[s\].
    pub at_s: f64,
    /// D's position, velocity and acceleration.
    pub state: TargetState,
}

/// The latest sample of a streamed target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetStream {
    latest: Option<TargetSample>,
    /// How long a sample is carried forward \[s\].
    horizon_s: f64,
}

/// A sample the stream cannot use.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StreamError {
    /// A value is NaN or infinite.
    #[error("a target sample with a value that is not a finite number")]
    NotFinite,
    /// The sample is for an instant before the one held.
    #[error("a target sample for {at_s} s, before the one held (for {held_s} s)")]
    Older {
        /// The sample's instant \[s\].
        at_s: f64,
        /// The held sample's instant \[s\].
        held_s: f64,
    },
}

impl TargetState {
    /// This state carried forward over `tau_s` \[s\] at constant acceleration: the position and
    /// velocity a planner's sample predicts (exact for a target whose acceleration is constant;
    /// off by jerk·τ³/6 otherwise).
    pub fn carried(&self, tau_s: f64) -> TargetState {
        TargetState {
            pos_m: self.pos_m + self.vel_m_s * tau_s + self.acc_m_s2 * (0.5 * tau_s * tau_s),
            vel_m_s: self.vel_m_s + self.acc_m_s2 * tau_s,
            acc_m_s2: self.acc_m_s2,
        }
    }

    fn is_finite(&self) -> bool {
        self.pos_m
            .iter()
            .chain(&self.vel_m_s)
            .chain(&self.acc_m_s2)
            .all(|v| v.is_finite())
    }
}

impl TargetStream {
    /// A stream whose samples are carried at most `horizon_s` \[s\] (a planner's timeout).
    pub fn new(horizon_s: f64) -> TargetStream {
        TargetStream {
            latest: None,
            horizon_s,
        }
    }

    /// A new sample: it replaces the one held unless it is older (a frame late on the bus)
    /// or not finite; either is refused and the held one stays.
    pub fn push(&mut self, s: TargetSample) -> Result<(), StreamError> {
        if !(s.at_s.is_finite() && s.state.is_finite()) {
            return Err(StreamError::NotFinite);
        }
        if let Some(held) = self.latest
            && s.at_s < held.at_s
        {
            return Err(StreamError::Older {
                at_s: s.at_s,
                held_s: held.at_s,
            });
        }
        self.latest = Some(s);
        Ok(())
    }

    /// The target at `t_s`: the latest sample carried to it; None before the first sample or
    /// beyond the horizon. A sample for an instant after `t_s` (a planner a little ahead) is
    /// carried back.
    pub fn at(&self, t_s: f64) -> Option<TargetState> {
        let s = self.latest?;
        let tau_s = t_s - s.at_s;
        (tau_s.abs() <= self.horizon_s).then(|| s.state.carried(tau_s))
    }

    /// The latest sample, if any.
    pub fn latest(&self) -> Option<TargetSample> {
        self.latest
    }

    /// Forgets every sample (a bus fault: only samples received after it count).
    pub fn forget(&mut self) {
        self.latest = None;
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector2;

    use super::*;
    use crate::model::target::Trajectory;

    #[test]
    fn a_constant_acceleration_target_is_carried_exactly() {
        let s = TargetState {
            pos_m: Vector2::new(1.0, -2.0),
            vel_m_s: Vector2::new(0.5, 0.25),
            acc_m_s2: Vector2::new(-0.1, 0.2),
        };
        let c = s.carried(2.0);
        assert!((c.pos_m - Vector2::new(1.0 + 1.0 - 0.2, -2.0 + 0.5 + 0.4)).norm() < 1e-15);
        assert!((c.vel_m_s - Vector2::new(0.3, 0.65)).norm() < 1e-15);
        assert_eq!(c.acc_m_s2, s.acc_m_s2);
    }

    #[test]
    fn the_circle_sampled_at_50_hz_is_carried_within_its_jerk_bound() {
        // R = 3 m, υ = 0.2 rad/s: jerk R υ³ = 0.024 m/s³, over 20 ms: 3.2e-8 m.
        let circle = Trajectory::CIRCLE;
        let mut stream = TargetStream::new(0.1);
        let mut worst = 0.0_f64;
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            if k % 20 == 0 {
                let state = circle.at(t);
                stream.push(TargetSample { at_s: t, state }).unwrap();
            }
            let e = (stream.at(t).unwrap().pos_m - circle.at(t).pos_m).norm();
            worst = worst.max(e);
        }
        let bound = 3.0 * 0.2f64.powi(3) * 0.02f64.powi(3) / 6.0;
        assert!(
            worst > 0.0 && worst <= bound * 1.01,
            "{worst:e} against {bound:e}"
        );
    }

    #[test]
    fn no_target_before_a_sample_beyond_the_horizon_or_from_a_bad_sample() {
        let mut stream = TargetStream::new(0.1);
        assert_eq!(stream.at(0.0), None);
        let state = Trajectory::CIRCLE.at(1.0);
        stream.push(TargetSample { at_s: 1.0, state }).unwrap();
        assert!(stream.at(1.0999).is_some() && stream.at(0.9001).is_some());
        assert_eq!(stream.at(1.1001), None);
        let older = TargetSample { at_s: 0.5, state };
        assert!(matches!(stream.push(older), Err(StreamError::Older { .. })));
        let mut nan = TargetSample { at_s: 2.0, state };
        nan.state.vel_m_s.x = f64::NAN;
        assert_eq!(stream.push(nan), Err(StreamError::NotFinite));
        assert_eq!(stream.latest().unwrap().at_s, 1.0);
        stream.forget();
        assert_eq!(stream.at(1.0), None);
    }
}
