//! `python/` (the Python package's crate) and `fmu/abi-check/` have their own Cargo.lock, and
//! scripts/test-python and scripts/test-fmu build them `--locked`: every package of the main
//! lock must be in them at the same version, with the same dependencies, or that build fails
//! in CI. After changing the main dependencies, run `cargo metadata --format-version 1
//! >/dev/null` in python/ and in fmu/abi-check/ and commit their locks.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Every package of a lock, (name, version), with its dependencies.
fn packages(path: &str) -> BTreeMap<(String, String), BTreeSet<String>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    let lock: toml::Table = toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    lock["package"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let deps = p.get("dependencies").and_then(|d| d.as_array());
            let deps = deps.map_or(BTreeSet::new(), |d| {
                // "name" or "name version" (when the lock holds two versions of it).
                let name =
                    |d: &toml::Value| d.as_str().unwrap().split(' ').next().unwrap().to_string();
                d.iter().map(name).collect()
            });
            let name = p["name"].as_str().unwrap().to_string();
            ((name, p["version"].as_str().unwrap().to_string()), deps)
        })
        .collect()
}

/// Every package of the main lock is in `lock` at its version, with at least its
/// dependencies (another crate may enable more features of it).
fn check(lock: &str) {
    let main = packages("Cargo.lock");
    let other = packages(lock);
    let missing: Vec<_> = main
        .iter()
        .filter(|(id, deps)| other.get(*id).is_none_or(|d| !deps.is_subset(d)))
        .map(|(id, _)| id)
        .collect();
    assert!(
        missing.is_empty(),
        "{lock} lacks {missing:?} (or other dependencies of them): update it (see this \
         test's doc)"
    );
}

#[test]
fn the_python_lock_has_the_main_locks_versions() {
    check("python/Cargo.lock");
}

#[test]
fn the_abi_check_lock_has_the_main_locks_versions() {
    check("fmu/abi-check/Cargo.lock");
}
