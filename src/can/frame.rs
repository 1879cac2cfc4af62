//! A plain classic CAN frame, as the codec, the state machines and the logs see it.

/// 11-bit data frame with up to 8 bytes; `len` is the DLC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Frame {
    pub id: u32,
    pub len: u8,
    pub data: [u8; 8],
}

impl Frame {
    pub fn new(id: u32, bytes: &[u8]) -> Frame {
        let mut data = [0; 8];
        let len = bytes.len().min(8);
        data[..len].copy_from_slice(&bytes[..len]);
        Frame {
            id,
            len: len as u8,
            data,
        }
    }

    pub fn bytes(&self) -> &[u8] {
        &self.data[..usize::from(self.len)]
    }
}
