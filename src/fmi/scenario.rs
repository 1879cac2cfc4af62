//! Where an FMU's configuration starts from: a scenario file named by the `scenario`
//! parameter, or, when that is empty, the built-in circle (so an FMU works out of the box).

use std::path::Path;
use std::sync::OnceLock;

use crate::config::Scenario;

/// The core's built-in circle ([`Scenario::builtin_circle`]), parsed once per process.
pub fn builtin() -> &'static Scenario {
    static CIRCLE: OnceLock<Scenario> = OnceLock::new();
    CIRCLE.get_or_init(Scenario::builtin_circle)
}

/// The scenario a `scenario` parameter names: "" is the built-in circle, anything else an
/// absolute path to a scenario file.
pub fn load(path: &str) -> Result<Scenario, String> {
    if path.is_empty() {
        return Ok(builtin().clone());
    }
    let p = Path::new(path);
    if !p.is_absolute() {
        return Err(format!(
            "parameter `scenario` must be an absolute path (or empty for the built-in circle), got `{path}`"
        ));
    }
    Scenario::load(p).map_err(|e| e.to_string())
}

/// Checks a scenario after parameters have overridden some of its values: the same
/// validation as a file's, so a bad value is named.
pub fn validate(scenario: &Scenario) -> Result<(), String> {
    scenario
        .validate(Path::new("<parameters>"))
        .map_err(|e| e.to_string())
}

/// Encodes a scenario as text for a serialized FMU state; [`decode`] gives back the same
/// numbers bit for bit (TOML floats are written shortest-round-trip and parsed exactly).
pub fn encode(scenario: &Scenario) -> Result<String, String> {
    toml::to_string(scenario).map_err(|e| e.to_string())
}

pub fn decode(text: &str) -> Result<Scenario, String> {
    Scenario::from_toml_str(text, Path::new("<FMU state>")).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoding_round_trips_bit_for_bit() {
        for name in ["circle", "wet-patch", "payload", "saturated"] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios")
                .join(format!("{name}.toml"));
            let sc = Scenario::load(&path).unwrap();
            let back = decode(&encode(&sc).unwrap()).unwrap();
            assert_eq!(back, sc, "{name}");
        }
    }
}
