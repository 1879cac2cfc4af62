//! The gateway's state machine: supervised frames and times in, torque and status frames out.
//! No socket and no clock: the loop (`io.rs`) feeds it, the tests and `wmr replay` feed it the
//! same way, so a log reproduces bit for bit.
//!
//! Trigger: a control step runs when both encoder frames of a new drive cycle have arrived and
//! been accepted (the drives' clock sets the rate; computing on our own clock instead would add
//! up to one period of random phase between sensing and acting). A watchdog tick on absolute
//! deadlines every control period checks the inputs' ages, so a silent bus still gives zero
//! torque within a period of the timeout.

use nalgebra::Vector2;

use super::mapping::{AngleUnwrap, FeedbackMap};
use super::supervision::{Input, Supervisor};
use crate::can::Frame;
use crate::can::protocol::{MAX_SIGNALS, Plan, PlanError};
use crate::config::MetricWindows;
use crate::laws::{AnyLaw, ControlInput, Law, LawKind, StepError};
use crate::model::{Reading, Trajectory};
use crate::sim::{Figures, Run, Sample};

/// The status frame's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GatewayState {
    Init = 0,
    Run = 1,
    Stale = 2,
    Invalid = 3,
    BusFault = 4,
    Stopped = 5,
}

/// A fault the I/O layer reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    None = 0,
    LinkDown = 1,
    TxQueueFull = 2,
    BusOff = 3,
    Controller = 4,
}

/// Up to four frames to send, in order (no allocation).
#[derive(Debug, Clone, Copy, Default)]
pub struct TxFrames {
    frames: [Frame; 4],
    n: usize,
}

impl TxFrames {
    pub fn clear(&mut self) {
        self.n = 0;
    }
    fn push(&mut self, f: Frame) {
        if self.n < self.frames.len() {
            self.frames[self.n] = f;
            self.n += 1;
        }
    }
    pub fn as_slice(&self) -> &[Frame] {
        &self.frames[..self.n]
    }
}

impl Fault {
    /// How many control periods a fault holds the gateway before inputs count again: a full
    /// tx queue drains within a few, a reopened link needs its first frames, bus-off waits out
    /// the controller's restart-ms, a controller error (warning, passive) only a short pause.
    pub fn hold_periods(self) -> u64 {
        match self {
            Fault::None => 0,
            Fault::TxQueueFull => 10,
            Fault::LinkDown => 20,
            Fault::BusOff => 100,
            Fault::Controller => 3,
        }
    }
}

pub struct GatewayCore {
    pub plan: Plan,
    pub map: FeedbackMap,
    pub sup: Supervisor,
    law: AnyLaw,
    target: Trajectory,
    period_us: u64,
    dt_s: f64,
    unwrap: [AngleUnwrap; Reading::COUNT],
    /// Control step index k (t = k·dt), advanced by the drives' alive counter.
    step: u64,
    started: bool,
    enc_fresh: [bool; 2],
    last_step_counter: u8,
    pub state: GatewayState,
    pub fault: Fault,
    fault_until_us: u64,
    torque_counter: u8,
    status_counter: u8,
    /// The stale and invalid masks the last status frame carried.
    reported_masks: (u8, u8),
    next_status_us: u64,
    status_period_us: u64,
    pub overruns: u32,
    pub steps_run: u64,
    pub zero_frames: u64,
    /// Control steps refused because an input was not a finite number.
    pub refused_inputs: u32,
    /// The control steps, as the native simulator records them (for its figures of merit).
    records: Vec<Sample>,
    torque_limits: (f64, f64),
}

impl GatewayCore {
    /// `capacity`: how many step records to keep (preallocated; later steps are not recorded).
    pub fn new(
        plan: Plan,
        law: AnyLaw,
        target: Trajectory,
        capacity: usize,
    ) -> Result<GatewayCore, PlanError> {
        Self::with_time_scale(plan, law, target, capacity, 1)
    }

    /// With the bus slowed down `scale` times in wall-clock time (control period, timeouts,
    /// status cycle), the law still stepping by the DBC's control period: for emulators too
    /// slow for 1 kHz. Scale 1 is the real thing.
    pub fn with_time_scale(
        plan: Plan,
        law: AnyLaw,
        target: Trajectory,
        capacity: usize,
        scale: u32,
    ) -> Result<GatewayCore, PlanError> {
        let scale = u64::from(scale.max(1));
        let map = FeedbackMap::new(&plan)?;
        let sup = Supervisor::with_time_scale(&plan, scale as u32)?;
        let period_us = plan.control_period_us() * scale;
        let dt_s = plan.control_period_s();
        let status_period_us = u64::from(plan.messages[map.status.msg].cycle_us.max(1000)) * scale;
        let tsig = &plan.messages[map.torque.message].signals[map.torque.right];
        let torque_limits = (tsig.min, tsig.max);
        Ok(GatewayCore {
            plan,
            map,
            sup,
            law,
            target,
            period_us,
            dt_s,
            unwrap: Default::default(),
            step: 0,
            started: false,
            enc_fresh: [false; 2],
            last_step_counter: 0,
            state: GatewayState::Init,
            fault: Fault::None,
            fault_until_us: 0,
            torque_counter: 0,
            status_counter: 0,
            reported_masks: (0, 0),
            next_status_us: 0,
            status_period_us,
            overruns: 0,
            steps_run: 0,
            zero_frames: 0,
            refused_inputs: 0,
            records: Vec::with_capacity(capacity),
            torque_limits,
        })
    }

    /// The control period in wall-clock time (scaled).
    pub fn period_us(&self) -> u64 {
        self.period_us
    }

    pub fn records(&self) -> &[Sample] {
        &self.records
    }

    /// The figures of merit of the recorded steps, computed as for a native run of `law`.
    pub fn figures(&self, law: LawKind, windows: &MetricWindows) -> Figures {
        let run = Run {
            law,
            samples: self.records.clone(),
        };
        Figures::of(&run, windows)
    }

    fn torque_frame(&mut self, run: bool, torque: &Vector2<f64>) -> Frame {
        let (lo, hi) = self.torque_limits;
        let t = torque.map(|x| x.clamp(lo, hi));
        let v = self.map.torque_values(run, &t);
        let f = self.plan.messages[self.map.torque.message]
            .encode(&v, self.torque_counter)
            .expect("torque clamped to its DBC range");
        self.torque_counter = (self.torque_counter + 1) & 0x0F;
        if !run {
            self.zero_frames += 1;
        }
        f
    }

    /// (stale, invalid) input masks at `now_us`, as the status frame carries them.
    fn masks(&self, now_us: u64) -> (u8, u8) {
        (self.sup.stale_mask(now_us), self.sup.invalid_mask())
    }

    fn status_frame(&mut self, now_us: u64, masks: (u8, u8)) -> Frame {
        let s = self.map.status;
        let mut v = [0.0; MAX_SIGNALS];
        self.reported_masks = masks;
        v[s.state] = f64::from(self.state as u8);
        v[s.stale] = f64::from(masks.0);
        v[s.invalid] = f64::from(masks.1);
        v[s.rejected] = f64::from(self.sup.counts.total().min(65535));
        v[s.fault] = f64::from(self.fault as u8);
        v[s.overruns] = f64::from(self.overruns.min(65535));
        let f = self.plan.messages[s.msg]
            .encode(&v, self.status_counter)
            .expect("status values within range");
        self.status_counter = (self.status_counter + 1) & 0x0F;
        self.next_status_us = now_us + self.status_period_us;
        f
    }

    /// A status frame goes out when the state changes, and, while not running, when the reason
    /// (which inputs are stale or invalid) changes: the status always says why.
    fn set_state(&mut self, now_us: u64, state: GatewayState, masks: (u8, u8), out: &mut TxFrames) {
        let reason_changed = state != GatewayState::Run && masks != self.reported_masks;
        if state != self.state || reason_changed {
            self.state = state;
            let f = self.status_frame(now_us, masks);
            out.push(f);
        }
    }

    /// The state the inputs call for when they cannot run the law.
    fn unhealthy_state(&self, (stale, invalid): (u8, u8)) -> GatewayState {
        if self.fault != Fault::None {
            GatewayState::BusFault
        } else if stale & invalid != 0 {
            GatewayState::Invalid
        } else if self.started {
            GatewayState::Stale
        } else {
            GatewayState::Init
        }
    }

    /// A received frame at `t_us` (µs, the receive timestamp).
    pub fn on_frame(&mut self, t_us: u64, frame: &Frame, out: &mut TxFrames) {
        if self.fault != Fault::None && t_us < self.fault_until_us {
            return;
        }
        let Some(verdict) = self.sup.on_frame(&self.plan, t_us, frame) else {
            return;
        };
        let input = match verdict {
            Ok(i) => i,
            Err(_) => return,
        };
        match input {
            Input::EncR => self.enc_fresh[0] = true,
            Input::EncL => self.enc_fresh[1] = true,
            _ => return,
        }
        if !(self.enc_fresh[0] && self.enc_fresh[1]) {
            return;
        }
        self.enc_fresh = [false; 2];
        // A new drive cycle: advance control time by the drives' counter.
        let counter = self.sup.counter(Input::EncR);
        if self.started {
            // The drives' counter only: an outage of 16 cycles or more loses a multiple of 16
            // (the protocol carries no time stamp; see the README).
            let dk = u64::from((counter.wrapping_sub(self.last_step_counter) & 0x0F).max(1));
            if dk > 1 {
                self.overruns += 1;
            }
            self.step += dk;
        }
        self.last_step_counter = counter;
        let masks = self.masks(t_us);
        if masks.0 != 0 || self.fault != Fault::None {
            let st = self.unhealthy_state(masks);
            self.set_state(t_us, st, masks, out);
            let f = self.torque_frame(false, &Vector2::zeros());
            out.push(f);
            return;
        }
        self.started = true;
        let t_s = self.step as f64 * self.dt_s;
        let measurement = self.map.measurement(&self.sup, &mut self.unwrap, t_s);
        let input = ControlInput {
            measurement,
            target: self.target.at(t_s),
        };
        let (o, finite) = match self.law.step_checked(&input) {
            Ok(o) => (o, true),
            Err(StepError::Torque { output, .. }) => (output, false),
            Err(StepError::Input(_)) => {
                self.refused_inputs += 1;
                let f = self.torque_frame(false, &Vector2::zeros());
                out.push(f);
                return;
            }
        };
        self.set_state(t_us, GatewayState::Run, masks, out);
        let f = self.torque_frame(finite, &o.torque_nm);
        out.push(f);
        self.steps_run += 1;
        if self.records.len() < self.records.capacity() {
            self.records.push(Sample {
                t_s,
                pose: measurement.pose,
                target_m: input.target.pos_m,
                e_m: o.e_m,
                s_rad_s: o.s_rad_s.unwrap_or(Vector2::new(f64::NAN, f64::NAN)),
                torque_nm: o.torque_nm,
                // The drives' limits are not known here; the command is what was sent.
                applied_torque_nm: o.torque_nm,
                wheel_speed_rad_s: measurement.wheel_speed_rad_s,
            });
        }
    }

    /// The watchdog, every control period on absolute deadlines: stale inputs give zero torque
    /// now; the status frame goes out at its cycle.
    pub fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) {
        if self.fault != Fault::None && now_us >= self.fault_until_us {
            // Recovered: inputs count again once fresh frames arrive after the fault.
            self.fault = Fault::None;
            self.sup.resync();
            self.enc_fresh = [false; 2];
        }
        let masks = self.masks(now_us);
        let healthy = masks.0 == 0 && self.fault == Fault::None;
        if !healthy {
            let st = self.unhealthy_state(masks);
            self.set_state(now_us, st, masks, out);
            if self.fault == Fault::None || self.fault == Fault::Controller {
                let f = self.torque_frame(false, &Vector2::zeros());
                out.push(f);
            }
        }
        if now_us >= self.next_status_us {
            let f = self.status_frame(now_us, masks);
            out.push(f);
        }
    }

    /// A bus fault at `now_us`: no torque is computed or sent until it has cleared
    /// ([`Fault::hold_periods`]) and fresh, valid feedback has arrived after it.
    pub fn on_fault(&mut self, now_us: u64, fault: Fault, out: &mut TxFrames) {
        if self.fault == Fault::None || fault as u8 >= self.fault as u8 {
            self.fault = fault;
        }
        let hold_us = fault.hold_periods() * self.period_us;
        self.fault_until_us = self.fault_until_us.max(now_us + hold_us);
        self.enc_fresh = [false; 2];
        self.set_state(now_us, GatewayState::BusFault, self.masks(now_us), out);
    }

    /// Stopping (SIGINT/SIGTERM): zero torque and a last status.
    pub fn on_stop(&mut self, now_us: u64, out: &mut TxFrames) {
        let f = self.torque_frame(false, &Vector2::zeros());
        out.push(f);
        self.state = GatewayState::Stopped;
        let f = self.status_frame(now_us, self.masks(now_us));
        out.push(f);
    }
}
