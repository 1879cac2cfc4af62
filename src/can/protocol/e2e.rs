//! AUTOSAR E2E profile 2: CRC-8H2F (poly 0x2F, init 0xFF, xor-out 0xFF; check value 0xDF)
//! over bytes 1..n of the payload followed by the DataID, and a 4-bit alive counter that
//! must step by exactly one per frame. cantools' `autosar.check_profile2_crc(payload, id)`
//! checks the same CRC.

use crc::{CRC_8_AUTOSAR, Crc};

/// CRC-8H2F as the crc crate's catalogue names it (`CRC_8_AUTOSAR`); its 256-byte table is
/// built at compile time, so a checksum allocates nothing. docs/hand-written.md has the
/// measurement that replaced the table this file used to build (same values, same speed).
static CRC8_H2F: Crc<u8> = Crc::<u8>::new(&CRC_8_AUTOSAR);

/// CRC-8H2F (`CRC_8_AUTOSAR`) of `bytes`.
pub fn crc8_h2f(bytes: &[u8]) -> u8 {
    CRC8_H2F.checksum(bytes)
}

/// Profile 2's CRC of a payload (byte 0, the CRC itself, excluded) with its DataID.
pub fn e2e_crc(data_id: u8, payload: &[u8]) -> u8 {
    let mut digest = CRC8_H2F.digest();
    digest.update(payload.get(1..).unwrap_or(&[]));
    digest.update(&[data_id]);
    digest.finalize()
}

/// What an alive counter says about a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CounterCheck {
    /// The first frame seen (or the first after a resync): accepted.
    First,
    /// Exactly one step on: accepted.
    Next,
    /// The same counter again: a repeated frame, rejected.
    Repeated,
    /// More than one step on (frames were lost): rejected; the counter resyncs on it.
    Skipped(u8),
}

impl CounterCheck {
    /// Whether the frame is taken (first or one step on).
    pub fn accepted(self) -> bool {
        matches!(self, CounterCheck::First | CounterCheck::Next)
    }
}

/// The receiver's side of an alive counter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CounterState {
    last: Option<u8>,
}

impl CounterState {
    /// Checks `counter` (its low nibble) against the last one and remembers it.
    pub fn check(&mut self, counter: u8) -> CounterCheck {
        let counter = counter & 0x0F;
        let result = match self.last {
            None => CounterCheck::First,
            Some(last) => match counter.wrapping_sub(last) & 0x0F {
                1 => CounterCheck::Next,
                0 => CounterCheck::Repeated,
                d => CounterCheck::Skipped(d),
            },
        };
        self.last = Some(counter);
        result
    }

    /// The last counter checked (whatever the verdict), if any since the last resync.
    pub fn last(&self) -> Option<u8> {
        self.last
    }

    /// Forget the last counter: the next frame is accepted as the first.
    pub fn resync(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc8_h2f_check_value() {
        assert_eq!(crc8_h2f(b"123456789"), 0xDF);
    }

    #[test]
    fn counter_accepts_steps_of_one_only() {
        let mut c = CounterState::default();
        assert_eq!(c.check(14), CounterCheck::First);
        assert_eq!(c.check(15), CounterCheck::Next);
        assert_eq!(c.check(0), CounterCheck::Next);
        assert_eq!(c.check(0), CounterCheck::Repeated);
        assert_eq!(c.check(3), CounterCheck::Skipped(3));
        assert_eq!(c.check(4), CounterCheck::Next);
    }
}
