//! What the bus brought since the last drive cycle, as the core's [`SensorFrame`](crate::sensors::SensorFrame) for the state
//! estimator: the drives' encoder reading every cycle (their position read back as the count
//! the scenario's encoder model declares), the IMU's yaw rate when a new IMU frame came, and a
//! pose when one came with its age: `WMR_Pose` and the `WMR_PoseAge` with the same alive
//! counter (the pose frame is full; its age travels in a frame of its own, sent right after).
//! A pose's stamp is its measurement instant on the control clock: the cycle's instant, less
//! the bus time from the pose frame's arrival to the cycle and the age it carries, to the
//! nearest control instant (the estimator keeps its history on them; a tie goes to the later
//! instant).
//!
//! Pure translation: no socket, no clock, no allocation.

use crate::can::Frame;
use crate::can::mapping::WmrSignals;
use crate::can::protocol::{Plan, PlanError};
use crate::can::supervision::{FramePair, Freshness, Protected, RejectCounts};
use crate::model::Pose;
use crate::sensors::{PoseSample, wrap_angle};

/// What became of the pose and age frames accepted (the estimator counts what became of the
/// poses it was given: `Estimator::pose_counters`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct PoseFrameCounts {
    /// Poses handed to the estimator with their age.
    pub stamped: u64,
    /// A pose frame whose age frame did not follow, or an age frame with no pose frame of its
    /// alive counter just before it: dropped.
    pub unpaired: u64,
    /// A stamped pose replaced by a newer one before a cycle took it (the estimator takes one
    /// pose per control instant, the latest, as the simulator's localization delivers them).
    pub superseded: u64,
}

/// A pose with its age, waiting for the next cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stamped {
    pose: Pose,
    /// When the pose frame arrived \[µs\].
    rx_us: u64,
    /// Its age when it was sent [µs of bus time].
    age_us: u64,
}

/// The localization's two frames, supervised, and the pose they make together.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoseInput {
    pub pose: Protected,
    pub age: Protected,
    x: usize,
    y: usize,
    theta: usize,
    age_signal: usize,
    /// The last pose frame accepted, waiting for its age.
    pair: FramePair<Pose>,
    ready: Option<Stamped>,
    /// When the last pose with its age arrived.
    stamped: Freshness,
    pub counts: PoseFrameCounts,
}

impl PoseInput {
    /// The pose and age inputs of `plan` (`sig`'s signals), timeouts stretched `scale` times.
    pub(crate) fn new(plan: &Plan, sig: &WmrSignals, scale: u32) -> Result<PoseInput, PlanError> {
        let pose = Protected::new(plan, "WMR_Pose", scale)?;
        let timeout_us = u64::from(plan.messages[pose.msg()].timeout_us) * u64::from(scale.max(1));
        Ok(PoseInput {
            pose,
            age: Protected::new(plan, "WMR_PoseAge", scale)?,
            stamped: Freshness::new(timeout_us),
            x: sig.pose.x,
            y: sig.pose.y,
            theta: sig.pose.theta,
            age_signal: sig.pose_age.age,
            pair: FramePair::default(),
            ready: None,
            counts: PoseFrameCounts::default(),
        })
    }

    /// No pose with its age within the pose's timeout (frames that never pair do not count).
    pub(crate) fn stale(&self, now_us: u64) -> bool {
        self.stamped.stale(now_us)
    }

    pub(crate) fn invalid(&self) -> bool {
        self.pose.invalid() || self.age.invalid()
    }

    /// A frame on the pose's id (`age = false`) or the age's: supervised, then an age frame
    /// pairs with the pose frame accepted just before it if it carries that frame's alive
    /// counter. Returns whether the frame was accepted.
    pub(crate) fn on_frame(
        &mut self,
        plan: &Plan,
        t_us: u64,
        frame: &Frame,
        age: bool,
        counts: &mut RejectCounts,
    ) -> bool {
        let input = if age { &mut self.age } else { &mut self.pose };
        if input.check(plan, t_us, frame, counts).is_err() {
            return false;
        }
        let c = input.counter();
        if age {
            // The age of the pose frame just before it, if that one has its counter.
            let age_us = self.age.value(self.age_signal).max(0.0) as u64;
            if let Some((pose, rx_us)) = self.pair.second(c, &mut self.counts.unpaired) {
                self.stamp(pose, rx_us, age_us);
            }
        } else {
            let v = &self.pose;
            let pose = Pose {
                x_m: v.value(self.x),
                y_m: v.value(self.y),
                // The bus carries θ modulo 2π; localizers report it in (−π, π].
                theta_rad: wrap_angle(v.value(self.theta)),
            };
            self.pair.first(c, pose, t_us, &mut self.counts.unpaired);
        }
        true
    }

    fn stamp(&mut self, pose: Pose, rx_us: u64, age_us: u64) {
        if self.ready.is_some() {
            self.counts.superseded += 1;
        }
        self.counts.stamped += 1;
        self.stamped.valid(rx_us);
        self.ready = Some(Stamped {
            pose,
            rx_us,
            age_us,
        });
    }

    /// The pose that came since the last cycle, if one did, for the cycle at control instant
    /// `step` (`step`·`dt_s`) that ran at `now_us`, on a bus whose control period is
    /// `period_us` long.
    pub(crate) fn take(
        &mut self,
        step: u64,
        dt_s: f64,
        now_us: u64,
        period_us: u64,
    ) -> Option<PoseSample> {
        let s = self.ready.take()?;
        // Bus time from the measurement to now; negative for a pose frame stamped after the
        // cycle (a clock gone wrong): a pose from the future, which the estimator refuses.
        // To the nearest control instant, a tie to the later one: `now_us` is when the cycle's
        // feedback arrived, a little after the drives sampled it.
        let back_us = now_us as f64 - s.rx_us as f64 + s.age_us as f64;
        let back = (back_us / period_us.max(1) as f64 - 0.5).ceil();
        Some(PoseSample {
            measured_at_s: (step as f64 - back) * dt_s,
            pose: s.pose,
        })
    }

    /// After a bus fault: only frames received after it count.
    pub(crate) fn resync(&mut self) {
        self.pose.resync();
        self.age.resync();
        self.pair.clear();
        self.ready = None;
        self.stamped.forget();
    }
}
