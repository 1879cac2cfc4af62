//! Where an FMU's configuration starts from: a scenario file named by the `scenario`
//! parameter, or, when that is empty, the built-in circle (so an FMU works out of the box).

use std::path::Path;
use std::sync::OnceLock;

use super::error::FmuError;
use crate::config::Scenario;
use crate::model::Trajectory;

/// The core's built-in circle ([`Scenario::builtin_circle`]), parsed once per process.
pub fn builtin() -> &'static Scenario {
    static CIRCLE: OnceLock<Scenario> = OnceLock::new();
    CIRCLE.get_or_init(Scenario::builtin_circle)
}

/// The file name of a scenario baked into an FMU (`wmr fmu --scenario F`), in its resources
/// folder: the FMU's default configuration and its `scenario` start value.
pub const BAKED: &str = "default.toml";

/// The scenario files every FMU ships in `resources/` (a `base` names its sibling).
pub const SHIPPED: &[(&str, &str)] = &[
    ("circle.toml", include_str!("../../scenarios/circle.toml")),
    (
        "figure-eight.toml",
        include_str!("../../scenarios/figure-eight.toml"),
    ),
    (
        "figure-eight-sensing.toml",
        include_str!("../../scenarios/figure-eight-sensing.toml"),
    ),
    (
        "wet-patch.toml",
        include_str!("../../scenarios/wet-patch.toml"),
    ),
    ("payload.toml", include_str!("../../scenarios/payload.toml")),
    (
        "realistic-sensing.toml",
        include_str!("../../scenarios/realistic-sensing.toml"),
    ),
    (
        "saturated.toml",
        include_str!("../../scenarios/saturated.toml"),
    ),
    (
        "waypoints.toml",
        include_str!("../../scenarios/waypoints.toml"),
    ),
    (
        "waypoints-slow-drives.toml",
        include_str!("../../scenarios/waypoints-slow-drives.toml"),
    ),
];

/// The target files the shipped scenarios name, at the same place relative to them.
pub const SHIPPED_PATHS: &[(&str, &str)] = &[(
    "paths/aisle-loop.csv",
    include_str!("../../scenarios/paths/aisle-loop.csv"),
)];

/// Where a baked scenario's target file goes in the FMU's resources (its `path` rewritten to
/// it, relative to `default.toml`).
const BAKED_TARGET_DIR: &str = "baked-target";

/// A file baked into the FMU's resources: its name there and its bytes.
pub type BakedFile = (String, Vec<u8>);

/// A scenario ready to bake into an FMU: its text for `resources/default.toml` and, for a file
/// target, the file under its name in resources (the text names it there), read again from
/// where the scenario found it.
pub fn bake(scenario: &Scenario) -> Result<(String, Option<BakedFile>), FmuError> {
    let Trajectory::File(file) = &scenario.target else {
        return Ok((encode(scenario)?, None));
    };
    let source = &file.spec().path;
    let name = source
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "target.csv".into());
    let packed = format!("{BAKED_TARGET_DIR}/{name}");
    let bytes = std::fs::read(source).map_err(|e| FmuError::Io {
        what: "read the target file",
        path: source.clone(),
        source: e,
    })?;
    let mut moved = scenario.clone();
    moved.target = Trajectory::File(file.relocated(packed.clone().into()));
    Ok((encode(&moved)?, Some((packed, bytes))))
}

/// The baked scenario in an FMU's resources folder, if there is one.
pub fn baked(resources: Option<&Path>) -> Result<Option<Scenario>, FmuError> {
    match resources.map(|dir| dir.join(BAKED)) {
        Some(path) if path.exists() => Ok(Some(Scenario::load(&path)?)),
        _ => Ok(None),
    }
}

/// The scenario a `scenario` parameter names: "" is the built-in circle, an absolute path a
/// file anywhere, any other name a file in the FMU's `resources` folder.
pub fn load(name: &str, resources: Option<&Path>) -> Result<Scenario, FmuError> {
    if name.is_empty() {
        return Ok(builtin().clone());
    }
    let p = Path::new(name);
    let path = if p.is_absolute() {
        p.to_path_buf()
    } else {
        match resources {
            Some(dir) => dir.join(p),
            None => {
                return Err(FmuError::ScenarioName {
                    name: name.into(),
                    reason: "a relative name is looked up in the FMU's resources folder, and the importer gave no resource location at instantiation".into(),
                });
            }
        }
    };
    Ok(Scenario::load(&path)?)
}

/// Checks a scenario after parameters have overridden some of its values: the same
/// validation as a file's, so a bad value is named.
pub fn validate(scenario: &Scenario) -> Result<(), FmuError> {
    scenario.validate(Path::new("<parameters>"))?;
    Ok(())
}

/// Encodes a scenario as text for a serialized FMU state; [`decode`] gives back the same
/// numbers bit for bit (TOML floats are written shortest-round-trip and parsed exactly).
pub fn encode(scenario: &Scenario) -> Result<String, FmuError> {
    Ok(toml::to_string(scenario)?)
}

/// Parses [`encode`]'s text without validating it: a state saved before initialization may
/// hold values that only exitInitializationMode refuses, and restores as it was.
pub fn decode(text: &str) -> Result<Scenario, toml::de::Error> {
    toml::from_str(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scenario_file_is_shipped() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut files: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.ends_with(".toml"))
            .collect();
        files.sort();
        let mut shipped: Vec<String> = SHIPPED.iter().map(|(n, _)| n.to_string()).collect();
        shipped.sort();
        assert_eq!(
            files, shipped,
            "add new scenario files to fmi::scenario::SHIPPED"
        );
        let paths = dir.join("paths");
        let mut files: Vec<String> = std::fs::read_dir(&paths)
            .unwrap()
            .map(|e| format!("paths/{}", e.unwrap().file_name().into_string().unwrap()))
            .filter(|n| n.ends_with(".csv"))
            .collect();
        files.sort();
        let shipped: Vec<String> = SHIPPED_PATHS.iter().map(|(n, _)| n.to_string()).collect();
        assert_eq!(
            files, shipped,
            "add new target files to fmi::scenario::SHIPPED_PATHS"
        );
    }

    #[test]
    fn encoding_round_trips_bit_for_bit() {
        for name in [
            "circle",
            "wet-patch",
            "payload",
            "saturated",
            "realistic-sensing",
        ] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios")
                .join(format!("{name}.toml"));
            let sc = Scenario::load(&path).unwrap();
            let back = decode(&encode(&sc).unwrap()).unwrap();
            assert_eq!(back, sc, "{name}");
        }
    }
}
