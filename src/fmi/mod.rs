//! The FMU face: FMI 2.0 and FMI 3.0 co-simulation of two models, `WmrController` (the laws)
//! and `WmrRobot` (the plant with slip), from the one library (`cdylib`).
//!
//! - `variables/`: one table per model, the single source of names, value references,
//!   units, causalities and start values;
//! - `xml/`: modelDescription.xml (2.0 and 3.0) and documentation/index.html from the tables;
//! - `instance/`: an instance's configuration, inputs, mode, logger and running core, and the
//!   serialized FMU state;
//! - `fmi2/`, `fmi3/`: the hand-declared C types and the `extern "C"` functions;
//! - `package/`: zipping the four `.fmu` files.
//!
//! Control logic stays in the core (`laws`, `model`); this is glue.

pub mod error;
pub mod fmi2;
pub mod fmi3;
pub mod guard;
pub mod identity;
pub mod instance;
pub mod package;
pub mod scenario;
pub mod shared;
pub mod variables;
pub mod xml;

#[cfg(test)]
mod tests {
    /// `fmu/abi-check` has its own Cargo.lock (its graph adds bindgen) and scripts/test-fmu
    /// builds it `--locked`: every package of the main lock must be in it at the same version,
    /// else that build fails in CI. After changing the main dependencies, run
    /// `cargo metadata --format-version 1 >/dev/null` in fmu/abi-check and commit its lock.
    #[test]
    fn the_abi_check_lock_has_the_main_locks_versions() {
        let read = |path: &str| -> toml::Table {
            let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
            toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
        };
        let versions = |lock: &toml::Table| -> std::collections::BTreeSet<(String, String)> {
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
        };
        let main = versions(&read("Cargo.lock"));
        let abi = versions(&read("fmu/abi-check/Cargo.lock"));
        let missing: Vec<_> = main.difference(&abi).collect();
        assert!(
            missing.is_empty(),
            "fmu/abi-check/Cargo.lock lacks {missing:?}: update it (see this test's doc)"
        );
    }
}
