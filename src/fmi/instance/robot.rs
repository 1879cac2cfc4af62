//! The running `WmrRobot` (the FMU of the plant, `model::Plant`; not the CAN face's emulated
//! robot node, `can::robot`): the plant, stepped by RK4 at control_period/plant_substeps in
//! co-simulation, or handed to the importer's integrator in model exchange: its continuous
//! states, their derivatives from the plant's own right-hand side
//! ([`Plant::state_derivative`]), and time events where the scenario's profiles switch.
//!
//! Beside the plant's exact readings it outputs the raw readings of the scenario's sensor
//! models (`[sensors]`): the core's [`Sensors`], sampled exactly once per control instant at
//! the native loop's instants (the start, then after every `plant_substeps` RK4 steps), since
//! sampling draws from the noise streams. Without `[sensors]` the raw outputs read the plant
//! exactly, now.

use nalgebra::Vector2;

use super::model::Model;
use crate::config::Scenario;
use crate::fmi::error::{FmuError, StateFormatError};
use crate::fmi::identity::ModelKind;
use crate::fmi::variables::robot::{ROBOT_STATES, input as i, output as o, state};
use crate::fmi::variables::{ROBOT, RobotConfig, ScenarioConfig, States, Var, raw, robot_inputs};
use crate::model::{Measurement, Plant, PlantState, Pose, Reading};
use crate::sensors::{LatestSamples, Sensors};

/// Two times closer than this are one event instant \[s\]: an importer that reaches a time
/// event by adding steps lands within rounding of it (60 000 additions of 1 ms: ~1e-11 s).
pub(crate) const EVENT_TIME_TOLERANCE_S: f64 = 1e-9;

/// `WmrRobot`'s running core: the plant with slip, its sensors.
pub struct Robot {
    plant: Plant,
    h_s: f64,
    /// `plant.measure()`, refreshed whenever the plant's state changes: the outputs read it.
    measured: Measurement,
    /// Model exchange: the time of the last event update (or the start); the dynamics in force
    /// then hold until the next one, so the right-hand side is smooth between events.
    regime_t_s: f64,
    /// The times \[s\] where the right-hand side is not smooth, ascending: the payload's
    /// switch and the slip patch's four ramp ends.
    events_s: Vec<f64>,
    /// The sensor models of `[sensors]`, if the scenario declares them.
    sampled: Option<Sampled>,
    /// The start time: a kind not read yet is stamped before it.
    start_s: f64,
}

/// The sensors as the native loop samples them: once per control instant.
struct Sampled {
    sensors: Sensors,
    /// The latest reading of each kind: what the raw outputs show.
    latest: LatestSamples,
    /// RK4 steps per control period, and those taken since the last control instant.
    substeps: u32,
    phase: u32,
    /// The sensors' state before a step, to put back if the step fails (capacity kept).
    backup: Vec<f64>,
}

impl Sampled {
    /// One RK4 step of the plant has been taken: at a control instant, sample.
    fn after_plant_step(&mut self, plant: &Plant) {
        self.phase += 1;
        if self.phase == self.substeps {
            self.phase = 0;
            self.latest.update(&self.sensors.sample(&plant.measure()));
        }
    }

    fn save(&mut self) {
        let Sampled {
            sensors, backup, ..
        } = self;
        backup.clear();
        sensors.visit_state(&mut |v| backup.push(*v));
    }

    fn restore(&mut self) {
        let Sampled {
            sensors, backup, ..
        } = self;
        let mut saved = backup.iter();
        sensors.visit_state(&mut |v| {
            if let Some(x) = saved.next() {
                *v = *x;
            }
        });
    }

    /// `[phase, latest…, sensors…]`.
    fn words(&self) -> Vec<f64> {
        let mut w = vec![f64::from(self.phase)];
        w.extend(raw::latest_words(&self.latest));
        let mut sensors = self.sensors.clone();
        sensors.visit_state(&mut |v| w.push(*v));
        w
    }

    fn set_words(&mut self, w: &[f64]) -> Result<(), StateFormatError> {
        let (&phase, rest) = w
            .split_first()
            .ok_or(StateFormatError::Robot("no sensor state"))?;
        if phase.fract() != 0.0 || !(0.0..f64::from(self.substeps)).contains(&phase) {
            return Err(StateFormatError::Robot("bad sampling phase"));
        }
        if rest.len() < raw::LATEST_WORDS {
            return Err(StateFormatError::Robot("truncated sensor readings"));
        }
        let (latest, sensors) = rest.split_at(raw::LATEST_WORDS);
        let latest = raw::latest_from_words(latest.try_into().expect("split at its length"))
            .ok_or(StateFormatError::Robot("bad reading flag"))?;
        let mut count = 0;
        self.sensors.clone().visit_state(&mut |_| count += 1);
        if sensors.len() != count {
            return Err(crate::state::StateError::Length {
                expected: count,
                got: sensors.len(),
            }
            .into());
        }
        if let Some((index, &value)) = w.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(crate::state::StateError::NotFinite { index, value }.into());
        }
        let mut values = sensors.iter();
        self.sensors
            .visit_state(&mut |v| *v = *values.next().expect("length checked"));
        self.phase = phase as u32;
        self.latest = latest;
        Ok(())
    }
}

/// Where the scenario's profiles switch: the payload's time (the dynamics jump) and the slip
/// patch's start, end of rise, end and end of fall (`SlipPatch`'s raised-cosine pieces: the
/// slip acceleration's slope jumps there).
pub(crate) fn switch_times(sc: &Scenario) -> Vec<f64> {
    let mut t: Vec<f64> = sc.payload.iter().map(|p| p.time_s).collect();
    if let Some(p) = &sc.slip.patch {
        t.extend([p.start_s, p.start_s + p.ramp_s, p.end_s, p.end_s + p.ramp_s]);
    }
    t.sort_by(f64::total_cmp);
    t.dedup_by(|a, b| (*a - *b).abs() <= EVENT_TIME_TOLERANCE_S);
    t
}

/// A plant state as the continuous-state vector, in [`state`] order.
fn to_states(s: &PlantState) -> [f64; state::COUNT] {
    let mut x = [0.0; state::COUNT];
    x[state::X] = s.pose.x_m;
    x[state::Y] = s.pose.y_m;
    x[state::THETA] = s.pose.theta_rad;
    x[state::WHEEL_ANGLE_R] = s.wheel_angle_rad[0];
    x[state::WHEEL_ANGLE_L] = s.wheel_angle_rad[1];
    x[state::WHEEL_SPEED_R] = s.wheel_speed_rad_s[0];
    x[state::WHEEL_SPEED_L] = s.wheel_speed_rad_s[1];
    x
}

fn from_states(x: &[f64; state::COUNT]) -> PlantState {
    PlantState {
        pose: Pose {
            x_m: x[state::X],
            y_m: x[state::Y],
            theta_rad: x[state::THETA],
        },
        wheel_angle_rad: [x[state::WHEEL_ANGLE_R], x[state::WHEEL_ANGLE_L]],
        wheel_speed_rad_s: [x[state::WHEEL_SPEED_R], x[state::WHEEL_SPEED_L]],
    }
}

impl Robot {
    fn torque(inputs: &[f64]) -> Vector2<f64> {
        Vector2::new(inputs[i::TAU_R], inputs[i::TAU_L])
    }

    /// The plant's time \[s\].
    pub fn plant_time(&self) -> f64 {
        self.plant.t_s()
    }

    /// Moves the plant to time `t_s` (model exchange: the importer's integrator sets it).
    pub fn set_time(&mut self, t_s: f64) {
        self.plant.set_state(t_s, self.plant.state());
        self.measured = self.plant.measure();
    }

    /// The continuous states, in [`state`] order.
    pub fn continuous_states(&self) -> [f64; state::COUNT] {
        to_states(&self.plant.state())
    }

    /// Sets the continuous states (model exchange: the importer's integrator).
    pub fn set_continuous_states(&mut self, x: &[f64; state::COUNT]) {
        self.plant.set_state(self.plant.t_s(), from_states(x));
        self.measured = self.plant.measure();
    }

    /// ẋ at the plant's time and state for the torque inputs, with the dynamics of the
    /// current regime.
    pub fn derivatives(&self, inputs: &[f64]) -> [f64; state::COUNT] {
        let dynamics = self
            .plant
            .dynamics_at(self.regime_t_s + EVENT_TIME_TOLERANCE_S);
        // The core's order is the plant's state vector, which `state` numbers.
        self.plant.state_derivative(
            dynamics,
            self.plant.t_s(),
            &self.plant.state(),
            &Self::torque(inputs),
        )
    }

    /// An event update at the plant's time: the dynamics in force now become the regime;
    /// returns the next time event, if any.
    pub fn update_discrete_states(&mut self) -> Option<f64> {
        self.regime_t_s = self.plant.t_s();
        self.next_event()
    }

    /// The first switch time after the current regime's start.
    pub fn next_event(&self) -> Option<f64> {
        let after = self.regime_t_s + EVENT_TIME_TOLERANCE_S;
        self.events_s.iter().copied().find(|t| *t > after)
    }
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

    fn states() -> States {
        ROBOT_STATES
    }

    fn start_inputs(config: &RobotConfig) -> Vec<f64> {
        robot_inputs(config)
    }

    const INPUT_COUNT: usize = crate::fmi::variables::robot::input::COUNT;

    fn build_valid_scenario(config: &RobotConfig, start_time_s: f64) -> Result<Self, FmuError> {
        let sc = &config.scenario;
        let mut plant = sc.plant();
        if start_time_s != 0.0 {
            plant.set_state(start_time_s, sc.initial);
        }
        let measured = plant.measure();
        // The first sample, at the start: the native loop's first instant.
        let sampled = sc.sensors.is_some().then(|| {
            let mut sensors = sc.sensors();
            let mut latest = LatestSamples::default();
            latest.update(&sensors.sample(&measured));
            let mut count = 0;
            sensors.clone().visit_state(&mut |_| count += 1);
            Sampled {
                sensors,
                latest,
                substeps: sc.plant_substeps,
                phase: 0,
                backup: Vec::with_capacity(count),
            }
        });
        Ok(Robot {
            measured,
            plant,
            h_s: sc.plant_step_s(),
            regime_t_s: start_time_s,
            events_s: switch_times(sc),
            sampled,
            start_s: start_time_s,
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
        if let Some(r) = Reading::ALL.get(index) {
            return Ok(self.measured.get(*r));
        }
        let k = index
            .checked_sub(o::RAW)
            .filter(|k| *k < raw::COUNT)
            .ok_or(FmuError::NoSuchOutput(index))?;
        Ok(match &self.sampled {
            Some(s) => raw::to_values(&s.latest, self.start_s)[k],
            None => raw::exact_values(&self.measured)[k],
        })
    }

    fn derivative(&mut self, index: usize, inputs: &[f64]) -> Result<f64, FmuError> {
        self.derivatives(inputs)
            .get(index)
            .copied()
            .ok_or(FmuError::NoSuchOutput(index))
    }

    fn inputs_changed(&mut self) {}

    /// Steps a copy of the plant and keeps it only if its state stays finite, so a failed
    /// step changes nothing (the sensors, sampled on the way, are put back then).
    fn advance(&mut self, n: u64, inputs: &[f64]) -> Result<(), FmuError> {
        let tau = Self::torque(inputs);
        let mut plant = self.plant.clone();
        match &mut self.sampled {
            Some(s) => {
                s.save();
                let (latest, phase) = (s.latest, s.phase);
                for _ in 0..n {
                    plant.step(self.h_s, &tau);
                    s.after_plant_step(&plant);
                }
                if plant.state().validate().is_err() {
                    s.restore();
                    (s.latest, s.phase) = (latest, phase);
                }
            }
            None => {
                for _ in 0..n {
                    plant.step(self.h_s, &tau);
                }
            }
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

    /// The plant's time and state, the regime's start, then (with `[sensors]`) the sampling
    /// phase, the latest readings and the sensors' state.
    fn state_words(&self) -> Vec<f64> {
        let mut words = crate::state::state_words(&self.plant);
        words.push(self.regime_t_s);
        if let Some(s) = &self.sampled {
            words.extend(s.words());
        }
        words
    }

    fn set_state_words(&mut self, words: &[f64]) -> Result<(), StateFormatError> {
        let plant_len = crate::state::state_words(&self.plant).len();
        if words.len() <= plant_len {
            return Err(crate::state::StateError::Length {
                expected: plant_len + 1,
                got: words.len(),
            }
            .into());
        }
        let (plant, rest) = words.split_at(plant_len);
        let (regime, sensors) = rest.split_first().expect("length checked");
        if !regime.is_finite() {
            return Err(crate::state::StateError::NotFinite {
                index: plant_len,
                value: *regime,
            }
            .into());
        }
        match &mut self.sampled {
            Some(s) => s.set_words(sensors)?,
            None if sensors.is_empty() => {}
            None => {
                return Err(crate::state::StateError::Length {
                    expected: plant_len + 1,
                    got: words.len(),
                }
                .into());
            }
        }
        crate::state::set_state_words(&mut self.plant, plant)?;
        self.regime_t_s = *regime;
        self.measured = self.plant.measure();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;

    fn robot(sc: &Scenario) -> Robot {
        Robot::build(&RobotConfig::from_scenario(String::new(), sc.clone()), 0.0).unwrap()
    }

    /// The model-exchange derivative is the right-hand side RK4 integrates: over a tiny step
    /// the plant moves by h·ẋ, state by state, in the order the table declares.
    #[test]
    fn derivatives_are_the_plants_right_hand_side_in_the_tables_order() {
        let sc = crate::fmi::scenario::builtin().clone();
        let mut r = robot(&sc);
        let inputs = [3.0, -1.0];
        r.set_continuous_states(&[-4.0, 0.1, 1.5, 0.2, 0.3, 4.0, 6.0]);
        r.set_time(2.5);
        let before = r.continuous_states();
        let dx = r.derivatives(&inputs);
        let h = 1e-7;
        r.plant.step(h, &Robot::torque(&inputs));
        let after = r.continuous_states();
        for k in 0..state::COUNT {
            let rate = (after[k] - before[k]) / h;
            assert!(
                (rate - dx[k]).abs() <= 1e-5 * (1.0 + dx[k].abs()),
                "state {k} ({}): {rate} vs {}",
                ROBOT_STATES[k].0,
                dx[k]
            );
        }
        assert_eq!(dx[state::WHEEL_ANGLE_R], 4.0);
        assert_eq!(dx[state::WHEEL_ANGLE_L], 6.0);
        for (k, (state_name, der)) in ROBOT_STATES.iter().enumerate() {
            let v = ROBOT.iter().find(|v| v.name == *der).unwrap();
            assert!(matches!(v.access, crate::fmi::variables::Access::Derivative(i) if i == k));
            assert!(ROBOT.iter().any(|v| v.name == *state_name));
        }
    }

    /// The switch times are where the slip profile stops being smooth: the slip
    /// acceleration's slope jumps at each and nowhere between them.
    #[test]
    fn switch_times_are_where_the_profiles_switch() {
        let mut sc = Scenario::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/wet-patch.toml"
        )))
        .unwrap();
        sc.payload = Some(crate::model::Payload {
            time_s: 25.5,
            mass_factor: 1.5,
            inertia_factor: 1.0,
        });
        let times = switch_times(&sc);
        assert_eq!(times, vec![20.0, 21.0, 25.5, 30.0, 31.0]);
        let acc = |t: f64| sc.slip.at(t).acceleration_m_s2[0];
        let slope = |t: f64, d: f64| (acc(t + d) - acc(t)) / d;
        let d = 1e-5;
        for t in [20.0, 21.0, 30.0, 31.0] {
            let jump = (slope(t, d) - slope(t - d, -d)).abs();
            assert!(jump > 0.1, "t = {t}: slope jump {jump}");
        }
        for t in [15.0, 20.5, 25.0, 30.5, 40.0] {
            let jump = (slope(t, d) - slope(t - d, -d)).abs();
            assert!(jump < 1e-3, "t = {t}: slope jump {jump}");
        }
        // The payload switches the dynamics at its event update, not before.
        let mut r = robot(&sc);
        let inputs = [1.0, 1.0];
        assert_eq!(r.update_discrete_states(), Some(20.0));
        r.set_time(25.5);
        let before = r.derivatives(&inputs);
        assert_eq!(r.update_discrete_states(), Some(30.0));
        let after = r.derivatives(&inputs);
        assert_ne!(after[state::WHEEL_SPEED_R], before[state::WHEEL_SPEED_R]);
        assert_eq!(after[state::X], before[state::X]);
        r.set_time(31.0);
        assert_eq!(r.update_discrete_states(), None);
    }
}
