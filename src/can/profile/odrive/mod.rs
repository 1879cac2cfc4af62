//! The `odrive` profile: ODrive's CANSimple (`can-dbc/odrive.dbc`, written from the protocol's
//! published facts). One axis per wheel, each its own node: arbitration id = node_id << 5 |
//! cmd_id. The drive sends Heartbeat (axis error, axis state) and Get_Encoder_Estimates (motor
//! position [rev], velocity [rev/s], IEEE float32) cyclically; the gateway sends
//! Set_Controller_Mode (torque control, passthrough), Set_Axis_State (closed loop; idle) and
//! Set_Input_Torque (motor torque [N·m], float32) once per control step, which also feeds the
//! drive's watchdog; Clear_Errors clears an axis error before arming again.
//!
//! Start-up: on an axis' first heartbeat, Clear_Errors if it reports an error, then torque
//! mode with passthrough input, then closed loop, repeated until its heartbeat says closed loop
//! without error. Fault: a heartbeat with an error or out of closed loop (the drive's watchdog,
//! an estop) is a drive fault: torque 0, idle, and after a pause Clear_Errors and arming again.
//! Stale feedback or stopping: torque 0, then idle. ODrive frames carry no CRC or counter: they
//! are guarded by their length, their DBC ranges (NaN included) and their timeouts.

pub mod sim;

use super::{Command, DriveRx, Health, Wheel, WheelConfig, WheelState, Wheels};
use crate::can::gateway::TxFrames;
use crate::can::gateway::supervision::{Freshness, Reject, RejectCounts};
use crate::can::protocol::{CodecError, MAX_SIGNALS, MessagePlan, Plan, PlanError, Values};
use crate::can::{CanId, Frame};

/// The project's ODrive DBC (node 0), built in.
pub const ODRIVE_DBC: &str = include_str!("../../../../can-dbc/odrive.dbc");

/// Axis states (ODrive's `AxisState`).
pub const AXIS_STATE_IDLE: u32 = 1;
pub const AXIS_STATE_CLOSED_LOOP: u32 = 8;
/// Controller modes.
pub const CONTROL_MODE_TORQUE: u32 = 1;
pub const INPUT_MODE_PASSTHROUGH: u32 = 1;
/// Axis error bits.
pub const ERROR_WATCHDOG_TIMER_EXPIRED: u32 = 0x0100_0000;
pub const ERROR_ESTOP_REQUESTED: u32 = 0x0200_0000;

/// The messages of one axis (node 0's, shifted to the axis' node) and their signals.
#[derive(Debug, Clone)]
pub struct AxisMessages {
    pub heartbeat: MessagePlan,
    pub estimates: MessagePlan,
    pub set_state: MessagePlan,
    pub set_mode: MessagePlan,
    pub set_torque: MessagePlan,
    pub clear_errors: MessagePlan,
    pub estop: MessagePlan,
}

/// Signal indices, the same for every axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OdriveSignals {
    pub axis_error: usize,
    pub axis_state: usize,
    pub pos: usize,
    pub vel: usize,
    pub requested_state: usize,
    pub control_mode: usize,
    pub input_mode: usize,
    pub input_torque: usize,
}

fn shifted(plan: &Plan, name: &str, node: u8) -> Result<MessagePlan, PlanError> {
    let mut m = plan.messages[plan.message(name)?].clone();
    let cmd = m.id.raw() & 0x1F;
    m.id = CanId::Standard((u16::from(node) << 5) | cmd as u16);
    Ok(m)
}

impl AxisMessages {
    /// Axis `node`'s messages in the ODrive plan (node ids 0..=63).
    pub fn new(plan: &Plan, node: u8) -> Result<AxisMessages, PlanError> {
        Ok(AxisMessages {
            heartbeat: shifted(plan, "Heartbeat", node)?,
            estimates: shifted(plan, "Get_Encoder_Estimates", node)?,
            set_state: shifted(plan, "Set_Axis_State", node)?,
            set_mode: shifted(plan, "Set_Controller_Mode", node)?,
            set_torque: shifted(plan, "Set_Input_Torque", node)?,
            clear_errors: shifted(plan, "Clear_Errors", node)?,
            estop: shifted(plan, "Estop", node)?,
        })
    }
}

impl OdriveSignals {
    pub fn new(plan: &Plan) -> Result<OdriveSignals, PlanError> {
        let sig = |m: &str, s: &str| plan.messages[plan.message(m)?].signal(s);
        Ok(OdriveSignals {
            axis_error: sig("Heartbeat", "Axis_Error")?,
            axis_state: sig("Heartbeat", "Axis_State")?,
            pos: sig("Get_Encoder_Estimates", "Pos_Estimate")?,
            vel: sig("Get_Encoder_Estimates", "Vel_Estimate")?,
            requested_state: sig("Set_Axis_State", "Axis_Requested_State")?,
            control_mode: sig("Set_Controller_Mode", "Control_Mode")?,
            input_mode: sig("Set_Controller_Mode", "Input_Mode")?,
            input_torque: sig("Set_Input_Torque", "Input_Torque")?,
        })
    }
}

/// The ODrive plan and both axes' messages, checked against the wheels' node ids.
pub fn axes(
    wheels: &Wheels,
) -> Result<(Plan, OdriveSignals, [AxisMessages; 2]), super::ProfileError> {
    let plan = Plan::from_dbc(ODRIVE_DBC)?;
    let sig = OdriveSignals::new(&plan)?;
    for w in Wheel::BOTH {
        if wheels.get(w).node_id > 63 {
            return Err(super::ProfileError::Wheel {
                wheel: w.name(),
                field: "node_id",
                reason: "an ODrive node id is 0..=63".into(),
            });
        }
    }
    if wheels.right.node_id == wheels.left.node_id {
        return Err(super::ProfileError::Setup(
            "both wheels have the same node_id".into(),
        ));
    }
    let axes = [
        AxisMessages::new(&plan, wheels.right.node_id)?,
        AxisMessages::new(&plan, wheels.left.node_id)?,
    ];
    Ok((plan, sig, axes))
}

/// Where the gateway is with one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// No heartbeat seen yet.
    Waiting,
    /// Commands sent; waiting for the heartbeat to say closed loop (resent every `retry_us`).
    Arming { sent_us: u64 },
    /// Closed loop, no error.
    Running,
    /// A fault: torque 0, idle; Clear_Errors and arming again after `retry_us`.
    Fault { since_us: u64 },
    /// Stopped on purpose (stale feedback, stopping): idle until asked for torque again.
    Stopped,
}

#[derive(Debug, Clone, Copy)]
struct Axis {
    phase: Phase,
    estimates: Freshness,
    heartbeat: Freshness,
    error: u32,
    state: u32,
    pos_rev: f64,
    vel_rev_s: f64,
    new: bool,
}

/// The gateway's side of two ODrive axes.
#[derive(Debug, Clone)]
pub struct OdriveDrives {
    sig: OdriveSignals,
    msgs: [AxisMessages; 2],
    wheels: Wheels,
    axis: [Axis; 2],
    retry_us: u64,
}

impl OdriveDrives {
    pub fn new(wheels: &Wheels, scale: u32) -> Result<OdriveDrives, super::ProfileError> {
        let (_, sig, msgs) = axes(wheels)?;
        let scale = u64::from(scale.max(1));
        let timeout = |m: &MessagePlan| u64::from(m.timeout_us.max(1)) * scale;
        let axis = |m: &AxisMessages| Axis {
            phase: Phase::Waiting,
            estimates: Freshness::new(timeout(&m.estimates)),
            heartbeat: Freshness::new(timeout(&m.heartbeat)),
            error: 0,
            state: 0,
            pos_rev: 0.0,
            vel_rev_s: 0.0,
            new: false,
        };
        Ok(OdriveDrives {
            sig,
            axis: [axis(&msgs[0]), axis(&msgs[1])],
            msgs,
            wheels: *wheels,
            // Half a second between arming attempts (a drive takes a moment to arm).
            retry_us: 500_000 * scale,
        })
    }

    pub fn rx_ids(&self, out: &mut Vec<CanId>) {
        for m in &self.msgs {
            out.push(m.heartbeat.id);
            out.push(m.estimates.id);
        }
    }

    pub fn on_frame(
        &mut self,
        t_us: u64,
        f: &Frame,
        counts: &mut RejectCounts,
        out: &mut TxFrames,
    ) -> DriveRx {
        let mut v: Values = [0.0; MAX_SIGNALS];
        for w in Wheel::BOTH {
            let (m, a) = (&self.msgs[w.index()], &mut self.axis[w.index()]);
            if f.id == m.heartbeat.id {
                if m.heartbeat.decode(f.bytes(), &mut v).is_err() {
                    counts.add(Reject::Length);
                    a.heartbeat.rejected();
                    return DriveRx::Rejected(w);
                }
                a.heartbeat.valid(t_us);
                a.error = v[self.sig.axis_error] as u32;
                a.state = v[self.sig.axis_state] as u32;
                // Act on what it says now (armed, or a fault), not at the next tick.
                let _ = self.step(w, t_us, out);
                return DriveRx::Consumed;
            }
            if f.id == m.estimates.id {
                let verdict = match m.estimates.decode(f.bytes(), &mut v) {
                    Err(_) => Err(Reject::Length),
                    Ok(()) if m.estimates.out_of_range(&v).is_some() => Err(Reject::Range),
                    Ok(()) => Ok(()),
                };
                return match verdict {
                    Ok(()) => {
                        a.estimates.valid(t_us);
                        a.pos_rev = v[self.sig.pos];
                        a.vel_rev_s = v[self.sig.vel];
                        a.new = true;
                        DriveRx::Feedback(w)
                    }
                    Err(r) => {
                        counts.add(r);
                        a.estimates.rejected();
                        DriveRx::Rejected(w)
                    }
                };
            }
        }
        DriveRx::NotMine
    }

    fn push(m: &MessagePlan, v: &Values, out: &mut TxFrames) -> Result<(), CodecError> {
        out.push(m.encode_saturated(v, 0)?);
        Ok(())
    }

    /// Torque mode with passthrough input, then closed loop (after Clear_Errors if needed).
    fn arm(&self, w: Wheel, out: &mut TxFrames) -> Result<(), CodecError> {
        let (m, a, s) = (&self.msgs[w.index()], &self.axis[w.index()], self.sig);
        let mut v: Values = [0.0; MAX_SIGNALS];
        if a.error != 0 {
            Self::push(&m.clear_errors, &v, out)?;
        }
        v[s.control_mode] = f64::from(CONTROL_MODE_TORQUE);
        v[s.input_mode] = f64::from(INPUT_MODE_PASSTHROUGH);
        Self::push(&m.set_mode, &v, out)?;
        let mut v: Values = [0.0; MAX_SIGNALS];
        v[s.requested_state] = f64::from(AXIS_STATE_CLOSED_LOOP);
        Self::push(&m.set_state, &v, out)
    }

    fn idle(&self, w: Wheel, out: &mut TxFrames) -> Result<(), CodecError> {
        let mut v: Values = [0.0; MAX_SIGNALS];
        v[self.sig.requested_state] = f64::from(AXIS_STATE_IDLE);
        Self::push(&self.msgs[w.index()].set_state, &v, out)
    }

    fn healthy(a: &Axis) -> bool {
        a.error == 0 && a.state == AXIS_STATE_CLOSED_LOOP
    }

    /// Each axis' start-up and supervision, every control period.
    pub fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) -> Result<(), CodecError> {
        for w in Wheel::BOTH {
            self.step(w, now_us, out)?;
        }
        Ok(())
    }

    /// One axis' next phase from what its heartbeat says at `now_us`.
    fn step(&mut self, w: Wheel, now_us: u64, out: &mut TxFrames) -> Result<(), CodecError> {
        {
            let a = self.axis[w.index()];
            let seen = !a.heartbeat.stale(now_us);
            let phase = match a.phase {
                Phase::Waiting if seen => {
                    self.arm(w, out)?;
                    Phase::Arming { sent_us: now_us }
                }
                Phase::Arming { .. } if seen && Self::healthy(&a) => Phase::Running,
                Phase::Arming { sent_us } if now_us.saturating_sub(sent_us) >= self.retry_us => {
                    Phase::Waiting
                }
                Phase::Running if !Self::healthy(&a) => {
                    self.idle(w, out)?;
                    Phase::Fault { since_us: now_us }
                }
                Phase::Fault { since_us } if now_us.saturating_sub(since_us) >= self.retry_us => {
                    Phase::Waiting
                }
                p => p,
            };
            self.axis[w.index()].phase = phase;
        }
        Ok(())
    }

    pub fn health(&self, now_us: u64) -> Health {
        let mut h = Health {
            ready: true,
            ..Health::default()
        };
        for w in Wheel::BOTH {
            let a = &self.axis[w.index()];
            if a.estimates.stale(now_us) || a.heartbeat.stale(now_us) {
                h.stale |= w.bit();
            }
            if a.estimates.invalid() || a.heartbeat.invalid() {
                h.invalid |= w.bit();
            }
            if matches!(a.phase, Phase::Fault { .. }) || (a.phase == Phase::Running && a.error != 0)
            {
                h.fault |= w.bit();
            }
            h.ready &= a.phase == Phase::Running;
        }
        h
    }

    /// Both axes' estimates of a new cycle (the protocol carries no counter: one period each).
    pub fn take_cycle(&mut self) -> Option<u64> {
        if !(self.axis[0].new && self.axis[1].new) {
            return None;
        }
        self.axis[0].new = false;
        self.axis[1].new = false;
        Some(1)
    }

    pub fn wheels(&self) -> [WheelState; 2] {
        Wheel::BOTH.map(|w| {
            let (c, a) = (self.wheels.get(w), &self.axis[w.index()]);
            WheelState {
                angle_rad: c.wheel_angle_rad(a.pos_rev),
                speed_rad_s: c.wheel_speed_rad_s(a.vel_rev_s),
            }
        })
    }

    fn torque(&self, w: Wheel, motor_nm: f64, out: &mut TxFrames) -> Result<(), CodecError> {
        let mut v: Values = [0.0; MAX_SIGNALS];
        v[self.sig.input_torque] = motor_nm;
        Self::push(&self.msgs[w.index()].set_torque, &v, out)
    }

    /// Run: each wheel's torque as motor torque (saturated into the DBC range); zero: torque 0
    /// (which still feeds the watchdog); stop: torque 0, then idle, once.
    pub fn command(&mut self, cmd: Command, out: &mut TxFrames) -> Result<(), CodecError> {
        for w in Wheel::BOTH {
            let c: &WheelConfig = self.wheels.get(w);
            let motor = match cmd {
                Command::Run(t) => c.motor_torque_nm(t[w.index()]),
                Command::Zero | Command::Stop => 0.0,
            };
            self.torque(w, motor, out)?;
            let phase = self.axis[w.index()].phase;
            match (cmd, phase) {
                (Command::Stop, Phase::Arming { .. } | Phase::Running) => {
                    self.idle(w, out)?;
                    self.axis[w.index()].phase = Phase::Stopped;
                }
                (Command::Stop, Phase::Waiting) => self.axis[w.index()].phase = Phase::Stopped,
                (Command::Zero | Command::Run(_), Phase::Stopped) => {
                    self.axis[w.index()].phase = Phase::Waiting;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The wheel torques [N·m] two Set_Input_Torque frames carry (for replay).
    pub fn run_torques(&self, frames: &[Frame]) -> Option<[f64; 2]> {
        let mut t = [None; 2];
        let mut v: Values = [0.0; MAX_SIGNALS];
        for f in frames {
            for w in Wheel::BOTH {
                let m = &self.msgs[w.index()].set_torque;
                if f.id == m.id && m.decode(f.bytes(), &mut v).is_ok() {
                    t[w.index()] =
                        Some(self.wheels.get(w).wheel_torque_nm(v[self.sig.input_torque]));
                }
            }
        }
        super::run_pair(t)
    }

    pub fn resync(&mut self) {
        for a in &mut self.axis {
            a.estimates.forget();
            a.heartbeat.forget();
            a.new = false;
        }
    }
}
