//! The gateway's state, as its status frame carries it (`Status_State` in `can-dbc/wmr.dbc`):
//! apart from the core that sets it, for what counts its changes (the stops).

/// The status frame's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GatewayState {
    /// No feedback yet, or the drives are starting (not yet accepting torque).
    Init = 0,
    Run = 1,
    Stale = 2,
    Invalid = 3,
    BusFault = 4,
    Stopped = 5,
    /// A drive reports a fault (or its heartbeat is lost).
    DriveFault = 6,
    /// The commander's e-stop is set: the drives' quick stop.
    EStop = 7,
    /// The commander's heartbeat is lost (no valid `WMR_Commander` within its timeout): the
    /// drives' quick stop, as for an e-stop.
    NoCommander = 8,
    /// The planner's streamed target is lost (no valid sample within its timeout), or none
    /// came yet while everything else is ready: the drives' quick stop once the law has run.
    NoTarget = 9,
}
