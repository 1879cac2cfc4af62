//! The DBC parsed once into a plan the hot path can run without lookups or allocation.

use std::path::Path;

use can_dbc::{
    AttributeValue, ByteOrder, Dbc, MessageId, NumericValue, SignalExtendedValueType, ValueType,
};

use crate::can::CanId;

/// At most this many signals per message: a plan refuses a message with more, and the codec
/// holds a message's values in a fixed array of this size, so decoding allocates nothing.
pub const MAX_SIGNALS: usize = 12;

/// A DBC this gateway cannot use, naming what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The I/O error as text: a plan error is `Clone` and `PartialEq` (the profiles' and the
    /// sensing config's errors wrap it, and tests compare them), which `std::io::Error` is not.
    #[error("cannot read `{path}`: {reason}")]
    Read {
        /// The DBC file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The DBC does not parse.
    #[error("DBC does not parse: {0}")]
    Parse(#[source] can_dbc::DbcError),
    /// `Baudrate` out of range [bit/s].
    #[error("`Baudrate` {0} is out of range")]
    Bitrate(u64),
    /// `WmrControlRateHz` out of range \[Hz\].
    #[error("`WmrControlRateHz` {0} is out of range")]
    ControlRate(u64),
    /// A message this codec cannot use.
    #[error("message `{message}`: {reason}")]
    Message {
        /// The message's name.
        message: String,
        /// What is wrong.
        reason: String,
    },
    /// A signal this codec cannot use.
    #[error("signal `{message}.{signal}`: {problem}")]
    Signal {
        /// The message's name.
        message: String,
        /// The signal's name.
        signal: String,
        /// The cause.
        #[source]
        problem: SignalProblem,
    },
    /// A message the protocol needs is missing (its name).
    #[error("DBC has no message `{0}`")]
    NoMessage(String),
    /// A signal the protocol needs is missing.
    #[error("message `{message}` has no signal `{signal}`")]
    NoSignal {
        /// The message's name.
        message: String,
        /// The signal's name.
        signal: String,
    },
}

/// Why a DBC signal does not fit this codec or its message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SignalProblem {
    #[error("big-endian signals are not supported by this codec")]
    BigEndian,
    #[error("IEEE double signals are not supported by this codec")]
    Double,
    #[error("does not fit the message (or wider than 32 bits)")]
    DoesNotFit,
    #[error("an IEEE float32 signal must be 32 bits wide")]
    FloatWidth,
    #[error("factor must be finite and non-zero, offset finite")]
    Scaling,
    #[error("range must be finite")]
    RangeNotFinite,
    #[error("range [{min}, {max}] does not fit its {size} bits ({lo} to {hi})")]
    RangeDoesNotFit {
        min: f64,
        max: f64,
        size: u32,
        lo: f64,
        hi: f64,
    },
    #[error("overlaps `{0}`")]
    Overlaps(String),
}

/// How a signal's bits hold its raw value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RawKind {
    /// An unsigned integer.
    Unsigned,
    /// A two's-complement integer.
    Signed,
    /// IEEE 754 binary32 (`SIG_VALTYPE_ … : 1`), as ODrive sends positions and torques.
    Float32,
}

/// One signal, ready to pack: little-endian (Intel), an integer or an IEEE float, scaled
/// linearly.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalPlan {
    /// The signal's name.
    pub name: String,
    /// Position of the least significant bit in the 64-bit little-endian payload.
    pub start_bit: u32,
    /// Its length \[bits\].
    pub size: u32,
    /// How its bits hold the raw value.
    pub kind: RawKind,
    /// physical = raw × factor + offset.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
    /// Physical range from the DBC; a value outside it is invalid.
    pub min: f64,
    /// The range's upper end.
    pub max: f64,
    /// The raw integer range the signal's bits carry.
    pub raw_min: f64,
    /// Its upper end.
    pub raw_max: f64,
}

impl SignalPlan {
    /// The raw value a physical value packs to, before the range check (cantools' rounding;
    /// a float signal is not rounded).
    pub fn to_raw(&self, value: f64) -> f64 {
        let raw = (value - self.offset) / self.factor;
        match self.kind {
            RawKind::Float32 => raw,
            _ => raw.round_ties_even(),
        }
    }

    /// The physical interval the signal's bits can carry.
    pub fn carried(&self) -> (f64, f64) {
        let (a, b) = (
            self.to_physical(self.raw_min),
            self.to_physical(self.raw_max),
        );
        (a.min(b), a.max(b))
    }

    /// Whether the DBC gives the signal a range ([min, max] with min < max; cantools reads
    /// [0|0] as "none").
    pub fn has_range(&self) -> bool {
        self.min < self.max
    }

    /// The physical value of a raw one.
    pub fn to_physical(&self, raw: f64) -> f64 {
        raw * self.factor + self.offset
    }
}

/// AUTOSAR E2E profile 2 on a message: byte 0 = CRC, low nibble of byte 1 = alive counter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct E2e {
    /// DataIDList = 16 × this DataID.
    pub data_id: u8,
    /// The CRC's signal index.
    pub crc_signal: usize,
    /// The alive counter's signal index.
    pub counter_signal: usize,
}

/// One message of the DBC with its timing and protection.
#[derive(Debug, Clone, PartialEq)]
pub struct MessagePlan {
    /// The message's name.
    pub name: String,
    /// Its CAN id.
    pub id: CanId,
    /// Its length \[bytes\].
    pub len: u8,
    /// `GenMsgCycleTime` \[ms\] as µs; 0 = not cyclic.
    pub cycle_us: u32,
    /// `WmrTimeoutUs`: the receiver's timeout; 0 = none.
    pub timeout_us: u32,
    /// Its E2E protection, if any.
    pub e2e: Option<E2e>,
    /// Its signals.
    pub signals: Vec<SignalPlan>,
}

impl MessagePlan {
    /// The index of the signal `name`.
    pub fn signal(&self, name: &str) -> Result<usize, PlanError> {
        self.signals
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| PlanError::NoSignal {
                message: self.name.clone(),
                signal: name.to_string(),
            })
    }
}

/// The whole protocol.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The messages.
    pub messages: Vec<MessagePlan>,
    /// `Baudrate` [bit/s].
    pub bitrate: u32,
    /// `WmrControlRateHz` of the gateway node.
    pub control_rate_hz: u32,
}

fn attr_u64(v: Option<&AttributeValue>) -> Option<u64> {
    match v? {
        AttributeValue::Uint(u) => Some(*u),
        AttributeValue::Int(i) => u64::try_from(*i).ok(),
        AttributeValue::Double(d) if *d >= 0.0 && d.fract() == 0.0 => Some(*d as u64),
        _ => None,
    }
}

fn num(v: &NumericValue) -> f64 {
    match *v {
        NumericValue::Uint(u) => u as f64,
        NumericValue::Int(i) => i as f64,
        NumericValue::Double(d) => d,
    }
}

impl Plan {
    /// Parses DBC text and checks that every message fits this gateway's codec.
    pub fn from_dbc(text: &str) -> Result<Plan, PlanError> {
        let dbc = Dbc::try_from(text).map_err(PlanError::Parse)?;
        let bitrate = dbc
            .attribute_values_database
            .iter()
            .find(|a| a.name == "Baudrate")
            .and_then(|a| attr_u64(Some(&a.value)))
            .or_else(|| attr_u64(dbc.attribute_default("Baudrate")))
            .unwrap_or(500_000);
        let bitrate = u32::try_from(bitrate)
            .ok()
            .filter(|&b| b > 0)
            .ok_or(PlanError::Bitrate(bitrate))?;
        let control_rate_hz = dbc
            .attribute_values_node
            .iter()
            .find(|a| a.name == "WmrControlRateHz")
            .and_then(|a| attr_u64(Some(&a.value)))
            .or_else(|| attr_u64(dbc.attribute_default("WmrControlRateHz")))
            .unwrap_or(1000);
        let control_rate_hz = u32::try_from(control_rate_hz)
            .ok()
            .filter(|&r| (1..=1_000_000).contains(&r))
            .ok_or(PlanError::ControlRate(control_rate_hz))?;
        let mut messages = Vec::new();
        for m in &dbc.messages {
            let msg_err = |reason: String| PlanError::Message {
                message: m.name.clone(),
                reason,
            };
            let id = match m.id {
                MessageId::Standard(id) => CanId::standard(id),
                MessageId::Extended(id) => CanId::extended(id),
            }
            .ok_or_else(|| msg_err("the id does not fit its kind".into()))?;
            if m.size > 8 {
                return Err(msg_err(format!("length {} not in 0..=8", m.size)));
            }
            if m.signals.len() > MAX_SIGNALS {
                return Err(msg_err(format!("more than {MAX_SIGNALS} signals")));
            }
            let mut signals = Vec::new();
            for s in &m.signals {
                let sig_err = |problem| PlanError::Signal {
                    message: m.name.clone(),
                    signal: s.name.clone(),
                    problem,
                };
                let plan = signal_plan(&dbc, m.id, s, m.size).map_err(sig_err)?;
                if let Some(other) = signals.iter().find(|o: &&SignalPlan| o.overlaps(&plan)) {
                    return Err(sig_err(SignalProblem::Overlaps(other.name.clone())));
                }
                signals.push(plan);
            }
            if messages.iter().any(|o: &MessagePlan| o.id == id) {
                return Err(msg_err(format!("id {id} is used twice")));
            }
            let cycle_us = attr_u64(dbc.resolved_message_attribute(m.id, "GenMsgCycleTime"))
                .unwrap_or(0)
                .checked_mul(1000)
                .and_then(|us| u32::try_from(us).ok())
                .ok_or_else(|| msg_err("GenMsgCycleTime out of range".into()))?;
            let timeout_us = attr_u64(dbc.resolved_message_attribute(m.id, "WmrTimeoutUs"))
                .map_or(Some(0), |t| u32::try_from(t).ok())
                .ok_or_else(|| msg_err("WmrTimeoutUs out of range".into()))?;
            let profile = match dbc.resolved_message_attribute(m.id, "WmrE2EProfile") {
                Some(AttributeValue::String(s)) => s.clone(),
                _ => String::new(),
            };
            let e2e = if profile == "P02" {
                let data_id = attr_u64(dbc.resolved_message_attribute(m.id, "WmrE2EDataID"))
                    .filter(|&d| d <= 255)
                    .ok_or_else(|| {
                        msg_err("E2E profile 2 needs a WmrE2EDataID in 0..=255".into())
                    })?;
                // Profile 2 fixes where its fields are; the DBC must agree.
                let crc_signal = signals
                    .iter()
                    .position(|s| s.name.ends_with("_CRC"))
                    .filter(|&i| signals[i].start_bit == 0 && signals[i].size == 8)
                    .ok_or_else(|| msg_err("E2E profile 2 needs a *_CRC signal at 0|8".into()))?;
                let counter_signal = signals
                    .iter()
                    .position(|s| s.name.ends_with("_Counter"))
                    .filter(|&i| signals[i].start_bit == 8 && signals[i].size == 4)
                    .ok_or_else(|| {
                        msg_err("E2E profile 2 needs a *_Counter signal at 8|4".into())
                    })?;
                if m.size < 2 {
                    return Err(msg_err("E2E profile 2 needs at least 2 bytes".into()));
                }
                Some(E2e {
                    data_id: data_id as u8,
                    crc_signal,
                    counter_signal,
                })
            } else {
                None
            };
            messages.push(MessagePlan {
                name: m.name.clone(),
                id,
                len: m.size as u8,
                cycle_us,
                timeout_us,
                e2e,
                signals,
            });
        }
        Ok(Plan {
            messages,
            bitrate,
            control_rate_hz,
        })
    }

    /// The project's own DBC.
    pub fn wmr() -> Plan {
        Plan::from_dbc(super::WMR_DBC).expect("the built-in DBC is valid (tested)")
    }

    /// The DBC file at `path`, or the project's own when there is none.
    pub fn load(path: Option<&Path>) -> Result<Plan, PlanError> {
        let Some(p) = path else {
            return Ok(Plan::wmr());
        };
        let text = std::fs::read_to_string(p).map_err(|e| PlanError::Read {
            path: p.display().to_string(),
            reason: e.to_string(),
        })?;
        Plan::from_dbc(&text)
    }

    /// The control period the DBC's control rate sets, in whole µs (the bus's timing).
    pub fn control_period_us(&self) -> u64 {
        u64::from(1_000_000 / self.control_rate_hz.max(1))
    }

    /// The control period \[s\] the law steps by.
    pub fn control_period_s(&self) -> f64 {
        1.0 / f64::from(self.control_rate_hz.max(1))
    }

    /// The index of the message `name`.
    pub fn message(&self, name: &str) -> Result<usize, PlanError> {
        self.messages
            .iter()
            .position(|m| m.name == name)
            .ok_or_else(|| PlanError::NoMessage(name.to_string()))
    }

    /// The message with this CAN ID (a linear scan over a handful of messages: no allocation).
    pub fn by_id(&self, id: CanId) -> Option<usize> {
        self.messages.iter().position(|m| m.id == id)
    }
}

/// One DBC signal checked against what this codec and its message can carry, or why not.
fn signal_plan(
    dbc: &Dbc,
    msg: MessageId,
    s: &can_dbc::Signal,
    msg_len: u64,
) -> Result<SignalPlan, SignalProblem> {
    if s.byte_order != ByteOrder::LittleEndian {
        return Err(SignalProblem::BigEndian);
    }
    let kind = match dbc.extended_value_type_for_signal(msg, &s.name) {
        Some(SignalExtendedValueType::IEEEfloat32Bit) => RawKind::Float32,
        Some(SignalExtendedValueType::IEEEdouble64bit) => {
            return Err(SignalProblem::Double);
        }
        _ if s.value_type == ValueType::Signed => RawKind::Signed,
        _ => RawKind::Unsigned,
    };
    // Checked: the parser takes any u64 start bit, and a wrapped sum would pass the bound.
    let end_bit = s.start_bit.checked_add(s.size);
    if s.size == 0 || s.size > 32 || end_bit.is_none_or(|end| end > 8 * msg_len) {
        return Err(SignalProblem::DoesNotFit);
    }
    if kind == RawKind::Float32 && s.size != 32 {
        return Err(SignalProblem::FloatWidth);
    }
    if !(s.factor.is_finite() && s.factor != 0.0 && s.offset.is_finite()) {
        return Err(SignalProblem::Scaling);
    }
    let size = s.size as i32;
    let (raw_min, raw_max) = match kind {
        RawKind::Unsigned => (0.0, 2f64.powi(size) - 1.0),
        RawKind::Signed => (-(2f64.powi(size - 1)), 2f64.powi(size - 1) - 1.0),
        RawKind::Float32 => (f64::from(f32::MIN), f64::from(f32::MAX)),
    };
    let plan = SignalPlan {
        name: s.name.clone(),
        start_bit: s.start_bit as u32,
        size: s.size as u32,
        kind,
        factor: s.factor,
        offset: s.offset,
        min: num(&s.min),
        max: num(&s.max),
        raw_min,
        raw_max,
    };
    if !(plan.min.is_finite() && plan.max.is_finite()) {
        return Err(SignalProblem::RangeNotFinite);
    }
    // Every value the DBC calls valid must be encodable: a range wider than the raw width
    // would make the gateway fail to send a value it accepted.
    if plan.has_range() {
        let fits = |v: f64| {
            let raw = plan.to_raw(v);
            raw >= plan.raw_min && raw <= plan.raw_max
        };
        if !(fits(plan.min) && fits(plan.max)) {
            let (lo, hi) = plan.carried();
            return Err(SignalProblem::RangeDoesNotFit {
                min: plan.min,
                max: plan.max,
                size: plan.size,
                lo,
                hi,
            });
        }
    }
    Ok(plan)
}

impl SignalPlan {
    fn bits(&self) -> u64 {
        ((1u64 << self.size) - 1) << self.start_bit
    }

    fn overlaps(&self, other: &SignalPlan) -> bool {
        self.bits() & other.bits() != 0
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dbc_that_does_not_parse_names_the_line_and_keeps_the_parser_s_error() {
        let text = crate::can::protocol::WMR_DBC.replacen(
            "BO_ 256 WMR_TorqueCmd: 6 Gateway",
            "BO_ 256 WMR_TorqueCmd 6 Gateway",
            1,
        );
        let e = Plan::from_dbc(&text).unwrap_err();
        let line = 1 + crate::can::protocol::WMR_DBC
            .lines()
            .position(|l| l.starts_with("BO_ 256"))
            .unwrap();
        assert!(e.to_string().contains(&format!("--> {line}:1")), "{e}");
        assert!(std::error::Error::source(&e).is_some());
    }

    #[test]
    fn a_signal_that_does_not_fit_is_named_with_its_problem() {
        let text = crate::can::protocol::WMR_DBC.replacen(
            "SG_ Torque_R : 16|16@1-",
            "SG_ Torque_R : 16|16@0-",
            1,
        );
        let e = Plan::from_dbc(&text).unwrap_err();
        assert!(
            matches!(&e, PlanError::Signal { signal, problem: SignalProblem::BigEndian, .. }
                if signal == "Torque_R"),
            "{e}"
        );
    }
}
