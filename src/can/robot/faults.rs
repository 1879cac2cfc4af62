//! Faults the robot node can inject into its own frames, for the tests:
//! `KIND@START_MS+COUNT`, e.g. `drop-enc@5000+3` drops 3 cycles of both encoder frames from
//! t = 5 s, `bad-crc@…`, `stale-counter@…` (the counter does not advance), `silence@…`
//! (no sensor frame at all for COUNT cycles), `bad-length@…`, `out-of-range@…`, `drive-fault@…`
//! (the right drive faults: a CiA 402 EMCY and FAULT state, an ODrive axis error; the cause
//! stays for COUNT cycles, a reset takes only after it), `estop@…` (the commander's e-stop set
//! for COUNT cycles), `no-commander@…` (the commander's heartbeat silent for COUNT cycles), `no-target@…` (the planner's
//! target frames silent for COUNT cycles).

/// A fault the robot node injects (`--fault KIND@START_MS+COUNT`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// `drop-enc`: no drive feedback frame.
    DropEnc,
    /// `bad-crc`: feedback frames with a wrong CRC.
    BadCrc,
    /// `stale-counter`: the alive counter does not advance.
    StaleCounter,
    /// `silence`: the node sends nothing.
    Silence,
    /// `bad-length`: feedback frames too short.
    BadLength,
    /// `out-of-range`: a wheel speed beyond the DBC's range.
    OutOfRange,
    /// `drive-fault`: the right drive reports a fault.
    DriveFault,
    /// Every drive feedback frame sent twice (a drive answering another node's RTR poll, or
    /// a bridge that echoes): one cycle, not two.
    Repeat,
    /// The commander's e-stop set.
    EStop,
    /// The commander's heartbeat silent.
    NoCommander,
    /// The planner's target frames silent (with `--planner`).
    NoTarget,
}

/// One fault over a run of control cycles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaultPlan {
    /// What fault.
    pub kind: FaultKind,
    /// First affected control cycle.
    pub start: u64,
    /// How many cycles.
    pub count: u64,
}

/// A fault option that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FaultParseError {
    /// Not of the form `KIND@START_MS+COUNT` (the option).
    #[error("fault `{0}`: expected KIND@START_MS+COUNT")]
    Form(String),
    /// An unknown kind (the option, the kind).
    #[error("fault `{0}`: unknown kind `{1}`")]
    Kind(String, String),
}

impl FaultPlan {
    /// Parses `KIND@START_MS+COUNT`, the start turned into cycles of `period_us` \[µs\].
    pub fn parse(s: &str, period_us: u64) -> Result<FaultPlan, FaultParseError> {
        let err = || FaultParseError::Form(s.to_string());
        let (kind, rest) = s.split_once('@').ok_or_else(err)?;
        let (start, count) = rest.split_once('+').ok_or_else(err)?;
        let kind = match kind {
            "drop-enc" => FaultKind::DropEnc,
            "bad-crc" => FaultKind::BadCrc,
            "stale-counter" => FaultKind::StaleCounter,
            "silence" => FaultKind::Silence,
            "bad-length" => FaultKind::BadLength,
            "out-of-range" => FaultKind::OutOfRange,
            "drive-fault" => FaultKind::DriveFault,
            "repeat" => FaultKind::Repeat,
            "estop" => FaultKind::EStop,
            "no-commander" => FaultKind::NoCommander,
            "no-target" => FaultKind::NoTarget,
            _ => return Err(FaultParseError::Kind(s.to_string(), kind.to_string())),
        };
        let start_ms: u64 = start.parse().map_err(|_| err())?;
        Ok(FaultPlan {
            kind,
            start: start_ms.saturating_mul(1000) / period_us.max(1),
            count: count.parse().map_err(|_| err())?,
        })
    }

    /// Whether the fault is on in control cycle `cycle`.
    pub fn active(&self, cycle: u64) -> bool {
        cycle >= self.start && cycle < self.start + self.count
    }
}
