//! A plain classic CAN frame, as the codecs, the state machines and the logs see it. The id
//! keeps its kind (11-bit standard or 29-bit extended) end to end: 0x110 standard and 0x110
//! extended are different frames and never alias.

use std::fmt;

/// A CAN identifier with its kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CanId {
    /// 11-bit identifier (0..=0x7FF).
    Standard(u16),
    /// 29-bit identifier (0..=0x1FFF_FFFF).
    Extended(u32),
}

impl CanId {
    /// The largest 11-bit id.
    pub const MAX_STANDARD: u16 = 0x7FF;
    /// The largest 29-bit id.
    pub const MAX_EXTENDED: u32 = 0x1FFF_FFFF;

    /// An 11-bit id; `None` above 0x7FF.
    pub fn standard(id: u16) -> Option<CanId> {
        (id <= Self::MAX_STANDARD).then_some(CanId::Standard(id))
    }

    /// A 29-bit id; `None` above 0x1FFF_FFFF.
    pub fn extended(id: u32) -> Option<CanId> {
        (id <= Self::MAX_EXTENDED).then_some(CanId::Extended(id))
    }

    /// The id's numeric value, without its kind.
    pub fn raw(self) -> u32 {
        match self {
            CanId::Standard(id) => u32::from(id),
            CanId::Extended(id) => id,
        }
    }

    /// Whether it is a 29-bit id.
    pub fn is_extended(self) -> bool {
        matches!(self, CanId::Extended(_))
    }
}

impl Default for CanId {
    fn default() -> Self {
        CanId::Standard(0)
    }
}

impl fmt::Display for CanId {
    /// candump's notation: three hex digits for a standard id, eight for an extended one.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CanId::Standard(id) => write!(f, "{id:03X}"),
            CanId::Extended(id) => write!(f, "{id:08X}"),
        }
    }
}

/// A data frame with up to 8 bytes; `len` (the DLC) never exceeds 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Frame {
    /// The frame's id.
    pub id: CanId,
    len: u8,
    data: [u8; 8],
}

impl Frame {
    /// A frame with the first (at most 8) of `bytes`.
    pub fn new(id: CanId, bytes: &[u8]) -> Frame {
        let mut data = [0; 8];
        let len = bytes.len().min(8);
        data[..len].copy_from_slice(&bytes[..len]);
        Frame {
            id,
            len: len as u8,
            data,
        }
    }

    /// A frame on a standard id (the protocol's ids are checked at load, so a value above
    /// 0x7FF is masked rather than panicking).
    pub fn std(id: u16, bytes: &[u8]) -> Frame {
        Frame::new(CanId::Standard(id & CanId::MAX_STANDARD), bytes)
    }

    /// The data length (the DLC) \[bytes\].
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// No data.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The data.
    pub fn bytes(&self) -> &[u8] {
        self.data.get(..self.len()).unwrap_or(&self.data)
    }

    /// The payload for in-place edits (length unchanged).
    pub fn bytes_mut(&mut self) -> &mut [u8] {
        let n = self.len();
        self.data.get_mut(..n).unwrap_or(&mut [])
    }

    /// Shortens (or, up to 8, lengthens with zeros) the payload.
    pub fn set_len(&mut self, len: usize) {
        let len = len.min(8);
        for b in self.data.iter_mut().skip(len) {
            *b = 0;
        }
        self.len = len as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_never_alias() {
        assert_ne!(CanId::Standard(0x110), CanId::Extended(0x110));
        assert_eq!(CanId::standard(0x800), None);
        assert_eq!(CanId::extended(0x2000_0000), None);
        assert_eq!(CanId::Extended(0x110).to_string(), "00000110");
        assert_eq!(CanId::Standard(0x110).to_string(), "110");
    }

    #[test]
    fn length_is_at_most_eight() {
        let mut f = Frame::std(1, &[1; 12]);
        assert_eq!(f.len(), 8);
        f.set_len(3);
        assert_eq!(f.bytes(), &[1, 1, 1]);
        f.set_len(5);
        assert_eq!(f.bytes(), &[1, 1, 1, 0, 0]);
    }
}
