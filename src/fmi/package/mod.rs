//! Packaging: the four `.fmu` files (two models × FMI 2.0 / 3.0) from the one library.

mod glibc;
mod icon;
mod png;
mod ssp;
mod zip;

pub use ssp::SSP_NAME;

pub use glibc::required_glibc;
pub use zip::zip;

use std::path::{Path, PathBuf};

use super::error::FmuError;
use super::identity::FmiVersion;
use super::instance::{Controller, Model, Robot};
use super::scenario;
use super::xml::{Generated, documentation, model_description, terminals_and_icons};
use crate::config::Scenario;

/// documentation/licenses/LICENSE.txt: the crate's license terms.
const LICENSE_TEXT: &str = include_str!("../../../fmu/LICENSE.txt");

/// The platform folder of each FMI version for this binary (x86-64 Linux).
pub fn binary_folder(version: FmiVersion) -> &'static str {
    match version {
        FmiVersion::Fmi2 => "binaries/linux64",
        FmiVersion::Fmi3 => "binaries/x86_64-linux",
    }
}

/// The file name of one FMU: `WmrController-fmi2.fmu`, …
pub fn fmu_name(model: &str, version: FmiVersion) -> String {
    let v = match version {
        FmiVersion::Fmi2 => "fmi2",
        FmiVersion::Fmi3 => "fmi3",
    };
    format!("{model}-{v}.fmu")
}

/// A baked scenario's text and its target file (name in resources, contents), if it has one.
type Baked = (String, Option<(String, Vec<u8>)>);

/// One `.fmu`: modelDescription.xml, the binary, documentation (with the license), the icon
/// (FMI 2.0 `model.png`; FMI 3.0 `terminalsAndIcons/icon.png` with terminalsAndIcons.xml).
fn one<M: Model>(
    version: FmiVersion,
    library: &[u8],
    generated: &Generated,
    baked: Option<&Baked>,
) -> Vec<u8> {
    let name = M::KIND.name();
    let mut files = vec![
        (
            "modelDescription.xml".to_string(),
            model_description::<M>(version, generated).into_bytes(),
        ),
        (
            format!("{}/{name}.so", binary_folder(version)),
            library.to_vec(),
        ),
        (
            "documentation/index.html".into(),
            documentation::<M>(version, generated).into_bytes(),
        ),
        (
            "documentation/licenses/LICENSE.txt".into(),
            LICENSE_TEXT.as_bytes().to_vec(),
        ),
    ];
    for (name, text) in scenario::SHIPPED.iter().chain(scenario::SHIPPED_PATHS) {
        files.push((format!("resources/{name}"), text.as_bytes().to_vec()));
    }
    if let Some((text, target)) = baked {
        files.push((
            format!("resources/{}", scenario::BAKED),
            text.as_bytes().to_vec(),
        ));
        if let Some((name, bytes)) = target {
            files.push((format!("resources/{name}"), bytes.clone()));
        }
    }
    match version {
        FmiVersion::Fmi2 => files.push(("model.png".into(), icon::icon_png())),
        FmiVersion::Fmi3 => {
            files.push(("terminalsAndIcons/icon.png".into(), icon::icon_png()));
            files.push((
                "terminalsAndIcons/terminalsAndIcons.xml".into(),
                terminals_and_icons::<M>().into_bytes(),
            ));
        }
    }
    zip(&files)
}

/// Writes the four FMUs into `out`, the shared library `library` inside each, every shipped
/// scenario in their resources and, if `bake` names a scenario file, that scenario as their
/// default (its values the start values, the file flattened into `resources/default.toml`);
/// returns their paths.
pub fn write_fmus(
    library: &Path,
    out: &Path,
    bake: Option<&Path>,
) -> Result<Vec<PathBuf>, FmuError> {
    let io = |what, path: &Path| {
        let path = path.to_path_buf();
        move |source| FmuError::Io { what, path, source }
    };
    let mut generated = Generated::from_env()?;
    generated.baked = bake.map(Scenario::load).transpose()?;
    let baked = generated.baked.as_ref().map(scenario::bake).transpose()?;
    let baked = baked.as_ref();
    let lib = std::fs::read(library).map_err(io("read the FMU binary", library))?;
    std::fs::create_dir_all(out).map_err(io("create", out))?;
    let mut written = Vec::new();
    let mut fmi2 = Vec::new();
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        for (name, bytes) in [
            (
                Controller::KIND.name(),
                one::<Controller>(version, &lib, &generated, baked),
            ),
            (
                Robot::KIND.name(),
                one::<Robot>(version, &lib, &generated, baked),
            ),
        ] {
            let path = out.join(fmu_name(name, version));
            std::fs::write(&path, &bytes).map_err(io("write", &path))?;
            written.push(path);
            if version == FmiVersion::Fmi2 {
                fmi2.push(bytes);
            }
        }
    }
    // The closed loop as SSP 1.0, around the FMI 2.0 FMUs (what libcosim imports).
    let path = out.join(SSP_NAME);
    std::fs::write(&path, ssp::ssp(&fmi2[0], &fmi2[1], &generated)).map_err(io("write", &path))?;
    written.push(path);
    Ok(written)
}

/// The FMU binary's file name as cargo writes it (fmu/Cargo.toml's library name).
const LIBRARY: &str = "libwmr_fmu.so";

/// The FMU binary, `libwmr_fmu.so` (the crate `fmu/`), where `cargo build -p wmr-fmu` puts it:
/// next to the running `wmr` binary.
pub fn default_library() -> Result<PathBuf, FmuError> {
    let exe = std::env::current_exe().map_err(|e| FmuError::NoLibrary(e.to_string()))?;
    let dir = exe
        .parent()
        .ok_or_else(|| FmuError::NoLibrary("the wmr binary has no folder".into()))?;
    // `target/release/wmr` → `target/release/libwmr_fmu.so`; a test binary lives in `deps/`.
    for candidate in [dir.join(LIBRARY), dir.join("..").join(LIBRARY)] {
        if candidate.exists() {
            return Ok(candidate);
        }
    }
    Err(FmuError::NoLibrary(format!(
        "no {LIBRARY} next to `{}`: build it (cargo build --release -p wmr-fmu) or pass --library",
        exe.display()
    )))
}
