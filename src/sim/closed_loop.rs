//! The native closed loop: the law at the control period with zero-order hold, the plant by
//! fixed-step RK4 in between.

use nalgebra::Vector2;

use crate::config::Scenario;
use crate::laws::{AnyLaw, ControlInput, ControlOutput, Law, LawError, LawKind};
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
    pub wheel_speed_rad_s: Vector2<f64>,
}

/// A finished run of one law on one scenario.
#[derive(Debug, Clone)]
pub struct Run {
    pub law: LawKind,
    pub samples: Vec<Sample>,
}

/// Runs `law` on `scenario` from t = 0 to its duration.
pub fn simulate(scenario: &Scenario, law: LawKind) -> Result<Run, LawError> {
    let mut samples = Vec::with_capacity(scenario.steps());
    closed_loop(scenario, law, scenario.steps(), |input, out, plant| {
        samples.push(Sample {
            t_s: input.measurement.t_s,
            pose: input.measurement.pose,
            target_m: input.target.pos_m,
            e_m: out.e_m,
            s_rad_s: out.s_rad_s.unwrap_or(Vector2::new(f64::NAN, f64::NAN)),
            torque_nm: out.torque_nm,
            applied_torque_nm: plant.applied_torque(&out.torque_nm),
            wheel_speed_rad_s: input.measurement.wheel_speed_rad_s,
        })
    })?;
    Ok(Run { law, samples })
}

/// The inputs `law` sees over the first `steps` control periods of `scenario`: what the
/// benchmarks replay to time a bare law or an FMU on the real closed-loop trajectory.
pub fn record_inputs(
    scenario: &Scenario,
    law: LawKind,
    steps: usize,
) -> Result<Vec<ControlInput>, LawError> {
    let mut inputs = Vec::with_capacity(steps);
    closed_loop(scenario, law, steps, |input, _, _| inputs.push(*input))?;
    Ok(inputs)
}

/// The loop itself: measure, step the law, hand the instant to `each`, then advance the plant
/// over one control period (zero-order hold, `plant_substeps` RK4 steps).
fn closed_loop(
    scenario: &Scenario,
    law: LawKind,
    steps: usize,
    mut each: impl FnMut(&ControlInput, &ControlOutput, &Plant),
) -> Result<(), LawError> {
    let dt_s = scenario.control_period_s;
    let mut controller = AnyLaw::new(law, &scenario.laws, &scenario.nominal_robot(), dt_s)?;
    let mut plant = scenario.plant();
    let substeps = scenario.plant_substeps;
    let h_s = scenario.plant_step_s();
    for _ in 0..steps {
        let measurement = plant.measure();
        let input = ControlInput {
            measurement,
            target: scenario.target.at(measurement.t_s),
        };
        let out = controller.step(&input);
        each(&input, &out, &plant);
        for _ in 0..substeps {
            plant.step(h_s, &out.torque_nm);
        }
    }
    Ok(())
}
