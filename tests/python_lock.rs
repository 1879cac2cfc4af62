//! `python/` (the Python package's crate) has its own Cargo.lock, and scripts/test-python
//! builds it `--locked`: every package of the main lock must be in it at the same version, or
//! that build fails in CI. After changing the main dependencies, run
//! `cargo metadata --format-version 1 >/dev/null` in python/ and commit its lock.

use std::collections::BTreeSet;
use std::path::Path;

fn versions(path: &str) -> BTreeSet<(String, String)> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    let lock: toml::Table = toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    lock["package"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["name"].as_str().unwrap().into(),
                p["version"].as_str().unwrap().into(),
            )
        })
        .collect()
}

#[test]
fn the_python_lock_has_the_main_locks_versions() {
    let main = versions("Cargo.lock");
    let python = versions("python/Cargo.lock");
    let missing: Vec<_> = main.difference(&python).collect();
    assert!(
        missing.is_empty(),
        "python/Cargo.lock lacks {missing:?}: update it (see this test's doc)"
    );
}
