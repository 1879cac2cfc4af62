//! The native closed loop: the law at the control period with zero-order hold, the plant by
//! fixed-step RK4 in between. Every step is checked: a run that goes non-finite, loses the
//! target or asks an insane torque stops there with its reason ([`RunStatus`]).

use nalgebra::{Vector2, Vector3};

use super::status::{Divergence, RunStatus};
use super::truth::network_truth;
use crate::config::Scenario;
use crate::control::{Controller, ControllerStep};
use crate::estimation::{Estimate, EstimateStd, TrueState};
use crate::laws::{
    Adaptation, ControlInput, ControlOutput, LawError, LawKind, LawsConfig, tracking_error,
};
use crate::model::{Measurement, Plant, Pose};
use crate::sensors::{SensorFrame, Sensors};

/// One control instant of a run. In the simulator the pose, e, s and wheel speeds are the
/// plant's true ones (what the robot did), whatever the law measured; a gateway's record has
/// only what the law measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    pub pose: Pose,
    pub target_m: Vector2<f64>,
    pub e_m: Vector2<f64>,
    /// s = v − v_c [rad/s] with v_c the law's command; NaN for a law without one (and while
    /// the estimator waits for its first pose).
    pub s_rad_s: Vector2<f64>,
    /// The law's command [N·m].
    pub torque_nm: Vector2<f64>,
    /// What the actuators deliver (after their limit) [N·m].
    pub applied_torque_nm: Vector2<f64>,
    /// What the law asked before its actuators' limit [N·m].
    pub demand_nm: Vector2<f64>,
    pub wheel_speed_rad_s: Vector2<f64>,
    /// The command was at the actuators' limit.
    pub saturated: bool,
    /// The law's network learned at this step.
    pub learned: bool,
    /// f̂: the law's network output (N·m; m/s² for ch2); NaN without a network.
    pub f_hat: Vector2<f64>,
    /// The error the network's tuning law used (s, e_c or φ); NaN without a network.
    pub learning_error: Vector2<f64>,
    /// The function f̂ stands for, computed from the true plant and slip after the run
    /// (`sim::truth`); NaN where it cannot be (the last sample, a law without a network).
    pub f_true: Vector2<f64>,
    /// τ_d as it enters the same error equation (`sim::truth`): the network's error signal is
    /// driven by f_true + f_disturbance. NaN where f_true is.
    pub f_disturbance: Vector2<f64>,
    pub adaptation: Adaptation,
    /// What the estimator said, beside the truth, when one runs.
    pub estimate: Option<EstimateSample>,
    /// What the sensors delivered at this instant, when an estimator runs (what an
    /// independent implementation of the estimator is fed from the CSV).
    pub frame: Option<SensorFrame>,
}

/// The estimator's state at an instant beside the plant's truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateSample {
    pub pose: Pose,
    pub wheel_speed_rad_s: Vector2<f64>,
    /// γ̇_R, γ̇_L, η̇ [m/s].
    pub slip_m_s: Vector3<f64>,
    pub gyro_bias_rad_s: f64,
    pub std: EstimateStd,
    /// The plant's slip velocities and the gyro's bias at the instant.
    pub true_slip_m_s: Vector3<f64>,
    pub true_gyro_bias_rad_s: f64,
    /// Normalized estimation error squared of the pose filter (7 degrees of freedom).
    pub nees: f64,
}

const NAN2: Vector2<f64> = Vector2::new(f64::NAN, f64::NAN);

impl Sample {
    /// The instant `input` → `out`, with `applied` the torque the wheels get.
    pub fn of(
        input: &ControlInput,
        out: &ControlOutput,
        applied: Vector2<f64>,
        adaptation: Adaptation,
    ) -> Sample {
        let m = &input.measurement;
        Sample {
            t_s: m.t_s,
            pose: m.pose,
            target_m: input.target.pos_m,
            e_m: out.e_m,
            s_rad_s: out.s_rad_s.unwrap_or(NAN2),
            torque_nm: out.torque_nm,
            applied_torque_nm: applied,
            demand_nm: out.demand_nm,
            wheel_speed_rad_s: m.wheel_speed_rad_s,
            saturated: out.saturated,
            learned: out.learning.is_some_and(|l| l.learned),
            f_hat: out.learning.map_or(NAN2, |l| l.f_hat),
            learning_error: out.learning.map_or(NAN2, |l| l.error),
            f_true: NAN2,
            f_disturbance: NAN2,
            adaptation,
            estimate: None,
            frame: None,
        }
    }

    /// This instant scored against the plant's `truth`: the pose, e, s and wheel speeds become
    /// the true ones (with exact sensing they are already, to the bit).
    fn scored(mut self, truth: &Measurement, scenario: &Scenario) -> Sample {
        let measured_speed = self.wheel_speed_rad_s;
        self.pose = truth.pose;
        self.e_m = tracking_error(&scenario.laws.common, &truth.pose, &self.target_m);
        self.s_rad_s += truth.wheel_speed_rad_s - measured_speed; // v − v_c, v_c the law's
        self.wheel_speed_rad_s = truth.wheel_speed_rad_s;
        self
    }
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
    pub law: LawKind,
    /// Every instant up to the end, or up to and including the one the run diverged at.
    pub samples: Vec<Sample>,
    pub status: RunStatus,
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
        let mut sample = Sample::of(
            &step.input,
            &out,
            rig.plant.applied_torque(&out.torque_nm),
            rig.controller.adaptation(),
        )
        .scored(&truth, scenario);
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
