//! FNV-1a (64-bit) from the `fnv` crate: a hash of names and texts that is the same on every
//! Rust version and run (std's `DefaultHasher` promises neither), for what must be
//! reproducible from a seed or a text: the campaign's configuration fingerprint and its
//! per-parameter draws, each sensor's noise stream, the FMUs' instantiation tokens.

use std::hash::Hasher;

/// FNV-1a's offset basis: the state before the first byte.
pub(crate) const FNV_OFFSET: u64 = 0xCBF2_9CE4_8422_2325;

/// FNV-1a of `bytes` continued from `state` ([`FNV_OFFSET`] for the plain hash). The bytes go
/// to `Hasher::write` as they are (`Hash::hash` of a `str` would append a terminator byte).
pub(crate) fn fnv1a_from(state: u64, bytes: &[u8]) -> u64 {
    let mut h = fnv::FnvHasher::with_key(state);
    h.write(bytes);
    h.finish()
}

/// FNV-1a of `text`'s UTF-8 bytes.
pub(crate) fn fnv1a(text: &str) -> u64 {
    fnv1a_from(FNV_OFFSET, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_vectors() {
        // FNV-1a 64 of "", "a" and "foobar" (the FNV reference test vectors).
        assert_eq!(fnv1a(""), FNV_OFFSET);
        assert_eq!(fnv1a("a"), 0xAF63_DC4C_8601_EC8C);
        assert_eq!(fnv1a("foobar"), 0x8594_4171_F739_67E8);
        // Continuing from a state is hashing the concatenation.
        assert_eq!(fnv1a_from(fnv1a("foo"), b"bar"), fnv1a("foobar"));
    }
}
