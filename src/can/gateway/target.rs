//! The target from a planner on the bus (the gateway config's `target = "bus"`): `WMR_Target`
//! (D's position and the sample's age) and `WMR_TargetMotion` (its velocity and acceleration)
//! with the same alive counter, sent one after the other at the planner's rate. A pair is a
//! sample of the core's [`TargetStream`], stamped on the drives' clock as a pose is on the
//! law's (the cycle's instant, less the bus time since the pair's first frame and the age it
//! carries; not rounded: the stream carries the sample to each cycle's instant).
//!
//! Pure translation: no socket, no clock, no allocation.

use nalgebra::Vector2;
use serde::Serialize;

use crate::can::Frame;
use crate::can::mapping::TargetSignals;
use crate::can::protocol::{Plan, PlanError};
use crate::can::supervision::{FramePair, Freshness, Protected, RejectCounts};
use crate::model::{TargetSample, TargetState, TargetStream};

/// What became of the planner's frames accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct TargetFrameCounts {
    /// Pairs handed to the stream.
    pub samples: u64,
    /// A target frame whose motion frame did not follow, or a motion frame without the target
    /// frame of its counter just before it: dropped.
    pub unpaired: u64,
    /// A pair the stream refused: a sample for an instant before the one it holds.
    pub older: u64,
}

/// A pair's first frame, waiting for its motion frame.
#[derive(Debug, Clone, Copy)]
struct Position {
    pos_m: Vector2<f64>,
    age_us: u64,
}

/// A whole sample, waiting for the next cycle.
#[derive(Debug, Clone, Copy)]
struct Received {
    state: TargetState,
    rx_us: u64,
    age_us: u64,
}

/// The planner's two frames, supervised, and the stream they feed.
#[derive(Debug, Clone, Copy)]
pub struct TargetInput {
    /// The target frame's supervision.
    pub target: Protected,
    /// The motion frame's supervision.
    pub motion: Protected,
    sig: TargetSignals,
    pair: FramePair<Position>,
    ready: Option<Received>,
    /// When the last whole pair arrived.
    paired: Freshness,
    stream: TargetStream,
    /// What became of the planner's frames.
    pub counts: TargetFrameCounts,
}

impl TargetInput {
    /// The planner's inputs of `plan`, timeouts stretched `scale` times (the control clock is
    /// not: a sample is carried at most the DBC's timeout of control time).
    pub fn new(plan: &Plan, scale: u32) -> Result<TargetInput, PlanError> {
        let target = Protected::new(plan, "WMR_Target", scale)?;
        let motion = Protected::new(plan, "WMR_TargetMotion", scale)?;
        let timeout_us = u64::from(plan.messages[target.msg()].timeout_us);
        Ok(TargetInput {
            target,
            motion,
            sig: TargetSignals::new(plan)?,
            pair: FramePair::default(),
            ready: None,
            paired: Freshness::new(timeout_us * u64::from(scale.max(1))),
            stream: TargetStream::new(timeout_us as f64 * 1e-6),
            counts: TargetFrameCounts::default(),
        })
    }

    /// No whole pair within the target's timeout.
    pub fn stale(&self, now_us: u64) -> bool {
        self.paired.stale(now_us)
    }

    /// Whether either frame fails its checks now.
    pub fn invalid(&self) -> bool {
        self.target.invalid() || self.motion.invalid()
    }

    /// A frame on the target's id (`motion = false`) or the motion's: supervised, then a motion
    /// frame pairs with the target frame accepted just before it if it carries its counter.
    /// Returns whether the frame was accepted.
    pub fn on_frame(
        &mut self,
        plan: &Plan,
        t_us: u64,
        frame: &Frame,
        motion: bool,
        counts: &mut RejectCounts,
    ) -> bool {
        let input = if motion {
            &mut self.motion
        } else {
            &mut self.target
        };
        if input.check(plan, t_us, frame, counts).is_err() {
            return false;
        }
        let counter = input.counter();
        if !motion {
            let (t, s) = (&self.target, self.sig);
            let p = Position {
                pos_m: Vector2::new(t.value(s.x), t.value(s.y)),
                age_us: t.value(s.age).max(0.0) as u64,
            };
            self.pair.first(counter, p, t_us, &mut self.counts.unpaired);
            return true;
        }
        if let Some((p, rx_us)) = self.pair.second(counter, &mut self.counts.unpaired) {
            let (m, s) = (&self.motion, self.sig);
            self.ready = Some(Received {
                state: TargetState {
                    pos_m: p.pos_m,
                    vel_m_s: Vector2::new(m.value(s.vx), m.value(s.vy)),
                    acc_m_s2: Vector2::new(m.value(s.ax), m.value(s.ay)),
                },
                rx_us,
                age_us: p.age_us,
            });
            self.paired.valid(t_us);
        }
        true
    }

    /// The target at a drive cycle of instant `t_s` on the drives' clock (their cycles times
    /// the control period) that ran at `now_us`, on a bus whose control period is `period_us`
    /// long: the stream, given the sample that came since the last cycle, if one did, stamped
    /// at `t_s` less the bus time since its first frame arrived and its age. None: no sample
    /// yet, or the latest beyond its horizon.
    ///
    /// The drives' clock, not the law's steps (they start at the first law step) nor bus time
    /// throughout (an emulated robot in lockstep runs a control period per exchange, however
    /// long it takes on the bus): a planner's samples are for instants of the robot's world.
    pub fn at(&mut self, t_s: f64, now_us: u64, period_us: u64, dt_s: f64) -> Option<TargetState> {
        if let Some(r) = self.ready.take() {
            let back_us = now_us as f64 - r.rx_us as f64 + r.age_us as f64;
            let at_s = t_s - back_us / period_us.max(1) as f64 * dt_s;
            match self.stream.push(TargetSample {
                at_s,
                state: r.state,
            }) {
                Ok(()) => self.counts.samples += 1,
                Err(_) => self.counts.older += 1,
            }
        }
        self.stream.at(t_s)
    }

    /// After a bus fault: only frames received after it count.
    pub fn resync(&mut self) {
        self.target.resync();
        self.motion.resync();
        self.pair.clear();
        self.ready = None;
        self.paired.forget();
        self.stream.forget();
    }
}
