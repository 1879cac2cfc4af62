//! The CiA 402 power drive system state machine: the statusword (0x6041) says where a drive
//! is, the controlword (0x6040) asks for a transition. Both sides live here: the master's
//! next controlword toward a wanted state, and the drive's next state for a controlword.

/// Controlword commands (CiA 402 table 4, bits 0–3 and 7).
pub(crate) mod cw {
    pub(crate) const SHUTDOWN: u16 = 0x0006;
    pub(crate) const SWITCH_ON: u16 = 0x0007;
    pub(crate) const ENABLE_OPERATION: u16 = 0x000F;
    pub(crate) const DISABLE_VOLTAGE: u16 = 0x0000;
    pub(crate) const QUICK_STOP: u16 = 0x0002;
    pub(crate) const FAULT_RESET: u16 = 0x0080;
}

/// The drive's states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    NotReadyToSwitchOn,
    SwitchOnDisabled,
    ReadyToSwitchOn,
    SwitchedOn,
    OperationEnabled,
    QuickStopActive,
    FaultReactionActive,
    Fault,
}

impl State {
    /// The state a statusword shows (bit masks of CiA 402 table 30); `None` for a pattern
    /// that is no state.
    pub fn of_statusword(sw: u16) -> Option<State> {
        let s = match (sw & 0x4F, sw & 0x6F) {
            (0x00, _) => State::NotReadyToSwitchOn,
            (0x40, _) => State::SwitchOnDisabled,
            (0x08, _) => State::Fault,
            (0x0F, _) => State::FaultReactionActive,
            (_, 0x21) => State::ReadyToSwitchOn,
            (_, 0x23) => State::SwitchedOn,
            (_, 0x27) => State::OperationEnabled,
            (_, 0x07) => State::QuickStopActive,
            _ => return None,
        };
        Some(s)
    }

    /// The statusword a drive in this state shows (bit 4 voltage enabled when switched on,
    /// bit 5 set unless quick stop is active, bit 9 remote).
    pub fn statusword(self) -> u16 {
        const REMOTE: u16 = 0x0200;
        REMOTE
            | match self {
                State::NotReadyToSwitchOn => 0x0000,
                State::SwitchOnDisabled => 0x0040,
                State::ReadyToSwitchOn => 0x0021,
                State::SwitchedOn => 0x0033,
                State::OperationEnabled => 0x0037,
                State::QuickStopActive => 0x0017,
                State::FaultReactionActive => 0x000F,
                State::Fault => 0x0008,
            }
    }

    /// The drive's next state for a controlword (a fault reset acts on its rising edge:
    /// `previous` is the controlword before).
    pub fn on_controlword(self, cw: u16, previous: u16) -> State {
        let is = |mask: u16, value: u16| cw & mask == value;
        let fault_reset = cw & cw::FAULT_RESET != 0 && previous & cw::FAULT_RESET == 0;
        match self {
            State::Fault if fault_reset => State::SwitchOnDisabled,
            State::Fault | State::FaultReactionActive | State::NotReadyToSwitchOn => self,
            // Disable voltage: bit 1 clear.
            _ if is(0x0002, 0x0000) => State::SwitchOnDisabled,
            // Quick stop: bits 1 set, 2 clear.
            State::OperationEnabled if is(0x0006, 0x0002) => State::QuickStopActive,
            State::ReadyToSwitchOn | State::SwitchedOn if is(0x0006, 0x0002) => {
                State::SwitchOnDisabled
            }
            State::QuickStopActive if is(0x008F, cw::ENABLE_OPERATION) => State::OperationEnabled,
            State::QuickStopActive => self,
            State::SwitchOnDisabled if is(0x0087, cw::SHUTDOWN) => State::ReadyToSwitchOn,
            State::ReadyToSwitchOn if is(0x008F, cw::SWITCH_ON) => State::SwitchedOn,
            State::ReadyToSwitchOn if is(0x008F, cw::ENABLE_OPERATION) => State::SwitchedOn,
            State::SwitchedOn if is(0x008F, cw::ENABLE_OPERATION) => State::OperationEnabled,
            State::SwitchedOn | State::OperationEnabled if is(0x0087, cw::SHUTDOWN) => {
                State::ReadyToSwitchOn
            }
            State::OperationEnabled if is(0x008F, cw::SWITCH_ON) => State::SwitchedOn,
            s => s,
        }
    }
}

/// The master's controlword that moves a drive in `state` toward operation enabled
/// (`enable`) or toward a standstill (quick stop from operation enabled, else hold).
/// `fault_reset_edge` alternates the fault reset bit so that a reset is a rising edge.
pub(crate) fn controlword_toward(
    state: Option<State>,
    enable: bool,
    fault_reset_edge: bool,
) -> u16 {
    match (state, enable) {
        (Some(State::Fault), _) => {
            if fault_reset_edge {
                cw::FAULT_RESET
            } else {
                cw::DISABLE_VOLTAGE
            }
        }
        (Some(State::OperationEnabled), false) => cw::QUICK_STOP,
        (Some(State::QuickStopActive), false) => cw::QUICK_STOP,
        (_, false) => cw::DISABLE_VOLTAGE,
        (Some(State::SwitchOnDisabled), true) => cw::SHUTDOWN,
        (Some(State::ReadyToSwitchOn), true) => cw::SWITCH_ON,
        (Some(State::SwitchedOn | State::OperationEnabled | State::QuickStopActive), true) => {
            cw::ENABLE_OPERATION
        }
        (_, true) => cw::DISABLE_VOLTAGE,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuswords_and_transitions_follow_cia_402() {
        for s in [
            State::NotReadyToSwitchOn,
            State::SwitchOnDisabled,
            State::ReadyToSwitchOn,
            State::SwitchedOn,
            State::OperationEnabled,
            State::QuickStopActive,
            State::FaultReactionActive,
            State::Fault,
        ] {
            assert_eq!(State::of_statusword(s.statusword()), Some(s), "{s:?}");
        }
        // The master's walk from switch on disabled to operation enabled.
        let mut s = State::SwitchOnDisabled;
        let mut prev = 0;
        for _ in 0..3 {
            let c = controlword_toward(Some(s), true, false);
            s = s.on_controlword(c, prev);
            prev = c;
        }
        assert_eq!(s, State::OperationEnabled);
        // Quick stop, and back (option code 6 keeps the drive in quick stop active).
        let q = controlword_toward(Some(s), false, false);
        assert_eq!(q, cw::QUICK_STOP);
        s = s.on_controlword(q, prev);
        assert_eq!(s, State::QuickStopActive);
        s = s.on_controlword(cw::ENABLE_OPERATION, q);
        assert_eq!(s, State::OperationEnabled);
        // A fault resets on a rising edge of bit 7 only.
        assert_eq!(
            State::Fault.on_controlword(cw::FAULT_RESET, cw::FAULT_RESET),
            State::Fault
        );
        assert_eq!(
            State::Fault.on_controlword(cw::FAULT_RESET, 0),
            State::SwitchOnDisabled
        );
    }
}
