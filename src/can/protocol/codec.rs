//! Packing and unpacking a message's signals by its plan, with cantools' arithmetic: decoding is
//! `raw · factor + offset`, encoding is `round_half_even((value − offset) / factor)` (Python's
//! `round`), so both languages give the same bytes and the same numbers.

use super::e2e::e2e_crc;
use super::plan::MessagePlan;
use crate::can::Frame;

/// At most this many signals per message (a fixed array, so decoding allocates nothing).
pub const MAX_SIGNALS: usize = 12;

/// A message's physical values, in the DBC's signal order.
pub type Values = [f64; MAX_SIGNALS];

/// Why a payload was refused or a value could not be packed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CodecError {
    #[error("length {got}, the DBC says {expected}")]
    Length { expected: u8, got: u8 },
    #[error("signal {signal}: value {value} does not fit its raw range")]
    Overflow { signal: usize, value: f64 },
    #[error("E2E CRC mismatch")]
    Crc,
}

impl MessagePlan {
    /// Decodes `data` into `out` (physical values); checks the length only.
    pub fn decode(&self, data: &[u8], out: &mut Values) -> Result<(), CodecError> {
        self.check_length(data)?;
        let mut word = [0u8; 8];
        word[..data.len()].copy_from_slice(data);
        let word = u64::from_le_bytes(word);
        for (i, s) in self.signals.iter().enumerate() {
            let mask = (1u64 << s.size) - 1;
            let raw = (word >> s.start_bit) & mask;
            let raw = if s.signed && raw >> (s.size - 1) != 0 {
                (raw | !mask) as i64
            } else {
                raw as i64
            };
            out[i] = s.to_physical(raw as f64);
        }
        Ok(())
    }

    /// The first signal whose value lies outside its DBC range [min, max] (ignored when min = max).
    pub fn out_of_range(&self, values: &Values) -> Option<usize> {
        self.signals
            .iter()
            .enumerate()
            .find(|(i, s)| s.min < s.max && !(values[*i] >= s.min && values[*i] <= s.max))
            .map(|(i, _)| i)
    }

    /// Encodes `values` into a frame; with E2E, sets the counter to `counter` and seals the CRC
    /// (the CRC and counter entries of `values` are then ignored).
    pub fn encode(&self, values: &Values, counter: u8) -> Result<Frame, CodecError> {
        let mut word = 0u64;
        for (i, s) in self.signals.iter().enumerate() {
            let value = match self.e2e {
                Some(e) if i == e.counter_signal => f64::from(counter & 0x0F),
                Some(e) if i == e.crc_signal => 0.0,
                _ => values[i],
            };
            let raw = s.to_raw(value);
            if !(raw >= s.raw_min && raw <= s.raw_max) {
                return Err(CodecError::Overflow { signal: i, value });
            }
            let mask = (1u64 << s.size) - 1;
            word |= ((raw as i64 as u64) & mask) << s.start_bit;
        }
        let bytes = word.to_le_bytes();
        let mut frame = Frame::new(self.id, &bytes[..usize::from(self.len)]);
        if let Some(e) = self.e2e {
            frame.data[0] = e2e_crc(e.data_id, frame.bytes());
        }
        Ok(frame)
    }

    /// Clamps each value into what its signal can carry (a sensor saturating at the end of its
    /// range); the receiver then sees a value outside the DBC range and rejects it.
    pub fn saturate(&self, values: &mut Values) {
        for (i, s) in self.signals.iter().enumerate() {
            let (a, b) = (s.to_physical(s.raw_min), s.to_physical(s.raw_max));
            values[i] = values[i].clamp(a.min(b), a.max(b));
        }
    }

    /// Decodes a protected payload after checking its length and CRC (a frame that fails
    /// either is not decoded); returns the alive counter.
    pub fn decode_checked(&self, data: &[u8], out: &mut Values) -> Result<u8, CodecError> {
        self.check_length(data)?;
        let counter = match self.e2e {
            Some(e) if e2e_crc(e.data_id, data) != data[0] => return Err(CodecError::Crc),
            Some(_) => data[1] & 0x0F,
            None => 0,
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
                got: data.len() as u8,
            })
        }
    }
}
