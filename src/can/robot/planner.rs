//! The robot node as the bus's planner (`wmr robot --planner`): the scenario's target streamed
//! as `WMR_Target` and `WMR_TargetMotion` at the DBC's cycle, each pair for the robot's instant
//! (age 0), so that a gateway with `target = "bus"` follows the scenario's target without
//! knowing it. Beyond what the scenario's target asks, it is a planner as any: frames at its
//! rate, nothing of the control rate.

use crate::can::TxFrames;
use crate::can::mapping::TargetSignals;
use crate::can::protocol::{CodecError, MAX_SIGNALS, Plan, PlanError};
use crate::model::Trajectory;

/// The two messages and their signals, resolved once, and the stream's state.
#[derive(Debug, Clone)]
pub(crate) struct Planner {
    target: Trajectory,
    sig: TargetSignals,
    /// A pair every `every` control periods.
    every: u64,
    counter: u8,
}

impl Planner {
    pub(crate) fn new(plan: &Plan, target: Trajectory) -> Result<Planner, PlanError> {
        let sig = TargetSignals::new(plan)?;
        let every =
            u64::from(plan.messages[sig.target_msg].cycle_us) / plan.control_period_us().max(1);
        Ok(Planner {
            target,
            sig,
            every: every.max(1),
            counter: 0,
        })
    }

    /// At the node's cycle `k` (its time `t_s`): the pair, when due.
    pub(crate) fn stream(
        &mut self,
        plan: &Plan,
        k: u64,
        t_s: f64,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        if !k.is_multiple_of(self.every) {
            return Ok(());
        }
        let d = self.target.at(t_s);
        let s = self.sig;
        let mut pos = [0.0; MAX_SIGNALS];
        (pos[s.x], pos[s.y]) = (d.pos_m.x, d.pos_m.y);
        let mut rates = [0.0; MAX_SIGNALS];
        (rates[s.vx], rates[s.vy]) = (d.vel_m_s.x, d.vel_m_s.y);
        (rates[s.ax], rates[s.ay]) = (d.acc_m_s2.x, d.acc_m_s2.y);
        for (msg, mut v) in [(s.target_msg, pos), (s.motion_msg, rates)] {
            let m = &plan.messages[msg];
            m.saturate(&mut v);
            out.push(m.encode(&v, self.counter)?);
        }
        self.counter = (self.counter + 1) & 0x0F;
        Ok(())
    }
}
