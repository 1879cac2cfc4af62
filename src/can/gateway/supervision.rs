//! Input supervision: every feedback frame is checked (length, E2E CRC, alive counter, DBC
//! range) before its values may be used, and every input has a timeout. Pure logic over
//! (time, frame): no socket, no clock, no allocation.

use crate::can::Frame;
use crate::can::protocol::{CodecError, CounterCheck, CounterState, Plan, PlanError, Values};

/// The feedback inputs, in the order of the status frame's masks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    EncR = 0,
    EncL = 1,
    Pose = 2,
    Imu = 3,
}

impl Input {
    pub const ALL: [Input; 4] = [Input::EncR, Input::EncL, Input::Pose, Input::Imu];
    pub const MESSAGES: [&'static str; 4] = ["WMR_EncR", "WMR_EncL", "WMR_Pose", "WMR_Imu"];
    pub fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// Why a frame was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reject {
    Length,
    Crc,
    Repeated,
    Skipped,
    Range,
}

/// Rejections by cause.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RejectCounts {
    pub length: u32,
    pub crc: u32,
    pub repeated: u32,
    pub skipped: u32,
    pub range: u32,
}

impl RejectCounts {
    pub fn total(&self) -> u32 {
        self.length + self.crc + self.repeated + self.skipped + self.range
    }
    fn add(&mut self, r: Reject) {
        match r {
            Reject::Length => self.length += 1,
            Reject::Crc => self.crc += 1,
            Reject::Repeated => self.repeated += 1,
            Reject::Skipped => self.skipped += 1,
            Reject::Range => self.range += 1,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Slot {
    msg: usize,
    /// The message's CAN ID (what a received frame is matched on).
    id: u32,
    timeout_us: u64,
    counter: CounterState,
    last_valid_us: Option<u64>,
    last_rejected: bool,
    values: Values,
}

/// The supervisor of the four feedback inputs.
#[derive(Debug, Clone)]
pub struct Supervisor {
    slots: [Slot; 4],
    pub counts: RejectCounts,
    scratch: Values,
}

impl Supervisor {
    pub fn new(plan: &Plan) -> Result<Supervisor, PlanError> {
        Self::with_time_scale(plan, 1)
    }

    /// With every timeout stretched `scale` times (a slowed-down bus, e.g. in an emulator).
    pub fn with_time_scale(plan: &Plan, scale: u32) -> Result<Supervisor, PlanError> {
        let mut slots = [Slot {
            msg: 0,
            id: 0,
            timeout_us: 0,
            counter: CounterState::default(),
            last_valid_us: None,
            last_rejected: false,
            values: [0.0; crate::can::protocol::MAX_SIGNALS],
        }; 4];
        for (slot, name) in slots.iter_mut().zip(Input::MESSAGES) {
            slot.msg = plan.message(name)?;
            let m = &plan.messages[slot.msg];
            slot.id = m.id;
            if m.timeout_us == 0 || m.e2e.is_none() {
                return Err(PlanError::Message {
                    message: name.to_string(),
                    reason: "a feedback input needs a WmrTimeoutUs and E2E protection".into(),
                });
            }
            slot.timeout_us = u64::from(m.timeout_us) * u64::from(scale.max(1));
        }
        Ok(Supervisor {
            slots,
            counts: RejectCounts::default(),
            scratch: [0.0; crate::can::protocol::MAX_SIGNALS],
        })
    }

    /// Which input a CAN ID belongs to.
    pub fn input_of(&self, id: u32) -> Option<Input> {
        Input::ALL
            .into_iter()
            .find(|&i| self.slots[i as usize].id == id)
    }

    /// Checks one received frame at time `t_us`: `None` when it is not a feedback frame,
    /// `Some(Ok(input))` when accepted (its values replace the input's), `Some(Err(..))` when
    /// rejected (counted; the input keeps its last valid values and ages).
    pub fn on_frame(
        &mut self,
        plan: &Plan,
        t_us: u64,
        frame: &Frame,
    ) -> Option<Result<Input, (Input, Reject)>> {
        let input = self.input_of(frame.id)?;
        let slot = &mut self.slots[input as usize];
        let m = &plan.messages[slot.msg];
        let verdict = match m.decode_checked(frame.bytes(), &mut self.scratch) {
            Err(CodecError::Length { .. }) => Err(Reject::Length),
            Err(_) => Err(Reject::Crc),
            Ok(counter) => match slot.counter.check(counter) {
                CounterCheck::Repeated => Err(Reject::Repeated),
                CounterCheck::Skipped(_) => Err(Reject::Skipped),
                CounterCheck::First | CounterCheck::Next => {
                    if m.out_of_range(&self.scratch).is_some() {
                        Err(Reject::Range)
                    } else {
                        Ok(())
                    }
                }
            },
        };
        Some(match verdict {
            Ok(()) => {
                slot.values = self.scratch;
                slot.last_valid_us = Some(t_us);
                slot.last_rejected = false;
                Ok(input)
            }
            Err(r) => {
                slot.last_rejected = true;
                self.counts.add(r);
                Err((input, r))
            }
        })
    }

    /// Inputs with no valid frame within their timeout at `now_us` (never seen = stale).
    pub fn stale_mask(&self, now_us: u64) -> u8 {
        Input::ALL
            .into_iter()
            .filter(|&i| {
                let s = &self.slots[i as usize];
                s.last_valid_us
                    .is_none_or(|t| now_us.saturating_sub(t) > s.timeout_us)
            })
            .fold(0, |m, i| m | i.bit())
    }

    /// Inputs whose last frame was rejected.
    pub fn invalid_mask(&self) -> u8 {
        Input::ALL
            .into_iter()
            .filter(|&i| self.slots[i as usize].last_rejected)
            .fold(0, |m, i| m | i.bit())
    }

    pub fn values(&self, input: Input) -> &Values {
        &self.slots[input as usize].values
    }

    /// The alive counter of the input's last CRC-valid frame (0 before any, or after a resync).
    pub fn counter(&self, input: Input) -> u8 {
        self.slots[input as usize].counter.last().unwrap_or(0)
    }

    /// After a bus fault: forget counters and ages, so only frames received after it count.
    pub fn resync(&mut self) {
        for s in &mut self.slots {
            s.counter.resync();
            s.last_valid_us = None;
        }
    }
}
