//! Packing and unpacking a message's signals by its plan, with cantools' arithmetic: decoding is
//! `raw · factor + offset`, encoding is `round_half_even((value − offset) / factor)` (Python's
//! `round`), so both languages give the same bytes and the same numbers. IEEE float32 signals
//! carry `(value − offset) / factor` as binary32, unrounded, as cantools does.
//!
//! Nothing here panics on any input: lengths are checked, signal positions were checked when
//! the plan was built, and a value that does not fit is an error, never a wrapped number.

use super::e2e::e2e_crc;
use super::plan::{MAX_SIGNALS, MessagePlan, RawKind, SignalPlan};
use crate::can::Frame;

/// A message's physical values, in the DBC's signal order.
pub type Values = [f64; MAX_SIGNALS];

/// Why a payload was refused or a value could not be packed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CodecError {
    /// A payload of another length than the DBC's.
    #[error("length {got}, the DBC says {expected}")]
    Length {
        /// The DBC's length \[bytes\].
        expected: u8,
        /// The payload's \[bytes\].
        got: u8,
    },
    /// A value outside its signal's raw range.
    #[error("signal {signal}: value {value} does not fit its raw range")]
    Overflow {
        /// The signal's index.
        signal: usize,
        /// The value.
        value: f64,
    },
    /// The E2E CRC does not match.
    #[error("E2E CRC mismatch")]
    Crc,
}

/// The low `size` bits set (shifts that would overflow give all or nothing, never a panic).
fn mask(size: u32) -> u64 {
    1u64.checked_shl(size).map_or(u64::MAX, |m| m - 1)
}

impl SignalPlan {
    fn unpack(&self, word: u64) -> f64 {
        let mask = mask(self.size);
        let bits = word.checked_shr(self.start_bit).unwrap_or(0) & mask;
        let raw = match self.kind {
            RawKind::Unsigned => bits as f64,
            RawKind::Signed if bits > mask >> 1 => (bits | !mask) as i64 as f64,
            RawKind::Signed => bits as f64,
            RawKind::Float32 => f64::from(f32::from_bits(bits as u32)),
        };
        self.to_physical(raw)
    }

    /// The bits of `value` in place, or `None` when it does not fit (NaN included).
    fn pack(&self, value: f64) -> Option<u64> {
        let raw = self.to_raw(value);
        if !(raw >= self.raw_min && raw <= self.raw_max) {
            return None;
        }
        let bits = match self.kind {
            RawKind::Float32 => u64::from((raw as f32).to_bits()),
            _ => raw as i64 as u64,
        };
        (bits & mask(self.size)).checked_shl(self.start_bit)
    }

    /// `value` moved into the signal's DBC range (when it has one) and its raw range; NaN
    /// stays NaN.
    fn saturate(&self, value: f64) -> f64 {
        let (lo, hi) = if self.has_range() {
            (self.min, self.max)
        } else {
            self.carried()
        };
        value.clamp(lo, hi)
    }
}

impl MessagePlan {
    /// Decodes `data` into `out` (physical values); checks the length only.
    pub fn decode(&self, data: &[u8], out: &mut Values) -> Result<(), CodecError> {
        self.check_length(data)?;
        let mut word = [0u8; 8];
        for (w, d) in word.iter_mut().zip(data) {
            *w = *d;
        }
        let word = u64::from_le_bytes(word);
        for (o, s) in out.iter_mut().zip(&self.signals) {
            *o = s.unpack(word);
        }
        Ok(())
    }

    /// The first signal whose value lies outside its DBC range [min, max] (ignored when min = max).
    pub fn out_of_range(&self, values: &Values) -> Option<usize> {
        self.signals
            .iter()
            .zip(values)
            .position(|(s, &v)| s.has_range() && !(v >= s.min && v <= s.max))
    }

    /// Encodes `values` into a frame; with E2E, sets the counter to `counter` and seals the CRC
    /// (the CRC and counter entries of `values` are then ignored).
    pub fn encode(&self, values: &Values, counter: u8) -> Result<Frame, CodecError> {
        let mut word = 0u64;
        for (i, (s, &v)) in self.signals.iter().zip(values).enumerate() {
            let value = match self.e2e {
                Some(e) if i == e.counter_signal => f64::from(counter & 0x0F),
                Some(e) if i == e.crc_signal => 0.0,
                _ => v,
            };
            word |= s
                .pack(value)
                .ok_or(CodecError::Overflow { signal: i, value })?;
        }
        let bytes = word.to_le_bytes();
        let mut frame = Frame::new(self.id, bytes.get(..usize::from(self.len)).unwrap_or(&[]));
        if let Some(e) = self.e2e {
            let crc = e2e_crc(e.data_id, frame.bytes());
            if let Some(b) = frame.bytes_mut().first_mut() {
                *b = crc;
            }
        }
        Ok(frame)
    }

    /// Encodes after moving each value into its signal's range: what a sender does with a count
    /// or a command that may exceed what the DBC declares. Fails only on NaN.
    pub fn encode_saturated(&self, values: &Values, counter: u8) -> Result<Frame, CodecError> {
        let mut v = *values;
        self.saturate_to_range(&mut v);
        self.encode(&v, counter)
    }

    /// Clamps each value into what its signal can carry (a sensor saturating at the end of its
    /// range); the receiver then sees a value outside the DBC range and rejects it.
    pub fn saturate(&self, values: &mut Values) {
        for (v, s) in values.iter_mut().zip(&self.signals) {
            let (lo, hi) = s.carried();
            *v = v.clamp(lo, hi);
        }
    }

    fn saturate_to_range(&self, values: &mut Values) {
        for (v, s) in values.iter_mut().zip(&self.signals) {
            *v = s.saturate(*v);
        }
    }

    /// Decodes a protected payload after checking its length and CRC (a frame that fails
    /// either is not decoded); returns the alive counter.
    pub fn decode_checked(&self, data: &[u8], out: &mut Values) -> Result<u8, CodecError> {
        self.check_length(data)?;
        let counter = match (self.e2e, data) {
            (Some(e), [crc, b1, ..]) if e2e_crc(e.data_id, data) == *crc => b1 & 0x0F,
            (Some(_), _) => return Err(CodecError::Crc),
            (None, _) => 0,
        };
        self.decode(data, out)?;
        Ok(counter)
    }

    fn check_length(&self, data: &[u8]) -> Result<(), CodecError> {
        if data.len() == usize::from(self.len) {
            Ok(())
        } else {
            Err(CodecError::Length {
                expected: self.len,
                got: data.len().min(255) as u8,
            })
        }
    }
}
