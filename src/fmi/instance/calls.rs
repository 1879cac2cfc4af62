//! Which FMI call is allowed in which mode: one table for every function that touches an
//! instance, FMI 2.0 and FMI 3.0, co-simulation and model exchange side by side (as
//! Reference-FMUs' `MASK_` table), read by [`Instance::require`](super::Instance::require).
//! The modes are those of the state machines of co-simulation (FMI 2.0.4 §4.2.4, FMI 3.0.2
//! §2.3 and §4.2.4) and model exchange (FMI 2.0.4 §3.2.3, FMI 3.0.2 §3.2).
//!
//! Where a call also depends on the variable (a fixed parameter may be set only before
//! initialization ends, an output never), [`Slot`](super::Slot) checks that afterwards.

use super::Mode;
use crate::fmi::identity::{FmiVersion, Interface};

/// A set of modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Modes(u8);

impl Modes {
    const fn of(modes: &[Mode]) -> Modes {
        let mut bits = 0u8;
        let mut i = 0;
        while i < modes.len() {
            bits |= 1 << modes[i] as u8;
            i += 1;
        }
        Modes(bits)
    }

    pub fn contains(self, mode: Mode) -> bool {
        self.0 & (1 << mode as u8) != 0
    }

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

use Mode::{
    ContinuousTime as Cont, Event, Initialization as Init, Instantiated as Inst, Step,
    Terminated as Term,
};

const NONE: Modes = Modes::of(&[]);
/// Every mode of co-simulation, of model exchange.
const ANY_CS: Modes = Modes::of(&[Inst, Init, Step, Term]);
const ANY_ME: Modes = Modes::of(&[Inst, Init, Event, Cont, Term]);

/// The FMI functions an instance answers, by what they do (one row per function or family).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    /// fmi2SetupExperiment.
    SetupExperiment,
    /// fmi2/fmi3EnterInitializationMode.
    EnterInitializationMode,
    /// fmi2/fmi3ExitInitializationMode.
    ExitInitializationMode,
    /// fmi2/fmi3Terminate.
    Terminate,
    /// fmi2/fmi3DoStep.
    DoStep,
    /// fmi2Get{Real,Integer,Boolean,String}, fmi3Get{Float64,Int32,Int64,Boolean,String}.
    GetValues,
    /// The setters; which variables a mode admits is the variable's rule.
    SetValues,
    /// fmi2GetRealStatus and its siblings (FMI 2.0 co-simulation only).
    GetStatus,
    /// Model exchange from here on.
    EnterEventMode,
    /// fmi2NewDiscreteStates, fmi3UpdateDiscreteStates.
    UpdateDiscreteStates,
    /// fmi2/fmi3EnterContinuousTimeMode.
    EnterContinuousTimeMode,
    /// fmi2/fmi3CompletedIntegratorStep.
    CompletedIntegratorStep,
    /// fmi2/fmi3SetTime.
    SetTime,
    /// fmi2/fmi3SetContinuousStates.
    SetContinuousStates,
    /// fmi2GetDerivatives, fmi3GetContinuousStateDerivatives.
    GetDerivatives,
    /// fmi2/fmi3GetEventIndicators.
    GetEventIndicators,
    /// fmi2/fmi3GetContinuousStates.
    GetContinuousStates,
    /// fmi2/fmi3GetNominalsOfContinuousStates.
    GetNominalsOfContinuousStates,
    /// fmi3GetNumberOfContinuousStates, fmi3GetNumberOfEventIndicators.
    GetNumberOf,
}

impl Call {
    /// The name without the version prefix, as messages print it.
    pub fn name(self) -> &'static str {
        match self {
            Call::SetupExperiment => "SetupExperiment",
            Call::EnterInitializationMode => "EnterInitializationMode",
            Call::ExitInitializationMode => "ExitInitializationMode",
            Call::Terminate => "Terminate",
            Call::DoStep => "DoStep",
            Call::GetValues => "Get",
            Call::SetValues => "Set",
            Call::GetStatus => "GetStatus",
            Call::EnterEventMode => "EnterEventMode",
            Call::UpdateDiscreteStates => "NewDiscreteStates / UpdateDiscreteStates",
            Call::EnterContinuousTimeMode => "EnterContinuousTimeMode",
            Call::CompletedIntegratorStep => "CompletedIntegratorStep",
            Call::SetTime => "SetTime",
            Call::SetContinuousStates => "SetContinuousStates",
            Call::GetDerivatives => "GetDerivatives / GetContinuousStateDerivatives",
            Call::GetEventIndicators => "GetEventIndicators",
            Call::GetContinuousStates => "GetContinuousStates",
            Call::GetNominalsOfContinuousStates => "GetNominalsOfContinuousStates",
            Call::GetNumberOf => "GetNumberOf…",
        }
    }

    /// The modes in which FMI `version` allows this call to an instance of `interface`;
    /// empty: the call is not one of that interface's. Reset, FreeInstance, SetDebugLogging
    /// and the FMU-state functions are allowed in every mode and have no row.
    pub fn allowed(self, version: FmiVersion, interface: Interface) -> Modes {
        match interface {
            Interface::CoSimulation => self.co_simulation(version),
            Interface::ModelExchange => self.model_exchange(version),
        }
    }

    fn co_simulation(self, version: FmiVersion) -> Modes {
        use FmiVersion::{Fmi2, Fmi3};
        match (self, version) {
            (Call::SetupExperiment, Fmi2) => Modes::of(&[Inst]),
            (Call::SetupExperiment, Fmi3) => NONE,
            (Call::EnterInitializationMode, _) => Modes::of(&[Inst]),
            (Call::ExitInitializationMode, _) => Modes::of(&[Init]),
            // FMI 2.0: stepComplete (and stepFailed/stepCanceled, which these FMUs never
            // enter); FMI 3.0: Step Mode. Not in Initialization Mode.
            (Call::Terminate, _) => Modes::of(&[Step]),
            (Call::DoStep, _) => Modes::of(&[Step]),
            // FMI 2.0 has no getter in the instantiated state; FMI 3.0 gives start values.
            (Call::GetValues, Fmi2) => Modes::of(&[Init, Step, Term]),
            (Call::GetValues, Fmi3) => ANY_CS,
            (Call::SetValues, _) => Modes::of(&[Inst, Init, Step]),
            (Call::GetStatus, Fmi2) => Modes::of(&[Step, Term]),
            (Call::GetStatus, Fmi3) => NONE,
            // hasEventMode="false", and the rest is model exchange's.
            _ => NONE,
        }
    }

    fn model_exchange(self, version: FmiVersion) -> Modes {
        use FmiVersion::{Fmi2, Fmi3};
        match (self, version) {
            (Call::SetupExperiment, Fmi2) => Modes::of(&[Inst]),
            (Call::SetupExperiment, Fmi3) => NONE,
            (Call::EnterInitializationMode, _) => Modes::of(&[Inst]),
            // Initialization ends in Event Mode.
            (Call::ExitInitializationMode, _) => Modes::of(&[Init]),
            (Call::Terminate, _) => Modes::of(&[Event, Cont]),
            (Call::DoStep | Call::GetStatus, _) => NONE,
            (Call::GetValues, Fmi2) => Modes::of(&[Init, Event, Cont, Term]),
            (Call::GetValues, Fmi3) => ANY_ME,
            // Continuous inputs also in Continuous-Time Mode (a parameter's rule is its own).
            (Call::SetValues, _) => Modes::of(&[Inst, Init, Event, Cont]),
            // FMI 2.0 also lets Event Mode re-enter it (a no-op); FMI 3.0 does not.
            (Call::EnterEventMode, Fmi2) => Modes::of(&[Event, Cont]),
            (Call::EnterEventMode, Fmi3) => Modes::of(&[Cont]),
            (Call::UpdateDiscreteStates | Call::EnterContinuousTimeMode, _) => Modes::of(&[Event]),
            (Call::CompletedIntegratorStep | Call::SetContinuousStates, _) => Modes::of(&[Cont]),
            (Call::SetTime, _) => Modes::of(&[Event, Cont]),
            (Call::GetDerivatives, Fmi2) => Modes::of(&[Event, Cont, Term]),
            (Call::GetNominalsOfContinuousStates, Fmi2) => Modes::of(&[Inst, Event, Cont, Term]),
            (
                Call::GetDerivatives
                | Call::GetEventIndicators
                | Call::GetContinuousStates
                | Call::GetNominalsOfContinuousStates,
                _,
            ) => Modes::of(&[Init, Event, Cont, Term]),
            (Call::GetNumberOf, Fmi2) => NONE,
            (Call::GetNumberOf, Fmi3) => ANY_ME,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use FmiVersion::{Fmi2, Fmi3};
    use Interface::{CoSimulation as Cs, ModelExchange as Me};

    #[test]
    fn terminate_is_refused_in_initialization_mode_in_both_versions() {
        for v in [Fmi2, Fmi3] {
            for i in [Cs, Me] {
                assert!(!Call::Terminate.allowed(v, i).contains(Init));
            }
            assert!(Call::Terminate.allowed(v, Cs).contains(Step));
            assert!(Call::Terminate.allowed(v, Me).contains(Cont));
        }
        assert!(!Call::GetValues.allowed(Fmi2, Cs).contains(Inst));
        assert!(Call::GetValues.allowed(Fmi3, Cs).contains(Inst));
    }

    #[test]
    fn each_interface_has_its_own_calls() {
        for v in [Fmi2, Fmi3] {
            assert!(Call::DoStep.allowed(v, Me).is_empty());
            for call in [
                Call::EnterEventMode,
                Call::UpdateDiscreteStates,
                Call::EnterContinuousTimeMode,
                Call::CompletedIntegratorStep,
                Call::SetTime,
                Call::SetContinuousStates,
                Call::GetDerivatives,
                Call::GetEventIndicators,
                Call::GetContinuousStates,
                Call::GetNominalsOfContinuousStates,
                Call::GetNumberOf,
            ] {
                assert!(call.allowed(v, Cs).is_empty(), "{call:?}");
            }
            // States are set only in Continuous-Time Mode, the time also at events.
            assert_eq!(Call::SetContinuousStates.allowed(v, Me), Modes::of(&[Cont]));
            assert!(Call::SetTime.allowed(v, Me).contains(Event));
            assert!(Call::SetValues.allowed(v, Me).contains(Cont));
            assert!(!Call::SetValues.allowed(v, Cs).contains(Event));
        }
    }
}
