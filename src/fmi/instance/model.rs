//! What the FMI glue needs of a model: build from a configuration, read outputs, advance,
//! save and restore its evolving state as plain numbers.

use crate::fmi::error::{FmuError, StateFormatError};
use crate::fmi::identity::ModelKind;
use crate::fmi::variables::{ScenarioConfig, States, Terminal, Var};

/// A model behind the FMI: its configuration type, its table and its running core.
pub trait Model: Sized {
    /// Its parameters.
    type Config: ScenarioConfig + Clone + PartialEq + 'static;
    /// Which model it is.
    const KIND: ModelKind;

    /// Its variables.
    fn table() -> &'static [Var<Self::Config>];
    /// The groups of variables importers connect as one (terminalsAndIcons.xml).
    fn terminals() -> &'static [Terminal];
    /// The continuous states model exchange integrates (none: co-simulation only).
    fn states() -> States {
        &[]
    }
    /// The inputs' start values for a configuration.
    fn start_inputs(config: &Self::Config) -> Vec<f64>;
    /// How many inputs the model has (whatever its configuration).
    const INPUT_COUNT: usize;

    /// Builds the running model at `start_time_s`, validating the configuration.
    fn build(config: &Self::Config, start_time_s: f64) -> Result<Self, FmuError> {
        crate::fmi::scenario::validate(config.scenario())?;
        Self::build_valid_scenario(config, start_time_s)
    }
    /// [`Model::build`] for a configuration whose scenario is already validated (restored
    /// from a state: decoding it validated it); the rest is still checked.
    fn build_valid_scenario(config: &Self::Config, start_time_s: f64) -> Result<Self, FmuError>;
    /// The model's time \[s\].
    fn time(&self) -> f64;
    /// The internal step \[s\]: a communication step must be a whole number of these.
    fn internal_step(&self) -> f64;
    /// The internal step a configuration gives (fixedInternalStepSize) \[s\].
    fn internal_step_of(config: &Self::Config) -> f64;
    /// The work of `n` internal steps, in internal steps of the robot (one RK4 step each):
    /// what the step-work bound of doStep counts.
    fn work(&self, n: u64) -> u64;
    /// The i-th output for the current inputs (computing it if needed).
    fn output(&mut self, index: usize, inputs: &[f64]) -> Result<f64, FmuError>;
    /// The derivative of the i-th continuous state ([`Model::states`]) for the current inputs.
    fn derivative(&mut self, index: usize, _inputs: &[f64]) -> Result<f64, FmuError> {
        Err(FmuError::NoSuchOutput(index))
    }
    /// Checks an input value beyond its declared range, at the model's time `now_s` (the
    /// start time before the model runs): what only the model knows is out of range.
    fn check_input(
        _config: &Self::Config,
        _now_s: f64,
        _index: usize,
        _name: &'static str,
        _v: f64,
    ) -> Result<(), FmuError> {
        Ok(())
    }
    /// The inputs changed: outputs that depend on them must be recomputed.
    fn inputs_changed(&mut self);
    /// Advances by `n` internal steps with the inputs held; on error nothing has changed.
    fn advance(&mut self, n: u64, inputs: &[f64]) -> Result<(), FmuError>;

    /// Configuration values the scenario text does not hold, as numbers.
    fn config_words(config: &Self::Config) -> Vec<f64>;
    /// Rebuilds a configuration from its scenario text, path and [`Model::config_words`].
    fn config_from(
        scenario: crate::config::Scenario,
        path: String,
        words: &[f64],
    ) -> Result<Self::Config, StateFormatError>;
    /// The evolving state (time first), as numbers.
    fn state_words(&self) -> Vec<f64>;
    /// Restores what [`Model::state_words`] saved.
    fn set_state_words(&mut self, words: &[f64]) -> Result<(), StateFormatError>;
}
