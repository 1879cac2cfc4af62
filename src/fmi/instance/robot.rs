//! The running `WmrRobot`: the plant, stepped by RK4 at control_period/plant_substeps.

use nalgebra::Vector2;

use super::model::{Model, ModelKind};
use crate::config::Scenario;
use crate::fmi::error::{FmuError, StateFormatError};
use crate::fmi::variables::robot::input as i;
use crate::fmi::variables::{ROBOT, RobotConfig, ScenarioConfig, Var, robot_inputs};
use crate::model::{Measurement, Plant, Reading};

pub struct Robot {
    plant: Plant,
    h_s: f64,
    /// `plant.measure()`, refreshed whenever the plant's state changes: the outputs read it.
    measured: Measurement,
}

impl Model for Robot {
    type Config = RobotConfig;
    const KIND: ModelKind = ModelKind::Robot;

    fn terminals() -> &'static [crate::fmi::variables::Terminal] {
        crate::fmi::variables::robot::ROBOT_TERMINALS
    }

    fn table() -> &'static [Var<RobotConfig>] {
        ROBOT
    }

    fn start_inputs(config: &RobotConfig) -> Vec<f64> {
        robot_inputs(config)
    }

    fn build_valid_scenario(config: &RobotConfig, start_time_s: f64) -> Result<Self, FmuError> {
        let sc = &config.scenario;
        let mut plant = sc.plant();
        if start_time_s != 0.0 {
            plant.set_state(start_time_s, sc.initial);
        }
        Ok(Robot {
            measured: plant.measure(),
            plant,
            h_s: sc.plant_step_s(),
        })
    }

    fn time(&self) -> f64 {
        self.plant.t_s()
    }

    fn internal_step(&self) -> f64 {
        self.h_s
    }

    fn internal_step_of(config: &RobotConfig) -> f64 {
        config.scenario.plant_step_s()
    }

    fn work(&self, n: u64) -> u64 {
        n
    }

    fn output(&mut self, index: usize, _inputs: &[f64]) -> Result<f64, FmuError> {
        Reading::ALL
            .get(index)
            .map(|r| self.measured.get(*r))
            .ok_or(FmuError::NoSuchOutput(index))
    }

    fn inputs_changed(&mut self) {}

    /// Steps a copy of the plant and keeps it only if its state stays finite, so a failed
    /// step changes nothing.
    fn advance(&mut self, n: u64, inputs: &[f64]) -> Result<(), FmuError> {
        let tau = Vector2::new(inputs[i::TAU_R], inputs[i::TAU_L]);
        let mut plant = self.plant.clone();
        for _ in 0..n {
            plant.step(self.h_s, &tau);
        }
        plant
            .state()
            .validate()
            .map_err(|_| FmuError::PlantNotFinite { t_s: plant.t_s() })?;
        self.plant = plant;
        self.measured = self.plant.measure();
        Ok(())
    }

    fn config_words(_config: &RobotConfig) -> Vec<f64> {
        Vec::new()
    }

    fn config_from(
        scenario: Scenario,
        path: String,
        w: &[f64],
    ) -> Result<RobotConfig, StateFormatError> {
        if !w.is_empty() {
            return Err(StateFormatError::ConfigLength {
                what: "robot",
                got: w.len(),
                expected: 0,
            });
        }
        Ok(RobotConfig::from_scenario(path, scenario))
    }

    fn state_words(&self) -> Vec<f64> {
        crate::state::state_words(&self.plant)
    }

    fn set_state_words(&mut self, words: &[f64]) -> Result<(), StateFormatError> {
        crate::state::set_state_words(&mut self.plant, words)?;
        self.measured = self.plant.measure();
        Ok(())
    }
}
