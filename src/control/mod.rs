//! The controller as every face runs it: the sensors' readings in, the wheel torques out,
//! with the state estimator (or, where a scenario says so, nothing) between the sensors and
//! the law. The simulator, the FMU and the CAN gateway only translate their inputs into a
//! [`SensorFrame`] and hand it here.

use nalgebra::Vector2;

use crate::estimation::{Estimate, Estimator, EstimatorConfig};
use crate::laws::{
    Adaptation, AnyLaw, ControlInput, ControlOutput, InputNoise, Law, PoseRate, StepError,
};
use crate::model::{RobotParams, TargetState};
use crate::sensors::{HeldReadings, SensorFrame, SensorsConfig};

/// What stands between the sensors and the law.
#[derive(Debug, PartialEq)]
enum Sensing {
    /// The latest reading of each sensor, held (exact sensors: the plant's state).
    Direct(HeldReadings),
    /// The state estimator.
    Estimated(Box<Estimator>),
}

/// One control instant of a [`Controller`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerStep {
    /// What the law was given (the estimate as a measurement, or the held readings).
    pub input: ControlInput,
    /// The law's output; None while the estimator waits for its first pose (the drives are
    /// then commanded zero torque).
    pub output: Option<ControlOutput>,
    /// The estimate, when an estimator runs.
    pub estimate: Option<Estimate>,
}

impl ControllerStep {
    /// The torque to command now [N·m].
    pub fn torque_nm(&self) -> Vector2<f64> {
        self.output.map_or(Vector2::zeros(), |o| o.torque_nm)
    }
}

/// The noise of what the law reads, from the estimate's standard deviations: e = R(θ)ᵀ(p_D −
/// p_M) − ζ_d moves with the position error and with the heading error times ‖p_D − p_M‖.
fn input_noise(e: &Estimate, target: &TargetState) -> InputNoise {
    let lever_m = (target.pos_m - Vector2::new(e.pose.x_m, e.pose.y_m)).norm();
    let sd = &e.std;
    InputNoise {
        tracking_error_m: (sd.pose[0].powi(2)
            + sd.pose[1].powi(2)
            + (lever_m * sd.pose[2]).powi(2))
        .sqrt(),
        wheel_speed_rad_s: sd.wheel_speed_rad_s.max(),
    }
}

/// A law with what feeds it.
#[derive(Debug)]
pub struct Controller {
    law: AnyLaw,
    sensing: Sensing,
    /// The torque commanded at the last instant, held over the period since [N·m].
    last_torque_nm: Vector2<f64>,
    /// Hand the laws the slip estimate (`estimator.slip_to_laws`).
    slip_to_laws: bool,
}

impl Clone for Sensing {
    fn clone(&self) -> Sensing {
        match self {
            Sensing::Direct(held) => Sensing::Direct(*held),
            Sensing::Estimated(e) => Sensing::Estimated(e.clone()),
        }
    }

    /// Into the same variant: the estimator's own storage is reused (no allocation).
    fn clone_from(&mut self, source: &Sensing) {
        match (self, source) {
            (Sensing::Estimated(d), Sensing::Estimated(s)) => d.clone_from(s),
            (d, s) => *d = s.clone(),
        }
    }
}

impl Clone for Controller {
    fn clone(&self) -> Controller {
        Controller {
            law: self.law.clone(),
            sensing: self.sensing.clone(),
            last_torque_nm: self.last_torque_nm,
            slip_to_laws: self.slip_to_laws,
        }
    }

    /// Copies `source` into this controller's own storage: between copies of one controller
    /// (the same law and sensing) nothing is allocated, so a face can keep a pending copy
    /// beside the committed one and step it at every control instant (the FMU's feedthrough).
    fn clone_from(&mut self, source: &Controller) {
        // Every field named: a new one does not compile until it is copied here.
        let Controller {
            law,
            sensing,
            last_torque_nm,
            slip_to_laws,
        } = source;
        copy_law(&mut self.law, law);
        self.sensing.clone_from(sensing);
        self.last_torque_nm = *last_torque_nm;
        self.slip_to_laws = *slip_to_laws;
    }
}

/// `dst = src.clone()` variant by variant: copies only the variant's bytes, not the whole
/// (largest-variant-sized) enum. (The laws' derived `clone_from` is `*self = src.clone()`:
/// a temporary of the variant's size, unless the optimizer elides it.)
fn copy_law(dst: &mut AnyLaw, src: &AnyLaw) {
    match (dst, src) {
        (AnyLaw::Ch4(d), AnyLaw::Ch4(s)) => d.clone_from(s),
        (AnyLaw::Ch3(d), AnyLaw::Ch3(s)) => d.clone_from(s),
        (AnyLaw::Ch2(d), AnyLaw::Ch2(s)) => d.clone_from(s),
        (AnyLaw::Baseline(d), AnyLaw::Baseline(s)) => d.clone_from(s),
        (d, s) => d.clone_from(s),
    }
}

impl Controller {
    /// `law` fed by the sensors directly: what every face did before sensor models (with exact
    /// sensors the law reads the plant's state).
    pub fn direct(law: AnyLaw) -> Controller {
        Controller {
            law,
            sensing: Sensing::Direct(HeldReadings::default()),
            last_torque_nm: Vector2::zeros(),
            slip_to_laws: false,
        }
    }

    /// `law` fed by the estimator `config` over `sensors`, for the robot the law believes in
    /// and its control period (`config` disabled: fed by the sensors directly).
    pub fn estimated(
        law: AnyLaw,
        config: &EstimatorConfig,
        sensors: &SensorsConfig,
        nominal: &RobotParams,
        control_period_s: f64,
    ) -> Controller {
        if !config.enabled {
            return Controller::direct(law);
        }
        let estimator = Estimator::new(config, sensors, nominal, control_period_s);
        Controller {
            law,
            sensing: Sensing::Estimated(Box::new(estimator)),
            last_torque_nm: Vector2::zeros(),
            slip_to_laws: config.slip_to_laws,
        }
    }

    /// One control instant: what the sensors deliver now, and the target's motion now. A
    /// non-finite input or torque is refused as [`Law::step_checked`] refuses it (the torque
    /// then held is zero).
    pub fn step(
        &mut self,
        frame: &SensorFrame,
        target: &TargetState,
    ) -> Result<ControllerStep, StepError> {
        let (measurement, estimate) = match &mut self.sensing {
            Sensing::Direct(held) => (held.update(frame), None),
            Sensing::Estimated(estimator) => {
                let e = estimator.step(&self.last_torque_nm, frame);
                (e.measurement(), Some(e))
            }
        };
        let input = ControlInput {
            measurement,
            target: *target,
            pose_rate: estimate.map(|e| PoseRate {
                velocity_m_s: e.velocity_m_s,
                yaw_rate_rad_s: e.yaw_rate_rad_s,
            }),
            noise: estimate.map(|e| input_noise(&e, target)),
            slip_m_s: estimate.filter(|_| self.slip_to_laws).map(|e| e.slip_m_s),
        };
        self.last_torque_nm = Vector2::zeros();
        if estimate.is_some_and(|e| !e.ready) {
            return Ok(ControllerStep {
                input,
                output: None,
                estimate,
            });
        }
        let out = self.law.step_checked(&input)?;
        self.last_torque_nm = out.torque_nm;
        Ok(ControllerStep {
            input,
            output: Some(out),
            estimate,
        })
    }

    /// The estimator, when one runs.
    pub fn estimator(&self) -> Option<&Estimator> {
        match &self.sensing {
            Sensing::Estimated(e) => Some(e),
            Sensing::Direct(_) => None,
        }
    }

    /// The law this controller runs.
    pub fn law(&self) -> &AnyLaw {
        &self.law
    }

    /// The law's adapted quantities now (Γ̂, ϒ̂, the network's weight norm: [`Adaptation`]).
    pub fn adaptation(&self) -> Adaptation {
        self.law.adaptation()
    }

    /// The law does not follow its last step by one period ([`Law::resume`]); the estimator
    /// keeps filtering through gaps, so it carries on, told that the drives held no torque
    /// over the gap (a face resumes after a hold, in which it commanded zero torque or a
    /// safe stop).
    pub fn resume(&mut self) {
        self.law.resume();
        self.last_torque_nm = Vector2::zeros();
    }

    /// After a stop (a safe stop, an e-stop, a fault recovery): the law starts again from its
    /// initial state, forgetting what it learned (adapted gains, integrators) from feedback
    /// that may have been garbage, or from a robot standing still while the target ran on; the
    /// estimator carries on as over any gap ([`Controller::resume`]): it tracks the robot, not
    /// the law, and resetting it would wait for a new pose.
    pub fn restart_law(&mut self) {
        self.law.reset();
        self.resume();
    }

    /// Back to the initial state, law and estimator.
    pub fn reset(&mut self) {
        self.law.reset();
        match &mut self.sensing {
            Sensing::Direct(held) => *held = HeldReadings::default(),
            Sensing::Estimated(e) => e.reset(),
        }
        self.last_torque_nm = Vector2::zeros();
    }

    /// Visits the law's state, then the estimator's, then the held torque.
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.law.visit_state(f);
        if let Sensing::Estimated(e) = &mut self.sensing {
            e.visit_state(f);
        }
        self.last_torque_nm.iter_mut().for_each(f);
    }
}
