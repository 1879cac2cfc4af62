//! Input supervision: every E2E-protected frame is checked (length, E2E CRC, alive counter, DBC
//! range) before its values may be used, and every input has a timeout. Pure logic over
//! (time, frame): no socket, no clock, no allocation. The localization and the IMU are such
//! inputs on every bus; so are the `wmr` profile's encoder frames.

use serde::ser::{Serialize, SerializeStruct, Serializer};

use crate::can::protocol::{
    CodecError, CounterCheck, CounterState, MAX_SIGNALS, Plan, PlanError, Values,
};
use crate::can::{CanId, Frame};

/// The feedback inputs, in the order of the status frame's masks: the right and left drives'
/// feedback (whatever the profile), the pose, the IMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// The right drive's feedback.
    DriveR = 0,
    /// The left drive's feedback.
    DriveL = 1,
    /// The localization's pose.
    Pose = 2,
    /// The IMU's yaw rate.
    Imu = 3,
}

impl Input {
    /// The input's bit in the status frame's masks.
    pub fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// Why a frame was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reject {
    /// Another length than the DBC's.
    Length,
    /// A wrong E2E CRC.
    Crc,
    /// The alive counter repeated.
    Repeated,
    /// The alive counter skipped (frames lost).
    Skipped,
    /// A value outside its signal's range.
    Range,
}

/// Rejections by cause.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RejectCounts {
    /// [`Reject::Length`].
    pub length: u32,
    /// [`Reject::Crc`].
    pub crc: u32,
    /// [`Reject::Repeated`].
    pub repeated: u32,
    /// [`Reject::Skipped`].
    pub skipped: u32,
    /// [`Reject::Range`].
    pub range: u32,
}

impl RejectCounts {
    /// All rejections.
    pub fn total(&self) -> u32 {
        self.length
            .saturating_add(self.crc)
            .saturating_add(self.repeated)
            .saturating_add(self.skipped)
            .saturating_add(self.range)
    }

    /// Counts one rejection of cause `r`.
    pub fn add(&mut self, r: Reject) {
        let c = match r {
            Reject::Length => &mut self.length,
            Reject::Crc => &mut self.crc,
            Reject::Repeated => &mut self.repeated,
            Reject::Skipped => &mut self.skipped,
            Reject::Range => &mut self.range,
        };
        *c = c.saturating_add(1);
    }
}

impl Serialize for RejectCounts {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("RejectCounts", 6)?;
        st.serialize_field("total", &self.total())?;
        st.serialize_field("length", &self.length)?;
        st.serialize_field("crc", &self.crc)?;
        st.serialize_field("repeated", &self.repeated)?;
        st.serialize_field("skipped", &self.skipped)?;
        st.serialize_field("range", &self.range)?;
        st.end()
    }
}

/// How long an input may go without a valid frame, and whether its last frame was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Freshness {
    timeout_us: u64,
    last_valid_us: Option<u64>,
    last_rejected: bool,
}

impl Freshness {
    /// An input never seen, with a timeout of `timeout_us` \[µs\].
    pub fn new(timeout_us: u64) -> Freshness {
        Freshness {
            timeout_us,
            last_valid_us: None,
            last_rejected: false,
        }
    }

    /// A valid frame came at `t_us` \[µs\].
    pub fn valid(&mut self, t_us: u64) {
        self.last_valid_us = Some(t_us);
        self.last_rejected = false;
    }

    /// A frame was rejected.
    pub fn rejected(&mut self) {
        self.last_rejected = true;
    }

    /// No valid frame within the timeout at `now_us` (never seen = stale).
    pub fn stale(&self, now_us: u64) -> bool {
        self.last_valid_us
            .is_none_or(|t| now_us.saturating_sub(t) > self.timeout_us)
    }

    /// Whether the last frame was rejected.
    pub fn invalid(&self) -> bool {
        self.last_rejected
    }

    /// Only frames after this count.
    pub fn forget(&mut self) {
        self.last_valid_us = None;
    }
}

/// One E2E-protected input message.
#[derive(Debug, Clone, Copy)]
pub struct Protected {
    msg: usize,
    id: CanId,
    counter: CounterState,
    fresh: Freshness,
    values: Values,
}

impl Protected {
    /// The message `name` of `plan`, which must carry a timeout and E2E protection; timeouts
    /// stretched `scale` times (a slowed-down bus).
    pub fn new(plan: &Plan, name: &str, scale: u32) -> Result<Protected, PlanError> {
        let msg = plan.message(name)?;
        let m = &plan.messages[msg];
        if m.timeout_us == 0 || m.e2e.is_none() {
            return Err(PlanError::Message {
                message: name.to_string(),
                reason: "a feedback input needs a WmrTimeoutUs and E2E protection".into(),
            });
        }
        Ok(Protected {
            msg,
            id: m.id,
            counter: CounterState::default(),
            fresh: Freshness::new(u64::from(m.timeout_us) * u64::from(scale.max(1))),
            values: [0.0; MAX_SIGNALS],
        })
    }

    /// The message's CAN id.
    pub fn id(&self) -> CanId {
        self.id
    }

    /// The message's index in the plan.
    pub fn msg(&self) -> usize {
        self.msg
    }

    /// Checks a frame on this input's id received at `t_us`: accepted (its values replace the
    /// input's) or rejected (counted; the input keeps its last valid values and ages).
    pub fn check(
        &mut self,
        plan: &Plan,
        t_us: u64,
        frame: &Frame,
        counts: &mut RejectCounts,
    ) -> Result<(), Reject> {
        let Some(m) = plan.messages.get(self.msg) else {
            return Err(Reject::Length);
        };
        let mut scratch = [0.0; MAX_SIGNALS];
        let verdict = match m.decode_checked(frame.bytes(), &mut scratch) {
            Err(CodecError::Length { .. }) => Err(Reject::Length),
            Err(_) => Err(Reject::Crc),
            Ok(counter) => match self.counter.check(counter) {
                CounterCheck::Repeated => Err(Reject::Repeated),
                CounterCheck::Skipped(_) => Err(Reject::Skipped),
                CounterCheck::First | CounterCheck::Next => match m.out_of_range(&scratch) {
                    Some(_) => Err(Reject::Range),
                    None => Ok(()),
                },
            },
        };
        match verdict {
            Ok(()) => {
                self.values = scratch;
                self.fresh.valid(t_us);
            }
            Err(r) => {
                self.fresh.rejected();
                counts.add(r);
            }
        }
        verdict
    }

    /// No valid frame within the timeout at `now_us` \[µs\].
    pub fn stale(&self, now_us: u64) -> bool {
        self.fresh.stale(now_us)
    }

    /// Whether the last frame was rejected.
    pub fn invalid(&self) -> bool {
        self.fresh.invalid()
    }

    /// The last valid frame's signal values.
    pub fn values(&self) -> &Values {
        &self.values
    }

    /// One value of the last valid frame (0 for an index the message does not have).
    pub fn value(&self, signal: usize) -> f64 {
        self.values.get(signal).copied().unwrap_or(0.0)
    }

    /// The alive counter of the input's last CRC-valid frame (0 before any, or after a resync).
    pub fn counter(&self) -> u8 {
        self.counter.last().unwrap_or(0)
    }

    /// After a bus fault: forget counter and age, so only frames received after it count.
    pub fn resync(&mut self) {
        self.counter.resync();
        self.fresh.forget();
    }

    /// After a bus fault, for an input whose age counts across it: forget the counter only
    /// (the next frame's is not judged against one from before the fault).
    pub fn resync_counter(&mut self) {
        self.counter.resync();
    }
}

/// One sample sent as two frames (a pose and its age, a target and its motion): the first
/// frame's payload waits for the second frame with the same alive counter. A first frame
/// replaced before its second came, a second with another counter (both dropped) or with no
/// first are counted unpaired.
#[derive(Debug, Clone, Copy)]
pub struct FramePair<T> {
    /// The first frame's counter, payload and arrival \[µs\].
    pending: Option<(u8, T, u64)>,
}

impl<T: Copy> Default for FramePair<T> {
    fn default() -> FramePair<T> {
        FramePair { pending: None }
    }
}

impl<T: Copy> FramePair<T> {
    /// The first frame of a pair, alive counter `counter`, arrived at `rx_us`.
    pub fn first(&mut self, counter: u8, payload: T, rx_us: u64, unpaired: &mut u64) {
        if self.pending.replace((counter, payload, rx_us)).is_some() {
            *unpaired += 1; // its second frame never came
        }
    }

    /// The second frame, alive counter `counter`: the first's payload and arrival if it has
    /// that counter.
    pub fn second(&mut self, counter: u8, unpaired: &mut u64) -> Option<(T, u64)> {
        match self.pending.take() {
            Some((c, payload, rx_us)) if c == counter => Some((payload, rx_us)),
            Some(_) => {
                *unpaired += 2; // another sample's second frame (its own first lost)
                None
            }
            None => {
                *unpaired += 1;
                None
            }
        }
    }

    /// Forgets a first frame waiting for its second.
    pub fn clear(&mut self) {
        self.pending = None;
    }
}
