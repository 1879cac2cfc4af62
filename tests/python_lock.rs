//! `python/` (the Python package's crate) and `fmu/abi-check/` have their own Cargo.lock, and
//! scripts/test-python and scripts/test-fmu build them `--locked`: every package of the main
//! lock must be in them at the same version, with the same dependencies, or that build fails
//! in CI. After changing the main dependencies, run `cargo metadata --format-version 1
//! >/dev/null` in python/ and in fmu/abi-check/ and commit their locks. A crate may build the
//! core with other features (without the CAN face), so its lock may lack what only a face uses:
//! a package of the main lock it has must be there at the main lock's version.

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

/// Every package `lock` shares with the main lock (by name) is there at one of the main
/// lock's versions at least (a build tool of its own may add another), and each shared
/// (name, version) has the main lock's dependencies of it that `lock` has (another crate may
/// enable more features of it); `lock` shares at least `at_least` packages with it.
fn check(lock: &str, at_least: usize) {
    let main = packages("Cargo.lock");
    let other = packages(lock);
    let versions = |l: &BTreeMap<(String, String), BTreeSet<String>>, name: &str| {
        l.keys()
            .filter(|(n, _)| n == name)
            .map(|(_, v)| v.clone())
            .collect::<BTreeSet<_>>()
    };
    let names: BTreeSet<&String> = other.keys().map(|(n, _)| n).collect();
    let shared: BTreeSet<&String> = main
        .keys()
        .map(|(n, _)| n)
        .filter(|n| names.contains(n))
        .collect();
    assert!(
        shared.len() >= at_least,
        "{lock}: {} shared packages",
        shared.len()
    );
    let drifted: Vec<_> = shared
        .iter()
        .filter(|n| versions(&main, n).is_disjoint(&versions(&other, n)))
        .collect();
    let missing: Vec<_> = main
        .iter()
        .filter(|(id, deps)| {
            other.get(*id).is_some_and(|d| {
                !deps
                    .iter()
                    .filter(|x| names.contains(x))
                    .all(|x| d.contains(x))
            })
        })
        .map(|(id, _)| id)
        .collect();
    assert!(
        drifted.is_empty() && missing.is_empty(),
        "{lock}: {drifted:?} at none of the main lock's versions, {missing:?} without \
         dependencies the main lock gives them: update it (see this test's doc)"
    );
}

#[test]
fn the_python_lock_has_the_main_locks_versions() {
    // The core's dependencies (nalgebra, serde, mcap, …) without the CAN face's.
    check("python/Cargo.lock", 60);
}

#[test]
fn the_abi_check_lock_has_the_main_locks_versions() {
    check("fmu/abi-check/Cargo.lock", 90);
}
