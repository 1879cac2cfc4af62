//! The gateway's state, as its status frame carries it (`Status_State` in `can-dbc/wmr.dbc`):
//! apart from the core that sets it, for what counts its changes (the stops).

/// The status frame's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GatewayState {
    /// No feedback yet, or the drives are starting (not yet accepting torque).
    Init = 0,
    /// The law runs and its torques are sent.
    Run = 1,
    /// An input's frames stopped coming: the drives hold.
    Stale = 2,
    /// An input's frames fail their checks: the drives hold.
    Invalid = 3,
    /// The I/O layer reports a bus fault.
    BusFault = 4,
    /// An e-stop or the commander's timeout stopped the drives.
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
