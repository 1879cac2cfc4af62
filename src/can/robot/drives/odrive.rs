//! The drive side of the `odrive` profile, as the robot node plays it: two ODrive axes
//! speaking CANSimple. Each axis is IDLE until asked for CLOSED_LOOP_CONTROL (refused while it
//! has an error), applies its Set_Input_Torque only in closed loop with torque control and
//! passthrough input, and disarms with WATCHDOG_TIMER_EXPIRED when no message reaches it within
//! its watchdog timeout (the Set_Input_Torque message's `WmrTimeoutUs`). It sends its heartbeat
//! cyclically and, unlike some firmware, also at once on a state change (start-up is then a
//! matter of cycles); its encoder estimates each cycle, the position quantized to the encoder's
//! counts when the wheel config gives them. `Estop` disarms the axis with ESTOP_REQUESTED,
//! latched until Clear_Errors. `Set_Limits` is applied: the motor torque is clamped to the
//! current limit times the torque constant (the wheel config's, the motor's), and in torque
//! control the torque is cut (to zero) while the motor is beyond the velocity limit and the
//! torque would drive it further, as ODrive's torque-mode velocity limiting does, without its
//! ramp. Every 100 ms (the DBC's cycle) it sends Get_Bus_Voltage_Current (a 24 V bus, the
//! current a lossless drive draws for the motor's mechanical power) and Get_Torques (the
//! setpoint and the torque applied).

use super::{Applied, CommandCounts, DriveEmulator, EmulatorSetup, FeedbackFaults};
use crate::can::profile::odrive::{
    AXIS_STATE_CLOSED_LOOP, AXIS_STATE_IDLE, AxisMessages, CONTROL_MODE_TORQUE,
    ERROR_ESTOP_REQUESTED, ERROR_WATCHDOG_TIMER_EXPIRED, INPUT_MODE_PASSTHROUGH, OdriveSignals,
    axes,
};
use crate::can::profile::{DriveSetup, ProfileError, Wheel, Wheels};
use crate::can::protocol::Plan;
use crate::can::protocol::{CodecError, MAX_SIGNALS, Values};
use crate::can::{Frame, TxFrames};
use crate::model::Measurement;

#[derive(Debug, Clone, Copy)]
struct Axis {
    state: u32,
    error: u32,
    control_mode: u32,
    input_mode: u32,
    input_torque_nm: f64,
    last_msg_us: Option<u64>,
    torque_since_sense: bool,
    state_changed: bool,
    fault_cause: bool,
    /// Set_Limits: [rev/s], \[A\].
    velocity_limit_rev_s: f64,
    current_limit_a: f64,
    /// The motor's speed at the last feedback [rev/s].
    vel_rev_s: f64,
    /// The motor torque applied [N·m].
    applied_nm: f64,
}

/// The bus voltage the emulated axes report \[V\].
const BUS_VOLTAGE_V: f64 = 24.0;

/// The motor torque an axis applies for its setpoint under its limits [N·m]: clamped to the
/// current limit times the torque constant (no clamp without one), and zero while beyond the
/// velocity limit with the torque driving further.
fn limited(a: &Axis, torque_constant_nm_per_a: Option<f64>) -> f64 {
    let mut t = a.input_torque_nm;
    if let Some(kt) = torque_constant_nm_per_a {
        let max = a.current_limit_a * kt;
        t = t.clamp(-max, max);
    }
    if a.vel_rev_s.abs() > a.velocity_limit_rev_s && t * a.vel_rev_s > 0.0 {
        t = 0.0;
    }
    t
}

/// Two emulated ODrive axes.
#[derive(Debug, Clone)]
pub struct OdriveEmulator {
    sig: OdriveSignals,
    msgs: [AxisMessages; 2],
    wheels: Wheels,
    axis: [Axis; 2],
    watchdog_us: u64,
    heartbeat_every: u64,
    telemetry_every: u64,
    k: u64,
    /// Torque commands taken.
    pub accepted: u64,
    /// Torque commands refused.
    pub rejected: u64,
    /// Watchdog expiries, per wheel.
    pub watchdog_trips: [u32; 2],
}

impl OdriveEmulator {
    /// Two emulated ODrive axes for `wheels`, at control period `period_us` \[µs\] of bus time
    /// ×`scale`.
    pub fn new(
        wheels: &Wheels,
        period_us: u64,
        scale: u32,
    ) -> Result<OdriveEmulator, ProfileError> {
        let (_, sig, msgs) = axes(wheels)?;
        let scale = u64::from(scale.max(1));
        let watchdog_us = u64::from(msgs[0].set_torque.timeout_us.max(1)) * scale;
        let heartbeat_every = (u64::from(msgs[0].heartbeat.cycle_us) / period_us.max(1)).max(1);
        let axis = Axis {
            state: AXIS_STATE_IDLE,
            error: 0,
            control_mode: 0,
            input_mode: 0,
            input_torque_nm: 0.0,
            last_msg_us: None,
            torque_since_sense: false,
            state_changed: true,
            fault_cause: false,
            velocity_limit_rev_s: f64::INFINITY,
            current_limit_a: f64::INFINITY,
            vel_rev_s: 0.0,
            applied_nm: 0.0,
        };
        let telemetry_every = (u64::from(msgs[0].bus.cycle_us) / period_us.max(1)).max(1);
        Ok(OdriveEmulator {
            sig,
            msgs,
            wheels: *wheels,
            axis: [axis; 2],
            watchdog_us,
            heartbeat_every,
            telemetry_every,
            k: 0,
            accepted: 0,
            rejected: 0,
            watchdog_trips: [0; 2],
        })
    }

    fn set_state(a: &mut Axis, state: u32) {
        if a.state != state {
            a.state = state;
            a.state_changed = true;
        }
    }

    /// The limits axis `w` applies: velocity [rev/s], current \[A\] (infinite until Set_Limits).
    pub fn limits(&self, w: Wheel) -> (f64, f64) {
        let a = &self.axis[w.index()];
        (a.velocity_limit_rev_s, a.current_limit_a)
    }

    /// Axis `w`'s state and error bits, as its heartbeat reports them.
    pub fn axis_state(&self, w: Wheel) -> (u32, u32) {
        let a = &self.axis[w.index()];
        (a.state, a.error)
    }
}

impl EmulatorSetup for OdriveEmulator {
    fn build(setup: &DriveSetup<'_>) -> Result<OdriveEmulator, ProfileError> {
        OdriveEmulator::new(setup.wheels, setup.plan.control_period_us(), setup.scale)
    }
}

impl DriveEmulator for OdriveEmulator {
    fn counts(&self) -> CommandCounts {
        CommandCounts {
            accepted: self.accepted,
            rejected: self.rejected,
        }
    }

    /// ODrive's estimates carry no counter: the gateway counts a new cycle by time.
    fn paced(&self) -> bool {
        true
    }

    /// A command to one of the axes (anything else is not for them).
    fn on_frame(&mut self, _plan: &Plan, t_us: u64, f: &Frame, _out: &mut TxFrames) {
        let s = self.sig;
        let mut v: Values = [0.0; MAX_SIGNALS];
        for w in Wheel::BOTH {
            let (m, a) = (&self.msgs[w.index()], &mut self.axis[w.index()]);
            let is = |p: &crate::can::protocol::MessagePlan| f.id == p.id;
            if !(is(&m.set_state)
                || is(&m.set_mode)
                || is(&m.set_torque)
                || is(&m.clear_errors)
                || is(&m.estop)
                || is(&m.set_limits))
            {
                continue;
            }
            // Any message to the axis feeds its watchdog.
            a.last_msg_us = Some(t_us);
            let ok = |p: &crate::can::protocol::MessagePlan, v: &mut Values| {
                p.decode(f.bytes(), v).is_ok()
            };
            if is(&m.set_torque) && ok(&m.set_torque, &mut v) {
                a.input_torque_nm = v[s.input_torque];
                a.torque_since_sense = true;
            } else if is(&m.set_state) && ok(&m.set_state, &mut v) {
                match v[s.requested_state] as u32 {
                    AXIS_STATE_CLOSED_LOOP if a.error == 0 => {
                        Self::set_state(a, AXIS_STATE_CLOSED_LOOP)
                    }
                    AXIS_STATE_IDLE => Self::set_state(a, AXIS_STATE_IDLE),
                    _ => {}
                }
            } else if is(&m.set_mode) && ok(&m.set_mode, &mut v) {
                a.control_mode = v[s.control_mode] as u32;
                a.input_mode = v[s.input_mode] as u32;
            } else if is(&m.clear_errors) && ok(&m.clear_errors, &mut v) {
                if !a.fault_cause {
                    a.error = 0;
                }
                a.state_changed = true;
            } else if is(&m.estop) && ok(&m.estop, &mut v) {
                a.error |= ERROR_ESTOP_REQUESTED;
                a.state_changed = true;
                Self::set_state(a, AXIS_STATE_IDLE);
            } else if is(&m.set_limits) && ok(&m.set_limits, &mut v) {
                // A negative or NaN limit is not taken (the firmware's setters ignore them).
                let (vl, cl) = (v[s.velocity_limit], v[s.current_limit]);
                if vl >= 0.0 && cl >= 0.0 {
                    a.velocity_limit_rev_s = vl;
                    a.current_limit_a = cl;
                }
            } else {
                self.rejected += 1;
                return;
            }
            self.accepted += 1;
            return;
        }
    }

    /// Checks each axis' watchdog at `now_us`; returns the wheel torques applied [N·m] and
    /// whether an axis is disarmed by its watchdog.
    fn applied(&mut self, now_us: u64) -> Applied {
        let mut t = [0.0; 2];
        for w in Wheel::BOTH {
            let a = &mut self.axis[w.index()];
            let fed = a
                .last_msg_us
                .is_some_and(|l| now_us.saturating_sub(l) <= self.watchdog_us);
            if a.state == AXIS_STATE_CLOSED_LOOP && !fed {
                a.error |= ERROR_WATCHDOG_TIMER_EXPIRED;
                Self::set_state(a, AXIS_STATE_IDLE);
                self.watchdog_trips[w.index()] += 1;
            }
            a.applied_nm = 0.0;
            if a.state == AXIS_STATE_CLOSED_LOOP
                && a.control_mode == CONTROL_MODE_TORQUE
                && a.input_mode == INPUT_MODE_PASSTHROUGH
            {
                let c = self.wheels.get(w);
                a.applied_nm = limited(a, c.torque_constant_nm_per_a);
                t[w.index()] = c.wheel_torque_nm(a.applied_nm);
            }
        }
        let tripped = self
            .axis
            .iter()
            .any(|a| a.error & ERROR_WATCHDOG_TIMER_EXPIRED != 0);
        Applied {
            torque_nm: t,
            watchdog: tripped,
        }
    }

    /// An axis error on the right axis (DRV_FAULT), present while `on`: it disarms the axis,
    /// and Clear_Errors does not clear it until the cause is gone.
    fn drive_fault(&mut self, on: bool) {
        const DRV_FAULT: u32 = 0x20;
        let a = &mut self.axis[0];
        if on {
            a.error |= DRV_FAULT;
            Self::set_state(a, AXIS_STATE_IDLE);
        }
        a.fault_cause = on;
    }

    /// Both axes in closed loop: the robot's time runs.
    fn enabled(&self) -> bool {
        self.axis.iter().all(|a| a.state == AXIS_STATE_CLOSED_LOOP)
    }

    /// Both axes got a torque since the last feedback (the answer to it, in lockstep).
    fn answered(&self) -> bool {
        self.axis.iter().all(|a| a.torque_since_sense)
    }

    /// Each axis' heartbeat (cyclic, or on a state change) and encoder estimates. Of the
    /// faults only `drop` (no estimates this cycle): CANSimple has no counter or CRC to
    /// corrupt.
    fn feedback(
        &mut self,
        _plan: &Plan,
        m: &Measurement,
        faults: FeedbackFaults,
        out: &mut TxFrames,
    ) -> Result<(), CodecError> {
        let drop = faults.drop;
        let s = self.sig;
        let cyclic = self.k.is_multiple_of(self.heartbeat_every);
        let telemetry = self.k.is_multiple_of(self.telemetry_every);
        self.k += 1;
        for w in [Wheel::Left, Wheel::Right] {
            let (msgs, a) = (&self.msgs[w.index()], &mut self.axis[w.index()]);
            a.torque_since_sense = false;
            let mut v: Values = [0.0; MAX_SIGNALS];
            if cyclic || a.state_changed {
                a.state_changed = false;
                v[s.axis_error] = f64::from(a.error);
                v[s.axis_state] = f64::from(a.state);
                out.push(msgs.heartbeat.encode_saturated(&v, 0)?);
            }
            if drop {
                continue;
            }
            if telemetry {
                let mut v: Values = [0.0; MAX_SIGNALS];
                v[s.bus_voltage] = BUS_VOLTAGE_V;
                v[s.bus_current] =
                    a.applied_nm * a.vel_rev_s * std::f64::consts::TAU / BUS_VOLTAGE_V;
                out.push(msgs.bus.encode_saturated(&v, 0)?);
                let mut v: Values = [0.0; MAX_SIGNALS];
                v[s.torque_target] = a.input_torque_nm;
                v[s.torque_estimate] = a.applied_nm;
                out.push(msgs.torques.encode_saturated(&v, 0)?);
            }
            let c = self.wheels.get(w);
            a.vel_rev_s = c.motor_rev(m.wheel_speed_rad_s[w.index()]);
            let mut pos = c.motor_rev(m.wheel_angle_rad[w.index()]);
            if let Some(cpr) = c.encoder_counts_per_rev {
                pos = (pos * f64::from(cpr)).round() / f64::from(cpr);
            }
            let mut v: Values = [0.0; MAX_SIGNALS];
            v[s.pos] = pos;
            v[s.vel] = c.motor_rev(m.wheel_speed_rad_s[w.index()]);
            out.push(msgs.estimates.encode_saturated(&v, 0)?);
        }
        Ok(())
    }
}
