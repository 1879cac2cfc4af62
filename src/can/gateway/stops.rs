//! When the law restarts from its initial state after the drives were stopped, and what the
//! stops were.
//!
//! A stop is an episode: from the first period the gateway holds the drives once the law has
//! run (a safe stop on stale feedback, zero torque, the commander's quick stop, a bus fault) to
//! the law's next step. At that step the law restarts from its initial state after
//! - the commander's e-stop or its heartbeat lost (the operator stopped the robot),
//! - a drive fault (the drive was reset),
//! - a stop that lasted at least `restart_after_stop_ms` of bus time: the robot really stopped
//!   (or coasted without control) while the target ran on, so what the law adapted and
//!   integrated no longer describes it, and the feedback it last learned from may have been
//!   garbage (an input rejected, then stale).
//!
//! A shorter stop (a period or a few of stale feedback: an emulator's stall, a frame lost) keeps
//! what the law learned, and the law resumes over the gap (`Law::resume`): restarting it there
//! threw away its adaptation at every glitch (on the emulated vcan, hundreds of times a run).
//!
//! A stop's duration is the longer of the wall-clock time it took (over the bus's time scale)
//! and the control periods the drives' clock counted during it: on a live bus the two agree;
//! with a silent bus only the clock moves; with a robot node in lockstep (each period as fast
//! as the answers come) only the periods tell the robot's time.

use serde::Serialize;

use super::state::GatewayState;

/// The default of `restart_after_stop_ms`: 100 ms, 40 times the drives' feedback timeout
/// (2.5 ms), five times the commander's cycle. A hold that long is no stall of the feedback:
/// on the circle (0.6 m/s) the target has gone 6 cm on, and a CiA 402 quick stop brakes the
/// robot to a standstill in 200 ms.
pub const DEFAULT_RESTART_AFTER_STOP_MS: u32 = 100;

/// The stops of a run, as the gateway's report gives them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct StopCounts {
    /// Stop episodes after the law first ran (ended or under way).
    pub stops: u32,
    /// Ended stops that lasted at least `restart_after_stop_ms`.
    pub long_stops: u32,
    /// The longest ended stop [ms of bus time].
    pub longest_stop_ms: u64,
    /// Times the law restarted from its initial state.
    pub law_restarts: u32,
    /// Times the gateway entered the e-stop state (the commander's e-stop set).
    pub estops: u32,
    /// Times it entered `NoCommander` (the commander's heartbeat lost).
    pub commander_timeouts: u32,
    /// Times it entered `DriveFault`.
    pub drive_faults: u32,
    /// Times it entered `NoTarget` (a streamed target lost, or none yet).
    pub target_timeouts: u32,
}

impl StopCounts {
    /// The gateway entered `state`.
    pub(crate) fn entered(&mut self, state: GatewayState) {
        let c = match state {
            GatewayState::EStop => &mut self.estops,
            GatewayState::NoCommander => &mut self.commander_timeouts,
            GatewayState::DriveFault => &mut self.drive_faults,
            GatewayState::NoTarget => &mut self.target_timeouts,
            _ => return,
        };
        *c = c.saturating_add(1);
    }
}

/// What the law does at its first step after a stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AfterStop {
    /// No stop ended here.
    NoStop,
    /// It keeps what it learned and resumes over the gap.
    Resume,
    /// It starts again from its initial state.
    Restart,
}

/// Where a stop began.
#[derive(Debug, Clone, Copy)]
struct Since {
    wall_us: u64,
    step: u64,
}

/// The restart rule over the stops of a run.
#[derive(Debug, Clone)]
pub(crate) struct StopRule {
    /// The duration [µs of bus time] from which a stop restarts the law.
    restart_after_us: u64,
    scale: u64,
    /// One control period [µs of bus time].
    period_us: u64,
    since: Option<Since>,
    /// The stop under way ends in a restart whatever its duration.
    restart_due: bool,
    pub counts: StopCounts,
}

impl StopRule {
    /// `period_us`: the control period in bus time; `scale`: the bus's wall-clock slow-down.
    pub(crate) fn new(restart_after_ms: u32, period_us: u64, scale: u32) -> StopRule {
        StopRule {
            restart_after_us: u64::from(restart_after_ms) * 1000,
            scale: u64::from(scale.max(1)),
            period_us,
            since: None,
            restart_due: false,
            counts: StopCounts::default(),
        }
    }

    pub(crate) fn set_restart_after_ms(&mut self, ms: u32) {
        self.restart_after_us = u64::from(ms) * 1000;
    }

    /// The drives are held at `wall_us` (at control step `step`) after the law had run: a stop
    /// begins unless one is under way.
    pub(crate) fn hold(&mut self, wall_us: u64, step: u64) {
        if self.since.is_none() {
            self.since = Some(Since { wall_us, step });
            self.counts.stops = self.counts.stops.saturating_add(1);
        }
    }

    /// The stop under way ends in a restart (an e-stop, the commander lost, a drive fault).
    pub(crate) fn restart_due(&mut self) {
        self.restart_due = true;
    }

    /// How long the stop under way has lasted at `wall_us`, step `step` [µs of bus time].
    fn duration_us(&self, since: Since, wall_us: u64, step: u64) -> u64 {
        let clock = wall_us.saturating_sub(since.wall_us) / self.scale;
        let periods = step
            .saturating_sub(since.step)
            .saturating_mul(self.period_us);
        clock.max(periods)
    }

    /// The law steps at `wall_us`, step `step`: the stop under way (if any) ends, and says what
    /// the law does; `keep_learned`: it never restarts.
    pub(crate) fn law_runs(&mut self, wall_us: u64, step: u64, keep_learned: bool) -> AfterStop {
        let Some(since) = self.since.take() else {
            return AfterStop::NoStop;
        };
        let d_us = self.duration_us(since, wall_us, step);
        let long = d_us >= self.restart_after_us;
        let c = &mut self.counts;
        c.long_stops = c.long_stops.saturating_add(u32::from(long));
        c.longest_stop_ms = c.longest_stop_ms.max(d_us / 1000);
        let due = std::mem::take(&mut self.restart_due);
        if (due || long) && !keep_learned {
            c.law_restarts = c.law_restarts.saturating_add(1);
            AfterStop::Restart
        } else {
            AfterStop::Resume
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 ms periods, bus time 10×.
    fn rule() -> StopRule {
        StopRule::new(DEFAULT_RESTART_AFTER_STOP_MS, 1000, 10)
    }

    #[test]
    fn a_short_stop_resumes_and_a_long_one_restarts() {
        let mut r = rule();
        assert_eq!(r.law_runs(0, 0, false), AfterStop::NoStop);
        // 99 ms of bus time (990 ms of wall time at 10×, 99 periods): resumes.
        r.hold(1_000_000, 1000);
        r.hold(1_500_000, 1050);
        assert_eq!(r.law_runs(1_990_000, 1099, false), AfterStop::Resume);
        // 100 periods: restarts.
        r.hold(2_000_000, 2000);
        assert_eq!(r.law_runs(2_010_000, 2100, false), AfterStop::Restart);
        // 100 ms of wall time over the scale, the drives' clock silent: restarts.
        r.hold(3_000_000, 3000);
        assert_eq!(r.law_runs(4_000_000, 3000, false), AfterStop::Restart);
        assert_eq!(
            r.counts,
            StopCounts {
                stops: 3,
                long_stops: 2,
                longest_stop_ms: 100,
                law_restarts: 2,
                ..StopCounts::default()
            }
        );
    }

    #[test]
    fn an_estop_or_a_drive_fault_restarts_whatever_its_duration_unless_kept() {
        let mut r = rule();
        r.hold(1_000_000, 1000);
        r.restart_due();
        assert_eq!(r.law_runs(1_010_000, 1001, false), AfterStop::Restart);
        // The demand ends with its stop.
        r.hold(2_000_000, 2000);
        assert_eq!(r.law_runs(2_010_000, 2001, false), AfterStop::Resume);
        // Kept: never a restart, long or demanded.
        r.hold(3_000_000, 3000);
        r.restart_due();
        assert_eq!(r.law_runs(9_000_000, 9000, true), AfterStop::Resume);
        assert_eq!(r.law_runs(9_001_000, 9001, false), AfterStop::NoStop);
        assert_eq!(r.counts.law_restarts, 1);
        assert_eq!(r.counts.stops, 3);
    }

    #[test]
    fn zero_restarts_after_every_stop() {
        let mut r = StopRule::new(0, 1000, 1);
        r.hold(1000, 1);
        assert_eq!(r.law_runs(1000, 1, false), AfterStop::Restart);
    }
}
