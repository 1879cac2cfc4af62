//! The native closed loop: the law at the control period with zero-order hold, the plant by
//! fixed-step RK4 in between. Every step is checked: a run that goes non-finite, loses the
//! target or asks an insane torque stops there with its reason ([`RunStatus`]).

use nalgebra::Vector2;

use super::status::{Divergence, RunStatus};
use super::truth::network_truth;
use crate::config::Scenario;
use crate::laws::{Adaptation, ControlInput, ControlOutput, Law, LawError, LawKind, LawsConfig};
use crate::model::{Plant, Pose};

/// One control instant of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    pub pose: Pose,
    pub target_m: Vector2<f64>,
    pub e_m: Vector2<f64>,
    /// s = v − v_c [rad/s]; NaN for a law without one.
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
            f_hat: out.learning.map_or(NAN2, |l| l.f_hat),
            learning_error: out.learning.map_or(NAN2, |l| l.error),
            f_true: NAN2,
            f_disturbance: NAN2,
            adaptation,
        }
    }
}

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

/// The inputs `law` sees over the first `steps` control periods of `scenario`: what the
/// benchmarks replay to time a bare law or an FMU on the real closed-loop trajectory.
pub fn record_inputs(
    scenario: &Scenario,
    law: LawKind,
    steps: usize,
) -> Result<Vec<ControlInput>, LawError> {
    let mut inputs = Vec::with_capacity(steps);
    let mut plant = scenario.plant();
    let mut controller = scenario.build_law(law)?;
    for _ in 0..steps {
        let input = measure(scenario, &plant);
        inputs.push(input);
        let out = controller.step(&input);
        advance(scenario, &mut plant, &out.torque_nm);
    }
    Ok(inputs)
}

fn measure(scenario: &Scenario, plant: &Plant) -> ControlInput {
    let measurement = plant.measure();
    ControlInput {
        measurement,
        target: scenario.target.at(measurement.t_s),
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
    let mut controller = crate::laws::AnyLaw::new(law, gains, &scenario.law_context())?;
    let mut plant = scenario.plant();
    for _ in 0..steps {
        let input = measure(scenario, &plant);
        let out = match controller.step_checked(&input) {
            Ok(out) => out,
            Err(e) => {
                return Ok(RunStatus::Diverged(Divergence::step(
                    input.measurement.t_s,
                    e,
                )));
            }
        };
        let sample = Sample::of(
            &input,
            &out,
            plant.applied_torque(&out.torque_nm),
            controller.adaptation(),
        );
        each(sample);
        if let Some(d) = Divergence::judge(scenario, &sample) {
            return Ok(RunStatus::Diverged(d));
        }
        advance(scenario, &mut plant, &out.torque_nm);
    }
    Ok(RunStatus::Completed)
}
