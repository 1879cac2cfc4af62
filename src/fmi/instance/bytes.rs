//! The serialized FMU state's byte format: little-endian, with a header naming the format
//! version and the model, so a state restores in another process (no pointer is ever
//! written) and a state of the other model or a truncated one is refused.
//!
//! ```text
//! "WMRFMUST" | u32 version | u32 model | u32 mode | f64 start time | f64 stop time (inf: none)
//! | str scenario TOML | str scenario path | f64s config | f64s inputs | u32 input-set bits
//! | u32 has-core | f64s core state | u32 CRC-32 of all the bytes before it
//!                                          (str = u64 length + UTF-8, f64s = u64 count + f64)
//! ```

use crate::fmi::error::StateFormatError;

pub(crate) const MAGIC: &[u8; 8] = b"WMRFMUST";
/// 2: the stop time after the start time. 3: the robot's state ends with its dynamics regime
/// (model exchange), modes 4 and 5 (Event, Continuous-Time). 4: sensing — the controller's
/// `inputs` parameter, its held outputs with the estimate's, its frame assembler and its
/// core controller (law, estimator, held torque); the robot's sensor models and their latest
/// readings. 5: a CRC-32 (IEEE, as zip's) at the end: a damaged state is refused before
/// anything of it is read.
pub(crate) const VERSION: u32 = 5;

#[derive(Default)]
pub(crate) struct Writer {
    pub bytes: Vec<u8>,
}

impl Writer {
    pub(crate) fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn f64(&mut self, v: f64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.bytes.extend_from_slice(s.as_bytes());
    }
    pub(crate) fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|x| self.f64(*x));
    }

    /// The bytes, with their checksum appended.
    pub(crate) fn finish(mut self) -> Vec<u8> {
        let crc = crc32fast::hash(&self.bytes);
        self.u32(crc);
        self.bytes
    }
}

/// The bytes of a state before its checksum, if the checksum holds.
pub(crate) fn checked(data: &[u8]) -> Result<&[u8], StateFormatError> {
    let split = data
        .len()
        .checked_sub(4)
        .ok_or(StateFormatError::Truncated)?;
    let (body, crc) = data.split_at(split);
    let stored = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    let computed = crc32fast::hash(body);
    if stored != computed {
        return Err(StateFormatError::Checksum { stored, computed });
    }
    Ok(body)
}

pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Reader { bytes }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], StateFormatError> {
        if self.bytes.len() < n {
            return Err(StateFormatError::Truncated);
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }
    pub(crate) fn magic(&mut self) -> Result<(), StateFormatError> {
        if self.take(8)? == MAGIC {
            Ok(())
        } else {
            Err(StateFormatError::BadMagic)
        }
    }
    pub(crate) fn u32(&mut self) -> Result<u32, StateFormatError> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub(crate) fn u64(&mut self) -> Result<u64, StateFormatError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    pub(crate) fn f64(&mut self) -> Result<f64, StateFormatError> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn len(&mut self, unit: usize) -> Result<usize, StateFormatError> {
        let n = self.u64()?;
        match usize::try_from(n) {
            Ok(n) if n.saturating_mul(unit) <= self.bytes.len() => Ok(n),
            _ => Err(StateFormatError::Truncated),
        }
    }
    pub(crate) fn str(&mut self) -> Result<String, StateFormatError> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| StateFormatError::Utf8)
    }
    pub(crate) fn f64s(&mut self) -> Result<Vec<f64>, StateFormatError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub(crate) fn end(&self) -> Result<(), StateFormatError> {
        if self.bytes.is_empty() {
            Ok(())
        } else {
            Err(StateFormatError::Stray(self.bytes.len()))
        }
    }
}
