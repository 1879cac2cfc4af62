//! Which FMI call is allowed in which mode: one table for every function that touches an
//! instance, FMI 2.0 and FMI 3.0 side by side (as Reference-FMUs' `MASK_` table), read by
//! [`Instance::require`](super::Instance::require). The modes are those of the
//! co-simulation state machines (FMI 2.0.4 §4.2.4, FMI 3.0.2 §2.3 and §4.2.4).
//!
//! Where a call also depends on the variable (a fixed parameter may be set only before
//! initialization ends, an output never), [`Slot`](super::Slot) checks that afterwards.

use super::Mode;
use crate::fmi::identity::FmiVersion;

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
}

use Mode::{Initialization as Init, Instantiated as Inst, Step, Terminated as Term};

const ANY: Modes = Modes::of(&[Inst, Init, Step, Term]);

/// The FMI functions an instance answers, by what they do (one row per function or family).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    DoStep,
    /// fmi2Get{Real,Integer,Boolean,String}, fmi3Get{Float64,Int32,Int64,Boolean,String}.
    GetValues,
    /// The setters; which variables a mode admits is the variable's rule.
    SetValues,
    /// fmi2GetRealStatus and its siblings (FMI 2.0 only).
    GetStatus,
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
        }
    }

    /// The modes in which FMI `version` allows this call. Reset, FreeInstance,
    /// SetDebugLogging and the FMU-state functions are allowed in every mode and have no row.
    pub fn allowed(self, version: FmiVersion) -> Modes {
        use FmiVersion::{Fmi2, Fmi3};
        match (self, version) {
            (Call::SetupExperiment, Fmi2) => Modes::of(&[Inst]),
            (Call::SetupExperiment, Fmi3) => Modes::of(&[]),
            (Call::EnterInitializationMode, _) => Modes::of(&[Inst]),
            (Call::ExitInitializationMode, _) => Modes::of(&[Init]),
            // FMI 2.0: stepComplete (and stepFailed/stepCanceled, which these FMUs never
            // enter); FMI 3.0: Step Mode. Not in Initialization Mode.
            (Call::Terminate, _) => Modes::of(&[Step]),
            (Call::DoStep, _) => Modes::of(&[Step]),
            // FMI 2.0 has no getter in the instantiated state; FMI 3.0 gives start values.
            (Call::GetValues, Fmi2) => Modes::of(&[Init, Step, Term]),
            (Call::GetValues, Fmi3) => ANY,
            (Call::SetValues, _) => Modes::of(&[Inst, Init, Step]),
            (Call::GetStatus, Fmi2) => Modes::of(&[Step, Term]),
            (Call::GetStatus, Fmi3) => Modes::of(&[]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terminate_is_refused_in_initialization_mode_in_both_versions() {
        for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
            assert!(!Call::Terminate.allowed(v).contains(Mode::Initialization));
            assert!(Call::Terminate.allowed(v).contains(Mode::Step));
        }
        assert!(
            !Call::GetValues
                .allowed(FmiVersion::Fmi2)
                .contains(Mode::Instantiated)
        );
        assert!(
            Call::GetValues
                .allowed(FmiVersion::Fmi3)
                .contains(Mode::Instantiated)
        );
    }
}
