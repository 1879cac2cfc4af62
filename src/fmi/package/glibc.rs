//! Which glibc a shared library needs: the highest `GLIBC_2.x` symbol version it references
//! (the dynamic linker refuses to load it on an older one). Read from the version names in
//! the file's dynamic string table, which is all a plain scan of its bytes needs to find.

/// The highest `GLIBC_<major>.<minor>` version named in `elf`, if any.
pub fn required_glibc(elf: &[u8]) -> Option<(u32, u32)> {
    const TAG: &[u8] = b"GLIBC_";
    let mut best = None;
    let mut rest = elf;
    while let Some(at) = rest.windows(TAG.len()).position(|w| w == TAG) {
        let tail = &rest[at + TAG.len()..];
        if let Some(v) = version(tail) {
            best = best.max(Some(v));
        }
        rest = tail;
    }
    best
}

/// `<major>.<minor>` (optionally `.<patch>`, ignored) up to the string's NUL.
fn version(s: &[u8]) -> Option<(u32, u32)> {
    let end = s.iter().position(|&b| b == 0)?;
    let text = std::str::from_utf8(&s[..end]).ok()?;
    let mut parts = text.split('.');
    let major = parts.next()?.parse().ok()?;
    let minor = parts.next()?.parse().ok()?;
    Some((major, minor))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_highest_version_named_wins() {
        let elf = b"\x7fELF..GLIBC_2.2.5\0libc.so.6\0GLIBC_2.34\0GLIBC_2.17\0GLIBC_PRIVATE\0";
        assert_eq!(required_glibc(elf), Some((2, 34)));
        assert_eq!(required_glibc(b"no versions here"), None);
    }
}
