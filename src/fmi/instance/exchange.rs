//! Model exchange: what an instance of `WmrRobot` instantiated for it answers. The importer's
//! integrator owns time and the continuous states; the FMU gives the derivatives (the plant's
//! own right-hand side) and, in Event Mode, the next time event. The state machine is the
//! table of [`calls`](super::calls).

use super::robot::Robot;
use super::{AnyModel, Call, Fail, Instance, Mode};
use crate::fmi::variables::robot::state;

/// What an event update tells the importer (fmi2EventInfo, fmi3UpdateDiscreteStates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventInfo {
    /// The next time event \[s\], if there is one.
    pub next_event_time: Option<f64>,
}

/// The nominal magnitude of every state (m, rad, rad/s): what an integrator scales its
/// absolute tolerance by.
pub(crate) const NOMINAL: f64 = 1.0;

fn count(what: &str, n: usize, expected: usize) -> Result<(), Fail> {
    if n == expected {
        Ok(())
    } else {
        Err(Fail::error(format!(
            "{what}: {n} elements, the model has {expected}"
        )))
    }
}

impl Instance {
    /// The running robot, once `call` is allowed now.
    fn robot(&mut self, call: Call) -> Result<(&mut Robot, &[f64]), Fail> {
        self.require(call)?;
        match &mut self.model {
            AnyModel::Robot(s) => {
                s.core()?;
                Ok((s.core.as_mut().expect("just built"), &s.inputs))
            }
            AnyModel::Controller(_) => {
                Err(Fail::error("WmrController has no model-exchange interface"))
            }
        }
    }

    /// fmi2/fmi3EnterEventMode.
    pub fn enter_event_mode(&mut self) -> Result<(), Fail> {
        self.require(Call::EnterEventMode)?;
        self.mode = Mode::Event;
        Ok(())
    }

    /// The event update: the dynamics in force at the current time become the regime (the
    /// payload switches here); no discrete state needs another iteration.
    pub fn update_discrete_states(&mut self) -> Result<EventInfo, Fail> {
        let (robot, _) = self.robot(Call::UpdateDiscreteStates)?;
        let next_event_time = robot.update_discrete_states();
        let t = robot.plant_time();
        match next_event_time {
            Some(next) => self.log_event(&format!(
                "event update at t = {t:?} s, next time event at {next:?} s"
            )),
            None => self.log_event(&format!("event update at t = {t:?} s, no further event")),
        }
        Ok(EventInfo { next_event_time })
    }

    /// fmi2/fmi3EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), Fail> {
        self.require(Call::EnterContinuousTimeMode)?;
        self.mode = Mode::ContinuousTime;
        Ok(())
    }

    /// Nothing happens at the end of an integrator step (no step events, no termination).
    pub fn completed_integrator_step(&mut self) -> Result<(), Fail> {
        self.require(Call::CompletedIntegratorStep)
    }

    /// fmi2/fmi3SetTime: the plant to `t_s` \[s\].
    pub fn set_time(&mut self, t_s: f64) -> Result<(), Fail> {
        let (robot, _) = self.robot(Call::SetTime)?;
        if !t_s.is_finite() {
            return Err(Fail::error(format!(
                "time {t_s:?} is not finite: rejected, the time is unchanged"
            )));
        }
        robot.set_time(t_s);
        Ok(())
    }

    /// Sets all states at once; a non-finite value refuses all of them.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Fail> {
        let (robot, _) = self.robot(Call::SetContinuousStates)?;
        count("continuous states", x.len(), state::COUNT)?;
        if let Some((k, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Fail::error(format!(
                "continuous state {k} = {v:?} is not finite: rejected, the states are unchanged"
            )));
        }
        let mut states = [0.0; state::COUNT];
        states.copy_from_slice(x);
        robot.set_continuous_states(&states);
        Ok(())
    }

    /// fmi2/fmi3GetContinuousStates into `out`.
    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Result<(), Fail> {
        let (robot, _) = self.robot(Call::GetContinuousStates)?;
        count("continuous states", out.len(), state::COUNT)?;
        out.copy_from_slice(&robot.continuous_states());
        Ok(())
    }

    /// The derivatives at the current time, states and inputs; an error if one is not finite
    /// (never a NaN handed to the integrator).
    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Result<(), Fail> {
        let (robot, inputs) = self.robot(Call::GetDerivatives)?;
        count("derivatives", out.len(), state::COUNT)?;
        let dx = robot.derivatives(inputs);
        if let Some((k, v)) = dx.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Fail::error(format!(
                "the derivative of state {k} is {v:?} at t = {:?} s",
                robot.plant_time()
            )));
        }
        out.copy_from_slice(&dx);
        Ok(())
    }

    /// fmi2/fmi3GetNominalsOfContinuousStates into `out`.
    pub fn get_nominals(&mut self, out: &mut [f64]) -> Result<(), Fail> {
        self.require(Call::GetNominalsOfContinuousStates)?;
        count("nominals", out.len(), state::COUNT)?;
        out.fill(NOMINAL);
        Ok(())
    }

    /// The model has no event indicators (its events are all time events).
    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> Result<(), Fail> {
        self.require(Call::GetEventIndicators)?;
        count("event indicators", out.len(), 0)
    }

    /// (continuous states, event indicators)
    pub fn numbers(&mut self) -> Result<(usize, usize), Fail> {
        self.require(Call::GetNumberOf)?;
        Ok((state::COUNT, 0))
    }
}
