//! Configuration, as the core defines it once for every face: the scenario format (serde,
//! TOML with `base` inheritance) and the rules its numbers are checked against.

mod retime;
pub mod rule;
mod scenario;

pub use retime::Retiming;
pub use rule::{BadValue, Rule};
pub use scenario::{
    Actuator, DivergenceLimits, MetricWindows, Scenario, ScenarioError, Uncertainty,
};
