//! The frames a node sends for one event, in order: what the gateway, the drive profiles and the
//! robot node all fill (a fixed buffer, no allocation).

use super::Frame;

/// Up to sixteen frames to send, in order (no allocation; a tick of the busiest profile makes
/// fewer).
#[derive(Debug, Clone, Copy, Default)]
pub struct TxFrames {
    frames: [Frame; 16],
    n: usize,
}

impl TxFrames {
    /// Empties the list.
    pub fn clear(&mut self) {
        self.n = 0;
    }

    /// Adds `f` (beyond 16 frames it is dropped).
    pub fn push(&mut self, f: Frame) {
        if let Some(slot) = self.frames.get_mut(self.n) {
            *slot = f;
            self.n += 1;
        }
    }

    /// The frames, in order.
    pub fn as_slice(&self) -> &[Frame] {
        self.frames.get(..self.n).unwrap_or(&[])
    }
}
