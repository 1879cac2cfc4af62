//! The native closed loop: the law at the control period with zero-order hold, the plant by
//! fixed-step RK4 in between. Every step is checked: a run that goes non-finite, loses the
//! target or asks an insane torque stops there with its reason ([`RunStatus`]).

use nalgebra::Vector2;

use super::status::{Divergence, RunStatus};
use super::truth::network_truth;
use crate::config::{MetricWindows, Scenario};
use crate::control::{Controller, ControllerStep};
use crate::estimation::{Estimate, TrueState};
use crate::laws::{ControlInput, ControlOutput, LawError, LawKind, LawsConfig, tracking_error};
use crate::model::{Measurement, Plant};
use crate::record::{EstimateSample, Figures, NAN2, Sample};
use crate::sensors::{SensorFrame, Sensors};

/// `sample` scored against the plant's `truth`: the pose, e, s and wheel speeds become
/// the true ones (with exact sensing they are already, to the bit).
fn scored(mut sample: Sample, truth: &Measurement, scenario: &Scenario) -> Sample {
    let measured_speed = sample.wheel_speed_rad_s;
    sample.pose = truth.pose;
    sample.e_m = tracking_error(&scenario.laws.common, &truth.pose, &sample.target_m);
    sample.s_rad_s += truth.wheel_speed_rad_s - measured_speed; // v − v_c, v_c the law's
    sample.wheel_speed_rad_s = truth.wheel_speed_rad_s;
    sample
}

/// What the drives get while the estimator waits for its first pose: zero torque, no error.
const WAITING: ControlOutput = ControlOutput {
    torque_nm: Vector2::new(0.0, 0.0),
    demand_nm: Vector2::new(0.0, 0.0),
    e_m: NAN2,
    s_rad_s: None,
    saturated: false,
    learning: None,
};

/// A finished run of one law on one scenario.
#[derive(Debug, Clone)]
pub struct Run {
    /// The law that ran.
    pub law: LawKind,
    /// Every instant up to the end, or up to and including the one the run diverged at.
    pub samples: Vec<Sample>,
    /// How it ended.
    pub status: RunStatus,
}

impl Run {
    /// [`Figures::of`] this run.
    pub fn figures(&self, windows: &MetricWindows) -> Figures {
        Figures::of(self.law, &self.samples, windows)
    }
}

/// Runs `law` on `scenario` from t = 0 to its duration (or until it diverges).
pub fn simulate(scenario: &Scenario, law: LawKind) -> Result<Run, LawError> {
    simulate_with(scenario, law, &scenario.laws)
}

/// [`simulate`] with the laws' gains replaced by `gains` (an ablation, a sweep).
pub fn simulate_with(
    scenario: &Scenario,
    law: LawKind,
    gains: &LawsConfig,
) -> Result<Run, LawError> {
    let mut samples = Vec::with_capacity(scenario.steps());
    let status = closed_loop(scenario, law, gains, scenario.steps(), |sample| {
        samples.push(sample)
    })?;
    network_truth(scenario, law, gains, &mut samples);
    Ok(Run {
        law,
        samples,
        status,
    })
}

/// The inputs `law` sees over the first `steps` control periods of `scenario` (those it is
/// stepped at: not while the estimator waits for its first pose): what the benchmarks replay
/// to time a bare law or an FMU on the real closed-loop trajectory.
pub fn record_inputs(
    scenario: &Scenario,
    law: LawKind,
    steps: usize,
) -> Result<Vec<ControlInput>, LawError> {
    let mut inputs = Vec::with_capacity(steps);
    let mut rig = Rig::new(scenario, law, &scenario.laws)?;
    for _ in 0..steps {
        let (_, _, step) = rig.measure_and_step(scenario);
        let Ok(step) = step else { break };
        if step.output.is_some() {
            inputs.push(step.input);
        }
        advance(scenario, &mut rig.plant, &step.torque_nm());
    }
    Ok(inputs)
}

/// What the sensors deliver and the target's motion at each of the first `steps` control
/// instants of `scenario` run by `law`: what the benchmarks replay to time the controller
/// (estimator and law) on the real closed-loop trajectory.
pub fn record_frames(
    scenario: &Scenario,
    law: LawKind,
    steps: usize,
) -> Result<Vec<(SensorFrame, crate::model::TargetState)>, LawError> {
    let mut frames = Vec::with_capacity(steps);
    let mut rig = Rig::new(scenario, law, &scenario.laws)?;
    for _ in 0..steps {
        let (truth, frame, step) = rig.measure_and_step(scenario);
        let Ok(step) = step else { break };
        frames.push((frame, scenario.target.at(truth.t_s)));
        advance(scenario, &mut rig.plant, &step.torque_nm());
    }
    Ok(frames)
}

/// The plant, its sensors and the controller of one run.
struct Rig {
    plant: Plant,
    sensors: Sensors,
    controller: Controller,
}

impl Rig {
    fn new(scenario: &Scenario, law: LawKind, gains: &LawsConfig) -> Result<Rig, LawError> {
        Ok(Rig {
            plant: scenario.plant(),
            sensors: scenario.sensors(),
            controller: scenario.controller(law, gains)?,
        })
    }

    /// The plant's true readings now, and the controller's step on what its sensors deliver.
    fn measure_and_step(
        &mut self,
        scenario: &Scenario,
    ) -> (
        Measurement,
        SensorFrame,
        Result<ControllerStep, crate::laws::StepError>,
    ) {
        let truth = self.plant.measure();
        let frame = self.sensors.sample(&truth);
        let target = scenario.target.at(truth.t_s);
        let step = self.controller.step(&frame, &target);
        (truth, frame, step)
    }

    /// The estimate beside the truth at `truth`'s instant.
    fn estimate_sample(&self, truth: &Measurement, estimate: &Estimate) -> EstimateSample {
        let slip = self.plant.slip_at(truth.t_s).velocity_m_s;
        let bias = self.sensors.gyro_bias_rad_s();
        let nees = self.controller.estimator().map_or(f64::NAN, |e| {
            e.nees(&TrueState {
                pose: truth.pose,
                slip_m_s: slip,
                gyro_bias_rad_s: bias,
            })
        });
        EstimateSample {
            pose: estimate.pose,
            wheel_speed_rad_s: estimate.wheel_speed_rad_s,
            slip_m_s: estimate.slip_m_s,
            gyro_bias_rad_s: estimate.gyro_bias_rad_s,
            std: estimate.std,
            true_slip_m_s: slip,
            true_gyro_bias_rad_s: bias,
            nees,
        }
    }
}

/// One control period of the plant with the command held (`plant_substeps` RK4 steps).
fn advance(scenario: &Scenario, plant: &mut Plant, torque_nm: &Vector2<f64>) {
    let h_s = scenario.plant_step_s();
    for _ in 0..scenario.plant_substeps {
        plant.step(h_s, torque_nm);
    }
}

/// The loop itself: measure, step the law (checked), hand the instant to `each`, judge it,
/// then advance the plant over one control period.
fn closed_loop(
    scenario: &Scenario,
    law: LawKind,
    gains: &LawsConfig,
    steps: usize,
    mut each: impl FnMut(Sample),
) -> Result<RunStatus, LawError> {
    let mut rig = Rig::new(scenario, law, gains)?;
    for _ in 0..steps {
        let (truth, frame, step) = rig.measure_and_step(scenario);
        let step = match step {
            Ok(step) => step,
            Err(e) => return Ok(RunStatus::Diverged(Divergence::step(truth.t_s, e))),
        };
        let out = step.output.unwrap_or(WAITING);
        let mut sample = scored(
            Sample::of(
                &step.input,
                &out,
                rig.plant.applied_torque(&out.torque_nm),
                rig.controller.adaptation(),
            ),
            &truth,
            scenario,
        );
        sample.estimate = step
            .estimate
            .filter(|e| e.ready)
            .map(|e| rig.estimate_sample(&truth, &e));
        sample.frame = step.estimate.map(|_| frame);
        each(sample);
        if let Some(d) = Divergence::judge(scenario, &sample) {
            return Ok(RunStatus::Diverged(d));
        }
        advance(scenario, &mut rig.plant, &out.torque_nm);
    }
    Ok(RunStatus::Completed)
}
