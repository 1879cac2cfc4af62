//! PDO mapping (CiA 301 §7.4.6): up to eight objects per PDO, each given as
//! `index << 16 | sub << 8 | bit length`, packed little-endian in mapping order. This profile
//! maps whole objects of 8, 16 or 32 bits.

/// One mapped object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mapped {
    pub index: u16,
    pub sub: u8,
    pub bits: u8,
}

impl Mapped {
    pub const fn new(index: u16, sub: u8, bits: u8) -> Mapped {
        Mapped { index, sub, bits }
    }

    /// The mapping parameter's value for this object.
    pub fn word(self) -> u32 {
        (u32::from(self.index) << 16) | (u32::from(self.sub) << 8) | u32::from(self.bits)
    }

    pub fn of_word(w: u32) -> Mapped {
        Mapped {
            index: (w >> 16) as u16,
            sub: (w >> 8) as u8,
            bits: w as u8,
        }
    }
}

/// A PDO's mapping: up to eight objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Mapping {
    entries: [Option<Mapped>; 8],
    n: usize,
}

impl Mapping {
    pub(crate) fn of(objects: &[Mapped]) -> Mapping {
        let mut m = Mapping::default();
        for &o in objects.iter().take(8) {
            m.entries[m.n] = Some(o);
            m.n += 1;
        }
        m
    }

    pub(crate) fn objects(&self) -> impl Iterator<Item = Mapped> + '_ {
        self.entries.iter().take(self.n).flatten().copied()
    }

    /// Total length \[bytes\]; `None` beyond 8 bytes or for an object not a whole byte count.
    pub(crate) fn bytes(&self) -> Option<usize> {
        let mut bits = 0usize;
        for o in self.objects() {
            if o.bits == 0 || o.bits % 8 != 0 || o.bits > 32 {
                return None;
            }
            bits += usize::from(o.bits);
        }
        (bits <= 64).then_some(bits / 8)
    }

    /// Packs each object's raw value (its low `bits`) in order.
    pub(crate) fn pack(&self, value_of: impl Fn(Mapped) -> u32) -> Option<([u8; 8], usize)> {
        let len = self.bytes()?;
        let mut out = [0u8; 8];
        let mut at = 0usize;
        for o in self.objects() {
            let n = usize::from(o.bits / 8);
            let v = value_of(o).to_le_bytes();
            out.get_mut(at..at + n)?.copy_from_slice(v.get(..n)?);
            at += n;
        }
        Some((out, len))
    }

    /// The raw value of each object in `data` (sign not extended), in order; `None` when the
    /// length does not match the mapping.
    pub(crate) fn unpack<'a>(
        &'a self,
        data: &'a [u8],
    ) -> Option<impl Iterator<Item = (Mapped, u32)> + 'a> {
        if data.len() != self.bytes()? {
            return None;
        }
        let mut at = 0usize;
        Some(self.objects().map(move |o| {
            let n = usize::from(o.bits / 8);
            let mut b = [0u8; 4];
            if let (Some(dst), Some(src)) = (b.get_mut(..n), data.get(at..at + n)) {
                dst.copy_from_slice(src);
            }
            at += n;
            (o, u32::from_le_bytes(b))
        }))
    }
}

/// A raw value of `bits` read as signed.
pub(crate) fn signed(raw: u32, bits: u8) -> i64 {
    match bits {
        8 => i64::from(raw as u8 as i8),
        16 => i64::from(raw as u16 as i16),
        _ => i64::from(raw as i32),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_and_unpack_in_mapping_order() {
        let m = Mapping::of(&[Mapped::new(0x6041, 0, 16), Mapped::new(0x6064, 0, 32)]);
        assert_eq!(m.bytes(), Some(6));
        assert_eq!(Mapped::new(0x6064, 0, 32).word(), 0x6064_0020);
        let (data, len) = m
            .pack(|o| {
                if o.index == 0x6041 {
                    0x0237
                } else {
                    (-5i32) as u32
                }
            })
            .unwrap();
        assert_eq!(&data[..len], &[0x37, 0x02, 0xFB, 0xFF, 0xFF, 0xFF]);
        let v: Vec<_> = m.unpack(&data[..len]).unwrap().collect();
        assert_eq!(signed(v[1].1, 32), -5);
        assert!(m.unpack(&data[..5]).is_none());
        assert_eq!(Mapping::of(&[Mapped::new(1, 0, 12)]).bytes(), None);
    }
}
