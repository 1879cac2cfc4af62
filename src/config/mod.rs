//! Configuration, as the core defines it once for every face: the scenario format (serde,
//! TOML with `base` inheritance). The rules its numbers are checked against sit below every
//! layer that checks a number (`crate::rule`), so that the model, the networks and the laws
//! need nothing from here.

mod retime;
mod scenario;

pub use crate::rule::{BadValue, Rule};
pub use scenario::{
    Actuator, DivergenceLimits, MetricWindows, Retiming, Scenario, ScenarioError, Uncertainty,
};
