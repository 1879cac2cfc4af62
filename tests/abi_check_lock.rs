//! `fmu/abi-check/` (the bindgen check of the FMU's C ABI) is a workspace of its own, with its
//! own Cargo.lock (its graph adds bindgen and libclang's bindings, which the main build never
//! needs), and scripts/test-fmu builds it `--locked`: every package of the main lock it has must
//! be there at the main lock's version, with the same dependencies, or that build fails in CI.
//! After changing the main dependencies, run `cargo metadata --format-version 1 >/dev/null` in
//! fmu/abi-check/ and commit its lock. It builds the core with the FMU face alone (as fmu/
//! does), so its lock lacks what only the CAN face and the Python extension use. (The Python
//! extension, python/, is a member of the root workspace: it has no lock of its own.)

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

/// The names of the packages `root` links in `lock`, itself included (a dependency named
/// without its version stands for every version of that name the lock has).
fn closure(lock: &BTreeMap<(String, String), BTreeSet<String>>, root: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::from([root.to_string()]);
    let mut todo = vec![root.to_string()];
    while let Some(name) = todo.pop() {
        for ((n, _), deps) in lock {
            if *n == name {
                for d in deps {
                    if seen.insert(d.clone()) {
                        todo.push(d.clone());
                    }
                }
            }
        }
    }
    seen
}

/// Every package the core (`wmr`) links in `lock` that the main lock has too (by name) is
/// there at one of the main lock's versions at least (the core is built from the same
/// dependencies as in the main build; what only `lock`'s own build tools use, bindgen's tree,
/// may be at another version), and each shared (name, version) has the main lock's
/// dependencies of it that `lock` has (another crate may enable more features of it); the
/// core links at least `at_least` of the shared packages.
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
    let core = closure(&other, "wmr");
    let shared: BTreeSet<&String> = main
        .keys()
        .map(|(n, _)| n)
        .filter(|n| names.contains(n) && core.contains(*n))
        .collect();
    assert!(
        shared.len() >= at_least,
        "{lock}: the core links {} packages of the main lock",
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
fn the_abi_check_lock_has_the_main_locks_versions() {
    check("fmu/abi-check/Cargo.lock", 90);
}
