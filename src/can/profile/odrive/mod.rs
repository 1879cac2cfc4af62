//! The `odrive` profile: ODrive's CANSimple (`can-dbc/odrive.dbc`, written from the protocol's
//! published facts). One axis per wheel, each its own node: arbitration id = node_id << 5 |
//! cmd_id. The drive sends Heartbeat (axis error, axis state) and Get_Encoder_Estimates (motor
//! position \[rev\], velocity [rev/s], IEEE float32) cyclically; the gateway sends
//! Set_Controller_Mode (torque control, passthrough), Set_Axis_State (closed loop; idle) and
//! Set_Input_Torque (motor torque [N·m], float32) once per control step, which also feeds the
//! drive's watchdog; Clear_Errors clears an axis error before arming again.
//!
//! Start-up: on an axis' first heartbeat, Clear_Errors if it reports an error, then torque
//! mode with passthrough input, then closed loop, repeated until its heartbeat says closed loop
//! without error. Fault: a heartbeat with an error or out of closed loop (the drive's watchdog,
//! an estop) is a drive fault: torque 0, idle, and after a pause Clear_Errors and arming again.
//! Stale feedback or stopping: torque 0, then idle.
//!
//! E-stop (the commander's e-stop, or its heartbeat lost): `Estop` (cmd 0x002), not
//! Set_Axis_State IDLE. An integrator expects an emergency stop to latch: ODrive's Estop
//! disarms the axis with ESTOP_REQUESTED, which stays until Clear_Errors, so no other node's
//! Set_Axis_State (nor a stray one) re-arms the motor while the e-stop holds; IDLE is an
//! ordinary state any master may leave. Both disarm the motor (it coasts: ODrive has no
//! braking reaction to either). The Estop is resent on each heartbeat that does not show
//! ESTOP_REQUESTED yet. Release: the normal start-up path (Clear_Errors, since the axis
//! reports the latched error, then torque mode and closed loop).
//!
//! Limits: with `velocity_limit_rev_s` and `torque_limit_nm` in the wheel's config,
//! `Set_Limits` (cmd 0x00F: velocity limit [rev/s], current limit \[A\] = torque limit over
//! `torque_constant_nm_per_a`) goes out before each arming. `Get_Bus_Voltage_Current` (0x017)
//! and `Get_Torques` (0x01C), when a drive sends them, are decoded and kept for the report.
//! ODrive frames carry no CRC or counter: they
//! are guarded by their length, their DBC ranges (NaN included) and their timeouts.
//!
//! Cycles: an axis sends its estimates every `encoder_msg_rate_ms` (the DBC's cycle of
//! Get_Encoder_Estimates, 1 ms), and a cycle is both axes' new estimates. An estimate received
//! less than half that cycle after the axis' last new one is a repeat (an answer to another
//! node's RTR poll, a bridge's echo): counted as [`Reject::Repeated`], its values not taken, no
//! cycle. Half the cycle is the one threshold that keeps a drive's jitter (below half a cycle)
//! from swallowing a cyclic estimate and one extra estimate per cycle, wherever it falls, from
//! making a second cycle (before half a cycle it is the repeat, after it the next cyclic one
//! is). The threshold is the DBC's, not stretched by `--time-scale`: a slowed bus only makes it
//! more lenient, and the robot node in lockstep sends its cycles no faster than real time.

use super::drive_profile::{increments_lsb, load_beside_sensors};
use super::wheel::OdriveLimits;
use super::{
    Command, DriveProfile, DriveRx, DriveSetup, DriveStatus, Health, PositionLsb, ProfileError,
    ProfileSetup, Wheel, WheelConfig, WheelState, Wheels,
};
use crate::can::protocol::{
    BusLoad, BusLoadRow, CodecError, MAX_SIGNALS, MessagePlan, Plan, PlanError, Values,
};
use crate::can::supervision::{Freshness, Reject, RejectCounts};
use crate::can::{CanId, Frame, TxFrames};

/// The project's ODrive DBC (node 0), built in.
pub const ODRIVE_DBC: &str = include_str!("../../../../can-dbc/odrive.dbc");

/// Axis states (ODrive's `AxisState`).
pub const AXIS_STATE_IDLE: u32 = 1;
/// Closed-loop control.
pub const AXIS_STATE_CLOSED_LOOP: u32 = 8;
/// Controller modes.
pub const CONTROL_MODE_TORQUE: u32 = 1;
/// Input mode: passthrough.
pub const INPUT_MODE_PASSTHROUGH: u32 = 1;
/// Axis error bits.
pub const ERROR_WATCHDOG_TIMER_EXPIRED: u32 = 0x0100_0000;
/// An e-stop was requested.
pub const ERROR_ESTOP_REQUESTED: u32 = 0x0200_0000;

/// The messages of one axis (node 0's, shifted to the axis' node) and their signals.
#[derive(Debug, Clone)]
pub struct AxisMessages {
    /// `Heartbeat`.
    pub heartbeat: MessagePlan,
    /// `Get_Encoder_Estimates`.
    pub estimates: MessagePlan,
    /// `Set_Axis_State`.
    pub set_state: MessagePlan,
    /// `Set_Controller_Mode`.
    pub set_mode: MessagePlan,
    /// `Set_Input_Torque`.
    pub set_torque: MessagePlan,
    /// `Clear_Errors`.
    pub clear_errors: MessagePlan,
    /// `Estop`.
    pub estop: MessagePlan,
    /// `Set_Limits`.
    pub set_limits: MessagePlan,
    /// `Get_Bus_Voltage_Current`.
    pub bus: MessagePlan,
    /// `Get_Torques`.
    pub torques: MessagePlan,
}

/// Signal indices, the same for every axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OdriveSignals {
    /// `Heartbeat.Axis_Error`.
    pub axis_error: usize,
    /// `Heartbeat.Axis_State`.
    pub axis_state: usize,
    /// `Get_Encoder_Estimates.Pos_Estimate`.
    pub pos: usize,
    /// `Get_Encoder_Estimates.Vel_Estimate`.
    pub vel: usize,
    /// `Set_Axis_State.Axis_Requested_State`.
    pub requested_state: usize,
    /// `Set_Controller_Mode.Control_Mode`.
    pub control_mode: usize,
    /// `Set_Controller_Mode.Input_Mode`.
    pub input_mode: usize,
    /// `Set_Input_Torque.Input_Torque`.
    pub input_torque: usize,
    /// `Set_Limits.Velocity_Limit`.
    pub velocity_limit: usize,
    /// `Set_Limits.Current_Limit`.
    pub current_limit: usize,
    /// `Get_Bus_Voltage_Current.Bus_Voltage`.
    pub bus_voltage: usize,
    /// `Get_Bus_Voltage_Current.Bus_Current`.
    pub bus_current: usize,
    /// `Get_Torques.Torque_Target`.
    pub torque_target: usize,
    /// `Get_Torques.Torque_Estimate`.
    pub torque_estimate: usize,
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
            set_limits: shifted(plan, "Set_Limits", node)?,
            bus: shifted(plan, "Get_Bus_Voltage_Current", node)?,
            torques: shifted(plan, "Get_Torques", node)?,
        })
    }
}

impl OdriveSignals {
    /// The signals' indices in the ODrive plan.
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
            velocity_limit: sig("Set_Limits", "Velocity_Limit")?,
            current_limit: sig("Set_Limits", "Current_Limit")?,
            bus_voltage: sig("Get_Bus_Voltage_Current", "Bus_Voltage")?,
            bus_current: sig("Get_Bus_Voltage_Current", "Bus_Current")?,
            torque_target: sig("Get_Torques", "Torque_Target")?,
            torque_estimate: sig("Get_Torques", "Torque_Estimate")?,
        })
    }
}

/// The ODrive plan and both axes' messages, checked against the wheels' node ids.
pub fn axes(wheels: &Wheels) -> Result<(Plan, OdriveSignals, [AxisMessages; 2]), ProfileError> {
    let plan = Plan::from_dbc(ODRIVE_DBC)?;
    let sig = OdriveSignals::new(&plan)?;
    for w in Wheel::BOTH {
        if wheels.get(w).node_id > 63 {
            return Err(ProfileError::Wheel {
                wheel: w.name(),
                field: "node_id",
                reason: "an ODrive node id is 0..=63".into(),
            });
        }
    }
    if wheels.right.node_id == wheels.left.node_id {
        return Err(ProfileError::Setup(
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
    /// E-stopped (Estop sent): until asked for torque again, then armed from the start.
    EStopped,
}

/// What an axis reports beyond its feedback (when it sends it), for the report.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct AxisTelemetry {
    /// Get_Bus_Voltage_Current frames decoded, and the last values \[V\], \[A\].
    pub bus_frames: u64,
    /// The bus voltage \[V\].
    pub bus_voltage_v: f64,
    /// The bus current \[A\].
    pub bus_current_a: f64,
    /// Get_Torques frames decoded, and the last values at the motor [N·m].
    pub torque_frames: u64,
    /// The torque target [N·m].
    pub torque_target_nm: f64,
    /// The torque estimate [N·m].
    pub torque_estimate_nm: f64,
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
    /// When the axis' last new estimate arrived.
    last_new_us: Option<u64>,
}

/// The gateway's side of two ODrive axes.
#[derive(Debug, Clone)]
pub struct OdriveDrives {
    sig: OdriveSignals,
    msgs: [AxisMessages; 2],
    wheels: Wheels,
    axis: [Axis; 2],
    retry_us: u64,
    /// Set_Limits per axis, from the config.
    limits: [Option<OdriveLimits>; 2],
    /// Right, left.
    pub telemetry: [AxisTelemetry; 2],
    /// Estop frames sent.
    pub estops_sent: u64,
    /// An estimate sooner than this after the axis' last new one is a repeat \[µs\].
    repeat_within_us: u64,
}

impl OdriveDrives {
    /// `period_us`: the control period (unscaled), for drives whose DBC gives the estimates no
    /// cycle.
    pub fn new(wheels: &Wheels, period_us: u64, scale: u32) -> Result<OdriveDrives, ProfileError> {
        let (_, sig, msgs) = axes(wheels)?;
        let cycle_us = match u64::from(msgs[0].estimates.cycle_us) {
            0 => period_us,
            c => c,
        };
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
            last_new_us: None,
        };
        let limits = |w: Wheel| {
            wheels
                .get(w)
                .odrive_limits()
                .map_err(|(field, reason)| ProfileError::Wheel {
                    wheel: w.name(),
                    field,
                    reason,
                })
        };
        Ok(OdriveDrives {
            sig,
            limits: [limits(Wheel::Right)?, limits(Wheel::Left)?],
            telemetry: [AxisTelemetry::default(); 2],
            estops_sent: 0,
            repeat_within_us: cycle_us / 2,
            axis: [axis(&msgs[0]), axis(&msgs[1])],
            msgs,
            wheels: *wheels,
            // Half a second between arming attempts (a drive takes a moment to arm).
            retry_us: 500_000 * scale,
        })
    }

    /// Get_Bus_Voltage_Current or Get_Torques of axis `w`: decoded, range-checked, kept.
    fn on_telemetry(&mut self, w: Wheel, f: &Frame, counts: &mut RejectCounts) -> DriveRx {
        let (m, s) = (&self.msgs[w.index()], self.sig);
        let plan = if f.id == m.bus.id { &m.bus } else { &m.torques };
        let mut v: Values = [0.0; MAX_SIGNALS];
        match plan.decode(f.bytes(), &mut v) {
            Err(_) => {
                counts.add(Reject::Length);
                return DriveRx::Rejected(w);
            }
            Ok(()) if plan.out_of_range(&v).is_some() => {
                counts.add(Reject::Range);
                return DriveRx::Rejected(w);
            }
            Ok(()) => {}
        }
        let t = &mut self.telemetry[w.index()];
        if f.id == m.bus.id {
            t.bus_frames += 1;
            t.bus_voltage_v = v[s.bus_voltage];
            t.bus_current_a = v[s.bus_current];
        } else {
            t.torque_frames += 1;
            t.torque_target_nm = v[s.torque_target];
            t.torque_estimate_nm = v[s.torque_estimate];
        }
        DriveRx::Consumed
    }

    fn estop(&mut self, w: Wheel, out: &mut TxFrames) -> Result<(), CodecError> {
        self.estops_sent += 1;
        Self::push(&self.msgs[w.index()].estop, &[0.0; MAX_SIGNALS], out)
    }

    fn push(m: &MessagePlan, v: &Values, out: &mut TxFrames) -> Result<(), CodecError> {
        out.push(m.encode_saturated(v, 0)?);
        Ok(())
    }

    /// The limits (when configured), torque mode with passthrough input, then closed loop
    /// (after Clear_Errors if needed).
    fn arm(&self, w: Wheel, out: &mut TxFrames) -> Result<(), CodecError> {
        let (m, a, s) = (&self.msgs[w.index()], &self.axis[w.index()], self.sig);
        let mut v: Values = [0.0; MAX_SIGNALS];
        if a.error != 0 {
            Self::push(&m.clear_errors, &v, out)?;
        }
        if let Some(l) = self.limits[w.index()] {
            let mut lv: Values = [0.0; MAX_SIGNALS];
            lv[s.velocity_limit] = l.velocity_limit_rev_s;
            lv[s.current_limit] = l.current_limit_a;
            Self::push(&m.set_limits, &lv, out)?;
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

    fn torque(&self, w: Wheel, motor_nm: f64, out: &mut TxFrames) -> Result<(), CodecError> {
        let mut v: Values = [0.0; MAX_SIGNALS];
        v[self.sig.input_torque] = motor_nm;
        Self::push(&self.msgs[w.index()].set_torque, &v, out)
    }
}

impl ProfileSetup for OdriveDrives {
    fn build(setup: &DriveSetup<'_>) -> Result<OdriveDrives, ProfileError> {
        OdriveDrives::new(setup.wheels, setup.plan.control_period_us(), setup.scale)
    }

    /// Per axis its estimates, torque setpoint, heartbeat and telemetry at their DBC cycles
    /// (the setpoint, with none, at the control rate).
    fn bus_load(plan: &Plan, wheels: &Wheels) -> Result<BusLoad, ProfileError> {
        let rate = f64::from(plan.control_rate_hz);
        let b = plan.bitrate;
        let mut rows = Vec::new();
        let (_, _, axes) = axes(wheels)?;
        for (w, a) in Wheel::BOTH.iter().zip(&axes) {
            for m in [
                &a.estimates,
                &a.set_torque,
                &a.heartbeat,
                &a.bus,
                &a.torques,
            ] {
                let hz = if m.cycle_us > 0 {
                    1e6 / f64::from(m.cycle_us)
                } else {
                    rate
                };
                rows.push(BusLoadRow::new(
                    &format!("{} {}", w.name(), m.name),
                    m.id,
                    m.len,
                    hz,
                    b,
                ));
            }
        }
        Ok(load_beside_sensors(plan, rows))
    }

    /// The encoders' counts through the gear, where the wheel configs give them.
    fn position_lsb(_plan: &Plan, wheels: &Wheels) -> Result<[Option<PositionLsb>; 2], PlanError> {
        Ok(increments_lsb(wheels, None))
    }
}

impl DriveProfile for OdriveDrives {
    fn name(&self) -> &'static str {
        "odrive"
    }

    /// Right, left: each axis's heartbeat state and error, and its bus and torque telemetry
    /// (NaN until the first frame of each).
    fn status(&self) -> [DriveStatus; 2] {
        std::array::from_fn(|i| {
            let (a, t) = (&self.axis[i], &self.telemetry[i]);
            let known = |n: u64, v: f64| if n > 0 { v } else { f64::NAN };
            DriveStatus {
                state: f64::from(a.state),
                error: f64::from(a.error),
                bus_voltage_v: known(t.bus_frames, t.bus_voltage_v),
                bus_current_a: known(t.bus_frames, t.bus_current_a),
                torque_estimate_nm: known(t.torque_frames, t.torque_estimate_nm),
            }
        })
    }

    fn rx_ids(&self, out: &mut Vec<CanId>) {
        for m in &self.msgs {
            out.extend([m.heartbeat.id, m.estimates.id, m.bus.id, m.torques.id]);
        }
    }

    fn on_frame(
        &mut self,
        _plan: &Plan,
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
                if a.phase == Phase::EStopped && a.error & ERROR_ESTOP_REQUESTED == 0 {
                    // Not e-stopped yet (the Estop lost, or not yet acted on): again.
                    let _ = self.estop(w, out);
                }
                // Act on what it says now (armed, or a fault), not at the next tick.
                let _ = self.step(w, t_us, out);
                return DriveRx::Consumed;
            }
            if f.id == m.bus.id || f.id == m.torques.id {
                return self.on_telemetry(w, f, counts);
            }
            if f.id == m.estimates.id {
                let verdict = match m.estimates.decode(f.bytes(), &mut v) {
                    Err(_) => Err(Reject::Length),
                    Ok(()) if m.estimates.out_of_range(&v).is_some() => Err(Reject::Range),
                    Ok(()) => Ok(()),
                };
                // A step back in time (a log's jump) cannot be judged: the estimate is new.
                let repeat = a
                    .last_new_us
                    .is_some_and(|l| t_us >= l && t_us - l < self.repeat_within_us);
                let verdict = match verdict {
                    Ok(()) if repeat => Err(Reject::Repeated),
                    v => v,
                };
                return match verdict {
                    Ok(()) => {
                        a.last_new_us = Some(t_us);
                        a.estimates.valid(t_us);
                        a.pos_rev = v[self.sig.pos];
                        a.vel_rev_s = v[self.sig.vel];
                        a.new = true;
                        DriveRx::Feedback(w)
                    }
                    Err(Reject::Repeated) => {
                        // Not corrupt: the input stays valid, and ages.
                        counts.add(Reject::Repeated);
                        DriveRx::Rejected(w)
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

    /// Each axis' start-up and supervision, every control period.
    fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) -> Result<(), CodecError> {
        for w in Wheel::BOTH {
            self.step(w, now_us, out)?;
        }
        Ok(())
    }

    fn health(&self, now_us: u64) -> Health {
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

    /// Both axes' new estimates: a cycle (the protocol carries no counter: one period each;
    /// repeats are not new, see the module's doc).
    fn take_cycle(&mut self) -> Option<u64> {
        if !(self.axis[0].new && self.axis[1].new) {
            return None;
        }
        self.axis[0].new = false;
        self.axis[1].new = false;
        Some(1)
    }

    fn wheels(&mut self) -> [WheelState; 2] {
        Wheel::BOTH.map(|w| {
            let (c, a) = (self.wheels.get(w), &self.axis[w.index()]);
            WheelState {
                angle_rad: c.wheel_angle_rad(a.pos_rev),
                speed_rad_s: c.wheel_speed_rad_s(a.vel_rev_s),
            }
        })
    }

    /// Run: each wheel's torque as motor torque (saturated into the DBC range); zero: torque 0
    /// (which still feeds the watchdog); stop: torque 0, then idle, once; quick stop: torque
    /// 0, then Estop, once.
    fn command(
        &mut self,
        _plan: &Plan,
        cmd: Command,
        _now_us: u64,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        for w in Wheel::BOTH {
            let c: &WheelConfig = self.wheels.get(w);
            let motor = match cmd {
                Command::Run(t) => c.motor_torque_nm(t[w.index()]),
                Command::Zero | Command::Stop | Command::QuickStop => 0.0,
            };
            self.torque(w, motor, out)?;
            let phase = self.axis[w.index()].phase;
            match (cmd, phase) {
                (Command::QuickStop, Phase::EStopped) => {}
                (Command::QuickStop, _) => {
                    self.estop(w, out)?;
                    self.axis[w.index()].phase = Phase::EStopped;
                }
                (Command::Zero | Command::Run(_) | Command::Stop, Phase::EStopped) => {
                    // Released: the normal start-up (Clear_Errors first, the axis reporting
                    // ESTOP_REQUESTED); a safe stop then applies from there.
                    self.axis[w.index()].phase = Phase::Waiting;
                }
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
    fn run_torques(&self, _plan: &Plan, frames: &[Frame]) -> Option<[f64; 2]> {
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

    fn resync(&mut self) {
        for a in &mut self.axis {
            a.estimates.forget();
            a.heartbeat.forget();
            a.new = false;
        }
    }
}
