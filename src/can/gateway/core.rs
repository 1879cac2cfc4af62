//! The gateway's state machine: supervised frames and times in, drive and status frames out.
//! No socket and no clock: the loop (`io.rs`) feeds it, the tests and `wmr replay` feed it the
//! same way, so a log reproduces bit for bit. What differs between motor drivers is behind the
//! drive profile (a [`DriveProfile`]; by default [`Drives`], any registered one); supervision,
//! the law and safety are this one logic.
//!
//! Trigger: a control step runs when both wheels' feedback of a new drive cycle has arrived and
//! been accepted (the drives' clock, or the SYNC the gateway produces, sets the rate; computing
//! on an own clock instead would add up to one period of random phase between sensing and
//! acting). A watchdog tick on absolute deadlines every control period checks the inputs' ages,
//! so a silent bus still gives zero torque within a period of the timeout.
//!
//! The step is the core's [`Controller`], the simulator's: without `[sensors]` in the scenario
//! the law reads the inputs' latest values (as it always has); with them the state estimator
//! sits between, fed a [`SensorFrame`] per cycle of what arrived ([`sensing`](super::sensing)).
//! The estimator waits for its first pose (zero torque meanwhile, the pose not yet required);
//! after that a stale pose stops the drives as any stale input does.
//!
//! The target is the scenario's trajectory on the control clock, or a planner's stream on the
//! bus ([`target`](super::target)): with a stream, no valid sample within its timeout stops
//! the drives (the profile's quick stop, state `NoTarget`), and before the first one the drives
//! wait at zero torque.

use super::sensing::{PoseFrameCounts, PoseInput};
pub use super::state::GatewayState;
use super::stops::{AfterStop, DEFAULT_RESTART_AFTER_STOP_MS, StopCounts, StopRule};
use super::target::{TargetFrameCounts, TargetInput};
pub use crate::can::TxFrames;
use crate::can::drives::Drives;
use crate::can::mapping::{ReadingSource, WmrSignals};
use crate::can::profile::{Command, DriveProfile, DriveRx, DriveStatus, Health, ProfileError};
use crate::can::protocol::AngleUnwrap;
use crate::can::protocol::{MAX_SIGNALS, Plan, PlanError};
use crate::can::supervision::{Input, Protected, RejectCounts};
use crate::can::{CanId, Frame};
use crate::config::MetricWindows;
use crate::control::Controller;
use crate::estimation::{Estimate, PoseCounters};
use crate::laws::{ControlInput, ControlOutput, LawKind, StepError};
use crate::model::{
    Measurement, Reading, StreamDemand, TargetState, TrackingGeometry, Trajectory, WheelLimits,
};
use crate::record::{EstimateSample, Figures, Sample};
use crate::sensors::{EncoderConfig, EncoderSample, GyroSample, PoseSample, SensorFrame};

/// Where the law's target comes from.
#[derive(Debug, Clone)]
// One per gateway; the stream's input is the larger, and boxing it would add a pointer chase.
#[allow(clippy::large_enum_variant)]
pub enum TargetSource {
    /// The scenario's trajectory, on the control clock.
    Scenario(Trajectory),
    /// A planner on the bus.
    Bus(TargetInput),
}

/// A fault the I/O layer reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// No fault.
    None = 0,
    /// The interface is down.
    LinkDown = 1,
    /// The transmit queue is full.
    TxQueueFull = 2,
    /// The controller is bus-off.
    BusOff = 3,
    /// Another CAN controller error.
    Controller = 4,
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

/// What the status frame's masks say (bit 0 right drive, 1 left drive, 2 pose, 3 IMU).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Masks {
    /// Inputs whose frames stopped coming.
    pub stale: u8,
    /// Inputs whose frames failed their checks.
    pub invalid: u8,
    /// Drives in fault (bit 0 right, 1 left).
    pub drive_fault: u8,
}

/// The gateway's pure core: frames in, frames out, the law in between, no I/O (the I/O layer,
/// a test or a bench drives it with bus time).
pub struct GatewayCore<P: DriveProfile = Drives> {
    /// The protocol plan (from the DBC).
    pub plan: Plan,
    /// The wmr protocol's signals in the plan.
    pub sig: WmrSignals,
    /// The pose and, with the estimator, its age.
    pose: PoseInput,
    imu: Protected,
    /// An IMU frame came since the last cycle.
    imu_new: bool,
    /// The commander's heartbeat and e-stop.
    commander: Protected,
    /// Without a commander's heartbeat the drives stop (the default); false: a gateway with no
    /// commander on its bus runs without one (an e-stop frame that comes still stops it).
    require_commander: bool,
    /// After a stop the law keeps what it learned instead of restarting from its initial
    /// state.
    keep_learned_state: bool,
    /// The stops since the law first ran, and whether the law restarts after the one under
    /// way ([`super::stops`]).
    stops: StopRule,
    /// The drives' master (the profile's gateway side).
    pub drives: P,
    /// Rejected input frames, by cause.
    pub counts: RejectCounts,
    /// Accepted input frames (every received frame is accepted, rejected, foreign or held).
    pub accepted: u64,
    controller: Controller,
    /// With the estimator: the encoders it models (the drives' positions are read back as
    /// their counts).
    encoders: Option<EncoderConfig>,
    /// What the controller was given at the last step.
    last_frame: Option<SensorFrame>,
    target: TargetSource,
    /// With a streamed target and declared wheel limits: its demand against them.
    stream_limits: Option<StreamLimits>,
    period_us: u64,
    /// Bus time per control time.
    scale: u32,
    dt_s: f64,
    /// Per reading, for those the bus carries modulo 2π.
    unwrap: [AngleUnwrap; Reading::COUNT],
    /// Control step index k (t = k·dt), advanced by the drives' cycles once the law ran.
    step: u64,
    /// The drives' cycles since the first (a streamed target's clock).
    drive_cycles: u64,
    started: bool,
    /// The law was not stepped for one or more periods since its last step (a hold, an
    /// overrun): its next step follows a gap ([`Law::resume`]).
    gap: bool,
    // The state machine's: read through state() and fault(), changed only by the core.
    pub(crate) state: GatewayState,
    pub(crate) fault: Fault,
    fault_until_us: u64,
    status_counter: u8,
    /// The masks the last status frame carried.
    reported: Masks,
    next_status_us: u64,
    status_period_us: u64,
    /// Control periods the law's step overran.
    pub overruns: u32,
    /// Control steps the law ran.
    pub steps_run: u64,
    /// Frames the core asked the drives to hold torque with (zero or safe stop).
    pub zero_frames: u64,
    /// Control steps refused because an input was not a finite number.
    pub refused_inputs: u32,
    /// Frames that could not be encoded (a NaN reached a codec): not sent, counted.
    pub encode_errors: u32,
    /// Received frames on ids the gateway does not use (the kernel filters keep these out on
    /// a real bus; counted, never acted on).
    pub foreign_frames: u64,
    /// Frames received while a bus fault held the gateway (ignored, counted).
    pub held_frames: u64,
    /// Steps the estimator waited for its first pose at (zero torque).
    pub waiting_steps: u64,
    /// The control steps, as the native simulator records them (for its figures of merit).
    records: Vec<Sample>,
    /// Every drive cycle's outcome (for telemetry), up to the same capacity.
    cycles: Vec<CycleStatus>,
    /// The latest step and cycle, recorded or not (what a telemetry stream takes as the run
    /// goes, `TelemetryStream`), and how many cycles there were.
    latest_step: Option<Sample>,
    latest_cycle: Option<CycleStatus>,
    cycles_run: u64,
}

/// A streamed target's wheel limits and what it asked of them.
#[derive(Debug, Clone, Copy)]
struct StreamLimits {
    geometry: TrackingGeometry,
    limits: WheelLimits,
    demand: StreamDemand,
}

/// What the gateway did at a drive cycle and in what state it left the drives: one telemetry
/// message per cycle, the law's step or the hold that replaced it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleStatus {
    /// The cycle's control time k·dt \[s\].
    pub t_s: f64,
    /// The gateway's state after the cycle.
    pub state: GatewayState,
    /// The drives as the profile saw them (ready, and which wheel is stale, invalid, faulted).
    pub health: Health,
    /// The law stepped at this cycle (its torque went out).
    pub law_ran: bool,
    /// Frames rejected so far.
    pub rejected: u32,
    /// Stops, e-stops and law restarts so far.
    pub stops: StopCounts,
    /// Right, left: each drive's state, error and telemetry as its protocol reports them.
    pub drives: [DriveStatus; 2],
}

impl<P: DriveProfile> GatewayCore<P> {
    /// `capacity`: how many step records to keep (preallocated; later steps are not recorded).
    /// `encoders`: with an estimating `controller`, the encoders the scenario declares.
    pub fn new(
        plan: Plan,
        drives: P,
        controller: Controller,
        encoders: Option<EncoderConfig>,
        target: Trajectory,
        capacity: usize,
    ) -> Result<GatewayCore<P>, ProfileError> {
        Self::with_time_scale(plan, drives, controller, encoders, target, capacity, 1)
    }

    /// With the bus slowed down `scale` times in wall-clock time (control period, timeouts,
    /// status cycle), the law still stepping by the DBC's control period: for emulators too
    /// slow for 1 kHz. Scale 1 is the real thing. `drives` must have been made with the same
    /// scale.
    #[allow(clippy::too_many_arguments)]
    pub fn with_time_scale(
        plan: Plan,
        drives: P,
        controller: Controller,
        encoders: Option<EncoderConfig>,
        target: Trajectory,
        capacity: usize,
        scale: u32,
    ) -> Result<GatewayCore<P>, ProfileError> {
        let scale32 = scale.max(1);
        let scale = u64::from(scale32);
        let sig = WmrSignals::new(&plan)?;
        let pose = PoseInput::new(&plan, &sig, scale32)?;
        let imu = Protected::new(&plan, "WMR_Imu", scale32)?;
        let commander = Protected::new(&plan, "WMR_Commander", scale32)?;
        let encoders = encoders.filter(|_| controller.estimator().is_some());
        let plan_period_us = plan.control_period_us();
        let period_us = plan_period_us * scale;
        let dt_s = plan.control_period_s();
        let status_period_us = u64::from(plan.messages[sig.status.msg].cycle_us.max(1000)) * scale;
        Ok(GatewayCore {
            plan,
            sig,
            pose,
            imu,
            imu_new: false,
            commander,
            require_commander: true,
            keep_learned_state: false,
            stops: StopRule::new(DEFAULT_RESTART_AFTER_STOP_MS, plan_period_us, scale32),
            drives,
            counts: RejectCounts::default(),
            accepted: 0,
            controller,
            encoders,
            last_frame: None,
            target: TargetSource::Scenario(target),
            stream_limits: None,
            period_us,
            scale: scale32,
            dt_s,
            unwrap: [AngleUnwrap::default(); Reading::COUNT],
            step: 0,
            drive_cycles: 0,
            started: false,
            gap: false,
            state: GatewayState::Init,
            fault: Fault::None,
            fault_until_us: 0,
            status_counter: 0,
            reported: Masks::default(),
            next_status_us: 0,
            status_period_us,
            overruns: 0,
            steps_run: 0,
            zero_frames: 0,
            refused_inputs: 0,
            encode_errors: 0,
            foreign_frames: 0,
            held_frames: 0,
            waiting_steps: 0,
            records: Vec::with_capacity(capacity),
            cycles: Vec::with_capacity(capacity),
            latest_step: None,
            latest_cycle: None,
            cycles_run: 0,
        })
    }

    /// The target comes from a planner on the bus (`WMR_Target`, `WMR_TargetMotion`) instead
    /// of the trajectory given at construction.
    pub fn stream_target(&mut self) -> Result<(), PlanError> {
        self.target = TargetSource::Bus(TargetInput::new(&self.plan, self.scale)?);
        Ok(())
    }

    /// With a streamed target: check each step's target against the wheels' `limits` (the
    /// demand of exact tracking with `geometry`), reported in [`GatewayCore::stream_demand`].
    /// A stream is not re-timed (its planner's clock is not the gateway's to slow).
    pub fn watch_wheel_limits(&mut self, geometry: TrackingGeometry, limits: WheelLimits) {
        self.stream_limits = Some(StreamLimits {
            geometry,
            limits,
            demand: StreamDemand::default(),
        });
    }

    /// The streamed target's demand against the wheels' limits, when they are watched.
    pub fn stream_demand(&self) -> Option<StreamDemand> {
        match self.target {
            TargetSource::Bus(_) => self.stream_limits.map(|s| s.demand),
            TargetSource::Scenario(_) => None,
        }
    }

    /// What became of the planner's frames, with a streamed target.
    pub fn target_counts(&self) -> Option<TargetFrameCounts> {
        match &self.target {
            TargetSource::Bus(t) => Some(t.counts),
            TargetSource::Scenario(_) => None,
        }
    }

    /// A streamed target without a valid sample within its timeout (never with the scenario's).
    pub fn target_lost(&self, now_us: u64) -> bool {
        matches!(&self.target, TargetSource::Bus(t) if t.stale(now_us))
    }

    /// The target at this cycle's control instant `t_s` (reached at `t_us`; a stream is on the
    /// drives' clock); None: a stream with nothing to carry to it.
    fn target_at(&mut self, t_s: f64, t_us: u64) -> Option<TargetState> {
        match &mut self.target {
            TargetSource::Scenario(t) => Some(t.at(t_s)),
            TargetSource::Bus(t) => {
                let drives_s = self.drive_cycles as f64 * self.dt_s;
                t.at(drives_s, t_us, self.period_us, self.dt_s)
            }
        }
    }

    /// Whether the drives stop without a commander's heartbeat (default: they do).
    pub fn set_require_commander(&mut self, on: bool) {
        self.require_commander = on;
    }

    /// Whether the law keeps what it learned across a stop (default: it restarts).
    pub fn set_keep_learned_state(&mut self, on: bool) {
        self.keep_learned_state = on;
    }

    /// From how long a stop [ms of bus time] the law restarts after it (default
    /// [`DEFAULT_RESTART_AFTER_STOP_MS`]; an e-stop or a drive fault restarts it at any length).
    pub fn set_restart_after_stop_ms(&mut self, ms: u32) {
        self.stops.set_restart_after_ms(ms);
    }

    /// The run's stops, e-stops and law restarts so far.
    pub fn stop_counts(&self) -> StopCounts {
        self.stops.counts
    }

    /// Why the commander stops the drives at `now_us`, if it does: its e-stop set (in its last
    /// valid frame, still fresh), or its heartbeat lost.
    pub fn commander_stop(&self, now_us: u64) -> Option<GatewayState> {
        if self.commander.stale(now_us) {
            return self.require_commander.then_some(GatewayState::NoCommander);
        }
        (self.commander.value(self.sig.commander.estop) != 0.0).then_some(GatewayState::EStop)
    }

    /// The control period in wall-clock time (scaled).
    pub fn period_us(&self) -> u64 {
        self.period_us
    }

    /// The gateway's state now.
    pub fn state(&self) -> GatewayState {
        self.state
    }

    /// The fault the I/O layer reported last (`None` once cleared).
    pub fn fault(&self) -> Fault {
        self.fault
    }

    /// The control steps recorded so far, as the native simulator records them (up to the
    /// capacity the core was made with).
    pub fn records(&self) -> &[Sample] {
        &self.records
    }

    /// Every drive cycle's outcome, in order (as many as the records' capacity).
    pub fn cycles(&self) -> &[CycleStatus] {
        &self.cycles
    }

    /// The latest law step as recorded (also beyond the records' capacity); the step count is
    /// `steps_run`.
    pub fn latest_step(&self) -> Option<&Sample> {
        self.latest_step.as_ref()
    }

    /// The latest drive cycle's outcome (also beyond the records' capacity).
    pub fn latest_cycle(&self) -> Option<&CycleStatus> {
        self.latest_cycle.as_ref()
    }

    /// The drive cycles so far.
    pub fn cycles_run(&self) -> u64 {
        self.cycles_run
    }

    /// The figures of merit of the recorded steps, computed as for a native run of `law`.
    pub fn figures(&self, law: LawKind, windows: &MetricWindows) -> Figures {
        Figures::of(law, &self.records, windows)
    }

    /// The ids the gateway receives (what the kernel filters pass): a law fed directly has
    /// no use for a pose's age.
    pub fn rx_ids(&self) -> Vec<CanId> {
        let mut ids = vec![self.pose.pose.id(), self.imu.id(), self.commander.id()];
        if self.estimating() {
            ids.push(self.pose.age.id());
        }
        if let TargetSource::Bus(t) = &self.target {
            ids.extend([t.target.id(), t.motion.id()]);
        }
        self.drives.rx_ids(&mut ids);
        ids
    }

    /// The state estimator runs between the inputs and the law.
    pub fn estimating(&self) -> bool {
        self.controller.estimator().is_some()
    }

    /// The controller (law and estimator) as it is now.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// What the controller was given at its last step.
    pub fn last_frame(&self) -> Option<&SensorFrame> {
        self.last_frame.as_ref()
    }

    /// What became of the poses: the frames' pairing, and the estimator's verdict (applied,
    /// too old, from the future); None without the estimator.
    pub fn pose_counts(&self) -> Option<(PoseFrameCounts, PoseCounters)> {
        self.controller
            .estimator()
            .map(|e| (self.pose.counts, e.pose_counters()))
    }

    /// No valid pose within its timeout (with the estimator: no pose with its age).
    fn pose_stale(&self, now_us: u64) -> bool {
        if self.estimating() {
            self.pose.stale(now_us)
        } else {
            self.pose.pose.stale(now_us)
        }
    }

    /// The pose's last frame was rejected (with the estimator: or its age's).
    fn pose_invalid(&self) -> bool {
        if self.estimating() {
            self.pose.invalid()
        } else {
            self.pose.pose.invalid()
        }
    }

    /// The estimator waits for its first pose: the pose is not required yet.
    fn waiting_for_pose(&self) -> bool {
        self.controller
            .estimator()
            .is_some_and(|e| e.pose_counters().applied == 0)
    }

    /// The inputs' health at `now_us`, as the status frame carries it.
    pub fn masks(&self, now_us: u64) -> Masks {
        self.masks_with(now_us, &self.drives.health(now_us))
    }

    /// The masks, the drives' health `h` at `now_us` given.
    fn masks_with(&self, now_us: u64, h: &Health) -> Masks {
        let bit = |on: bool, i: Input| if on { i.bit() } else { 0 };
        Masks {
            stale: h.stale
                | bit(self.pose_stale(now_us), Input::Pose)
                | bit(self.imu.stale(now_us), Input::Imu),
            invalid: h.invalid
                | bit(self.pose_invalid(), Input::Pose)
                | bit(self.imu.invalid(), Input::Imu),
            drive_fault: h.fault,
        }
    }

    /// The inputs whose staleness stops the drives: all, except the pose while the estimator
    /// waits for its first (the status still reports it stale).
    fn required_stale(&self, m: Masks) -> u8 {
        if self.waiting_for_pose() {
            m.stale & !Input::Pose.bit()
        } else {
            m.stale
        }
    }

    /// Whether the inputs and the drives allow a controller step.
    fn can_run(&self, now_us: u64, m: Masks, h: &Health) -> bool {
        self.required_stale(m) == 0
            && m.drive_fault == 0
            && self.fault == Fault::None
            && h.ready
            && self.commander_stop(now_us).is_none()
            && !self.target_lost(now_us)
    }

    fn status_frame(&mut self, now_us: u64, m: Masks, out: &mut TxFrames) {
        let s = self.sig.status;
        let mut v = [0.0; MAX_SIGNALS];
        self.reported = m;
        v[s.state] = f64::from(self.state as u8);
        v[s.stale] = f64::from(m.stale);
        v[s.invalid] = f64::from(m.invalid);
        v[s.rejected] = f64::from(self.counts.total());
        v[s.fault] = f64::from(self.fault as u8);
        v[s.drive_fault] = f64::from(m.drive_fault);
        v[s.overruns] = f64::from(self.overruns);
        // Counts beyond what the DBC declares saturate at its maximum.
        let frame = self
            .plan
            .messages
            .get(s.msg)
            .map(|msg| msg.encode_saturated(&v, self.status_counter));
        match frame {
            Some(Ok(f)) => out.push(f),
            _ => self.encode_errors = self.encode_errors.saturating_add(1),
        }
        self.status_counter = (self.status_counter + 1) & 0x0F;
        self.next_status_us = now_us.saturating_add(self.status_period_us);
    }

    /// A status frame goes out when the state changes, and, while not running, when the reason
    /// (which inputs are stale or invalid, which drives are in fault) changes: the status
    /// always says why.
    fn set_state(&mut self, now_us: u64, state: GatewayState, m: Masks, out: &mut TxFrames) {
        let reason_changed = state != GatewayState::Run && m != self.reported;
        if state != self.state {
            self.stops.counts.entered(state);
        }
        if state != self.state || reason_changed {
            self.state = state;
            self.status_frame(now_us, m, out);
        }
    }

    /// The state the inputs call for when they cannot run the law (`ready`: the drives are).
    fn unhealthy_state(&self, now_us: u64, m: Masks, ready: bool) -> GatewayState {
        if self.fault != Fault::None {
            GatewayState::BusFault
        } else if let Some(s) = self.commander_stop(now_us) {
            s
        } else if m.drive_fault != 0 {
            GatewayState::DriveFault
        } else if self.required_stale(m) & m.invalid != 0 {
            GatewayState::Invalid
        } else if self.required_stale(m) != 0 && self.started {
            GatewayState::Stale
        } else if self.target_lost(now_us) && (self.started || ready) {
            GatewayState::NoTarget
        } else {
            GatewayState::Init
        }
    }

    fn drive(&mut self, cmd: Command, now_us: u64, out: &mut TxFrames) {
        if !matches!(cmd, Command::Run(_)) {
            self.zero_frames += 1;
        }
        if self.drives.command(&self.plan, cmd, now_us, out).is_err() {
            self.encode_errors = self.encode_errors.saturating_add(1);
        }
    }

    /// No law torque now: a safe stop when feedback is stale, zero torque otherwise (drives
    /// starting, an input invalid, a drive in fault: its profile recovers it, e.g. a CiA 402
    /// fault reset or ODrive's Clear_Errors, after a pause).
    ///
    /// The commander's e-stop (or its heartbeat lost) comes first: each profile's quick stop.
    /// Once the law has run, a hold is (part of) a stop: after the commander's stop or a drive
    /// fault the law restarts from its initial state when it runs again, after any other stop
    /// if it lasted `restart_after_stop_ms` (unless `keep_learned_state`: [`super::stops`]).
    fn hold(&mut self, now_us: u64, m: Masks, out: &mut TxFrames) {
        let cmd = if self.commander_stop(now_us).is_some() {
            Command::QuickStop
        } else if self.required_stale(m) != 0 {
            Command::Stop
        } else if self.started && self.target_lost(now_us) {
            Command::QuickStop
        } else {
            Command::Zero
        };
        if self.started {
            self.stops.hold(now_us, self.step);
            if cmd == Command::QuickStop || m.drive_fault != 0 {
                self.stops.restart_due();
            }
        }
        self.drive(cmd, now_us, out);
    }

    /// A commander frame at `t_us` that stops the drives acts at once, not at the next tick.
    fn on_commander(&mut self, t_us: u64, out: &mut TxFrames) {
        if let Some(st) = self.commander_stop(t_us) {
            let m = self.masks(t_us);
            self.set_state(t_us, st, m, out);
            self.hold(t_us, m, out);
            self.gap |= self.started;
        }
    }

    /// A received frame at `t_us` (µs, the receive timestamp).
    pub fn on_frame(&mut self, t_us: u64, frame: &Frame, out: &mut TxFrames) {
        if self.fault != Fault::None && t_us < self.fault_until_us {
            self.held_frames += 1;
            return;
        }
        self.end_fault_hold(t_us);
        let estimating = self.estimating();
        let accepted = if frame.id == self.pose.pose.id() && estimating {
            Some(
                self.pose
                    .on_frame(&self.plan, t_us, frame, false, &mut self.counts),
            )
        } else if frame.id == self.pose.age.id() && estimating {
            Some(
                self.pose
                    .on_frame(&self.plan, t_us, frame, true, &mut self.counts),
            )
        } else if frame.id == self.pose.pose.id() {
            let p = &mut self.pose.pose;
            Some(p.check(&self.plan, t_us, frame, &mut self.counts).is_ok())
        } else if frame.id == self.commander.id() {
            let ok = self
                .commander
                .check(&self.plan, t_us, frame, &mut self.counts)
                .is_ok();
            if ok {
                self.on_commander(t_us, out);
            }
            Some(ok)
        } else if let TargetSource::Bus(t) = &mut self.target
            && (frame.id == t.target.id() || frame.id == t.motion.id())
        {
            let motion = frame.id == t.motion.id();
            Some(t.on_frame(&self.plan, t_us, frame, motion, &mut self.counts))
        } else if frame.id == self.imu.id() {
            let ok = self
                .imu
                .check(&self.plan, t_us, frame, &mut self.counts)
                .is_ok();
            self.imu_new |= ok;
            Some(ok)
        } else {
            None
        };
        if let Some(ok) = accepted {
            self.accepted += u64::from(ok);
            return;
        }
        match self
            .drives
            .on_frame(&self.plan, t_us, frame, &mut self.counts, out)
        {
            DriveRx::NotMine => self.foreign_frames += 1,
            DriveRx::Consumed | DriveRx::Feedback(_) => self.accepted += 1,
            DriveRx::Rejected(_) => {}
        }
        if let Some(dk) = self.drives.take_cycle() {
            let h = self.drives.health(t_us);
            let steps = self.steps_run;
            self.cycle(t_us, dk, &h, out);
            self.record_cycle(h, self.steps_run != steps);
        }
    }

    /// Keeps the cycle's outcome (`health`: the drives as the cycle saw them) as the latest,
    /// and in the records while there is room (preallocated: no allocation).
    fn record_cycle(&mut self, health: Health, law_ran: bool) {
        let status = CycleStatus {
            t_s: self.step as f64 * self.dt_s,
            state: self.state,
            health,
            law_ran,
            rejected: self.counts.total(),
            stops: self.stops.counts,
            drives: self.drives.status(),
        };
        self.latest_cycle = Some(status);
        self.cycles_run += 1;
        if self.cycles.len() < self.cycles.capacity() {
            self.cycles.push(status);
        }
    }

    /// A new drive cycle, the drives' health `h` at it: control time moves on, and the law
    /// steps if everything allows.
    fn cycle(&mut self, t_us: u64, dk: u64, h: &Health, out: &mut TxFrames) {
        self.advance_clock(dk);
        let m = self.masks_with(t_us, h);
        let Some(target) = self.runnable_target(t_us, m, h, out) else {
            return;
        };
        let t_s = self.step as f64 * self.dt_s;
        self.started = true;
        self.resume_law(t_us);
        let Some(law) = self.law_step(t_s, t_us, &target, m, out) else {
            return;
        };
        self.watch_demand(&law.input, &target);
        self.set_state(t_us, GatewayState::Run, m, out);
        let cmd = if law.finite {
            Command::Run([law.output.torque_nm[0], law.output.torque_nm[1]])
        } else {
            Command::Zero
        };
        self.drive(cmd, t_us, out);
        self.steps_run += 1;
        self.record_step(&law);
    }

    /// Control time moves on by the `dk` drive cycles that passed (once the law first ran); a
    /// skipped cycle is an overrun and a gap in the law's time.
    fn advance_clock(&mut self, dk: u64) {
        self.drive_cycles += dk;
        if self.started {
            if dk > 1 {
                self.overruns = self.overruns.saturating_add(1);
                self.gap = true;
            }
            self.step += dk;
        }
    }

    /// The target of this cycle when the law may run (the drives, sensors, commander and
    /// target all allow it); otherwise the drives are held, the state says why, and `None`.
    fn runnable_target(
        &mut self,
        t_us: u64,
        m: Masks,
        h: &Health,
        out: &mut TxFrames,
    ) -> Option<TargetState> {
        let state = if self.can_run(t_us, m, h) {
            let t_s = self.step as f64 * self.dt_s;
            match self.target_at(t_s, t_us) {
                Some(target) => return Some(target),
                // A stream whose latest sample the core will not carry this far: lost, as at
                // its timeout.
                None => GatewayState::NoTarget,
            }
        } else {
            self.unhealthy_state(t_us, m, h.ready)
        };
        self.set_state(t_us, state, m, out);
        self.hold(t_us, m, out);
        self.gap |= self.started;
        None
    }

    /// The law about to step again: restarted or resumed after a stop (as the config says), or
    /// resumed across a gap in its time.
    fn resume_law(&mut self, t_us: u64) {
        let gap = std::mem::take(&mut self.gap);
        match self
            .stops
            .law_runs(t_us, self.step, self.keep_learned_state)
        {
            AfterStop::Restart => self.controller.restart_law(),
            AfterStop::Resume => self.controller.resume(),
            AfterStop::NoStop if gap => self.controller.resume(),
            AfterStop::NoStop => {}
        }
    }

    /// The controller's step at `t_s` toward `target`: what it was given and returned, or
    /// `None` when it returned no torque (the estimator waiting for its first pose, or an
    /// input refused), the drives then commanded to zero.
    fn law_step(
        &mut self,
        t_s: f64,
        t_us: u64,
        target: &TargetState,
        m: Masks,
        out: &mut TxFrames,
    ) -> Option<LawStep> {
        let (frame, direct) = if self.estimating() {
            (self.estimator_frame(t_s, t_us), None)
        } else {
            let m = self.measurement(t_s);
            (held_frame(&m), Some(m))
        };
        self.last_frame = Some(frame);
        match self.controller.step(&frame, target) {
            Ok(step) => match step.output {
                Some(output) => Some(LawStep {
                    input: step.input,
                    output,
                    finite: true,
                    estimate: step.estimate.filter(|e| e.ready),
                }),
                None => {
                    // The estimator waits for its first pose: zero torque.
                    self.waiting_steps += 1;
                    self.set_state(t_us, GatewayState::Init, m, out);
                    self.drive(Command::Zero, t_us, out);
                    None
                }
            },
            Err(StepError::Torque { torque_nm, .. }) => {
                // What the law was given: the measurement it read directly, or (the estimate
                // not being returned with a failed step) the instant and the target only.
                let input = ControlInput {
                    measurement: direct.unwrap_or(Measurement {
                        t_s,
                        ..Measurement::default()
                    }),
                    target: *target,
                    pose_rate: None,
                    noise: None,
                    slip_m_s: None,
                };
                Some(LawStep {
                    input,
                    output: ControlOutput::failed(torque_nm),
                    finite: false,
                    estimate: None,
                })
            }
            Err(StepError::Input(_)) => {
                self.refused_inputs = self.refused_inputs.saturating_add(1);
                self.gap = true; // refused before the law stepped
                self.drive(Command::Zero, t_us, out);
                None
            }
        }
    }

    /// A streamed target's demand on the wheels at the robot's heading of the step, against
    /// the declared limits (when watched).
    fn watch_demand(&mut self, input: &ControlInput, target: &TargetState) {
        if let (Some(s), TargetSource::Bus(_)) = (&mut self.stream_limits, &self.target) {
            s.demand.observe(
                &s.geometry,
                &s.limits,
                input.measurement.pose.theta_rad,
                target,
            );
        }
    }

    /// Keeps the step as the simulator records it: as the latest, and in the records while
    /// there is room (preallocated).
    fn record_step(&mut self, law: &LawStep) {
        // The drives' limits are not known here; the command is what was sent.
        let adaptation = self.controller.adaptation();
        let mut sample = Sample::of(&law.input, &law.output, law.output.torque_nm, adaptation);
        sample.estimate = law.estimate.as_ref().map(estimate_sample);
        self.latest_step = Some(sample);
        if self.records.len() < self.records.capacity() {
            self.records.push(sample);
        }
    }

    /// What arrived since the last cycle, for the estimator: the drives' encoder reading, the
    /// gyro's when an IMU frame came, a pose when one came with its age.
    fn estimator_frame(&mut self, t_s: f64, t_us: u64) -> SensorFrame {
        let wheels = self.drives.wheels();
        let count = |a: f64| self.encoders.map_or(a, |e| e.count_angle_rad(a));
        let encoders = Some(EncoderSample {
            t_s,
            angle_rad: nalgebra::Vector2::new(
                count(wheels[0].angle_rad),
                count(wheels[1].angle_rad),
            ),
            speed_rad_s: nalgebra::Vector2::new(wheels[0].speed_rad_s, wheels[1].speed_rad_s),
        });
        let gyro = std::mem::take(&mut self.imu_new).then(|| GyroSample {
            t_s,
            yaw_rate_rad_s: self.imu.value(self.sig.imu.yaw_rate),
        });
        let pose = self.pose.take(self.step, self.dt_s, t_us, self.period_us);
        SensorFrame {
            t_s,
            encoders,
            gyro,
            pose,
        }
    }

    /// The measurement the supervised inputs hold, reading by reading of the core's layout.
    fn measurement(&mut self, t_s: f64) -> Measurement {
        let wheels = self.drives.wheels();
        let mut m = Measurement {
            t_s,
            ..Measurement::default()
        };
        for ((r, src), u) in Reading::ALL
            .into_iter()
            .zip(self.sig.readings)
            .zip(&mut self.unwrap)
        {
            let value = match src {
                ReadingSource::Drive { wheel, speed: true } => wheels[wheel.index()].speed_rad_s,
                ReadingSource::Drive {
                    wheel,
                    speed: false,
                } => wheels[wheel.index()].angle_rad,
                ReadingSource::Sensor(s) => {
                    let slot = if s.input == Input::Imu {
                        &self.imu
                    } else {
                        &self.pose.pose
                    };
                    let v = slot.value(s.signal);
                    if s.single_turn { u.update(v) } else { v }
                }
            };
            m.set(r, value);
        }
        m
    }

    /// The watchdog, every control period on absolute deadlines: the drives' own periodic work
    /// (start-up, SYNC, heartbeats), then no law torque unless everything is healthy; the
    /// status frame goes out at its cycle.
    pub fn on_tick(&mut self, now_us: u64, out: &mut TxFrames) {
        self.end_fault_hold(now_us);
        if self.fault == Fault::None && self.drives.on_tick(now_us, out).is_err() {
            self.encode_errors = self.encode_errors.saturating_add(1);
        }
        let h = self.drives.health(now_us);
        let m = self.masks_with(now_us, &h);
        if !self.can_run(now_us, m, &h) {
            let st = self.unhealthy_state(now_us, m, h.ready);
            self.set_state(now_us, st, m, out);
            if self.fault == Fault::None || self.fault == Fault::Controller {
                self.hold(now_us, m, out);
            }
        }
        if now_us >= self.next_status_us {
            self.status_frame(now_us, m, out);
        }
    }

    /// A fault whose hold has passed is over: inputs count again once fresh frames arrive
    /// after it (counters and ages are forgotten).
    fn end_fault_hold(&mut self, now_us: u64) {
        if self.fault != Fault::None && now_us >= self.fault_until_us {
            self.fault = Fault::None;
            self.pose.resync();
            self.imu.resync();
            // The commander's heartbeat is lost when its timeout says so, not by a bus fault
            // shorter than it (a controller's error-warning pause would otherwise be an e-stop
            // and restart the law).
            self.commander.resync_counter();
            self.imu_new = false;
            if let TargetSource::Bus(t) = &mut self.target {
                t.resync();
            }
            self.drives.resync();
        }
    }

    /// A bus fault at `now_us`: no torque is computed or sent until it has cleared
    /// ([`Fault::hold_periods`]) and fresh, valid feedback has arrived after it.
    pub fn on_fault(&mut self, now_us: u64, fault: Fault, out: &mut TxFrames) {
        if self.fault == Fault::None || fault as u8 >= self.fault as u8 {
            self.fault = fault;
        }
        let hold_us = fault.hold_periods() * self.period_us;
        self.fault_until_us = self.fault_until_us.max(now_us.saturating_add(hold_us));
        if self.started {
            self.stops.hold(now_us, self.step);
        }
        self.drives.resync();
        let m = self.masks(now_us);
        self.set_state(now_us, GatewayState::BusFault, m, out);
    }

    /// Stopping (SIGINT/SIGTERM): the drives' safe stop and a last status.
    pub fn on_stop(&mut self, now_us: u64, out: &mut TxFrames) {
        self.drive(Command::Stop, now_us, out);
        self.state = GatewayState::Stopped;
        let m = self.masks(now_us);
        self.status_frame(now_us, m, out);
    }
}

/// One step of the law: what it was given and returned, whether its torque was finite (else
/// the drives got zero), the estimator's state when ready.
struct LawStep {
    input: ControlInput,
    output: ControlOutput,
    finite: bool,
    estimate: Option<Estimate>,
}

/// The estimator's state as the simulator records it, without the truth a gateway does not know
/// (NaN: the telemetry leaves those fields out).
fn estimate_sample(e: &Estimate) -> EstimateSample {
    EstimateSample {
        pose: e.pose,
        wheel_speed_rad_s: e.wheel_speed_rad_s,
        slip_m_s: e.slip_m_s,
        gyro_bias_rad_s: e.gyro_bias_rad_s,
        std: e.std,
        true_slip_m_s: nalgebra::Vector3::repeat(f64::NAN),
        true_gyro_bias_rad_s: f64::NAN,
        nees: f64::NAN,
    }
}

/// The latest value of every input as a frame of readings all new at `m`'s instant: what a
/// law fed directly reads (held by [`Controller::direct`], it gives the law `m` itself).
fn held_frame(m: &Measurement) -> SensorFrame {
    SensorFrame {
        t_s: m.t_s,
        encoders: Some(EncoderSample {
            t_s: m.t_s,
            angle_rad: m.wheel_angle_rad,
            speed_rad_s: m.wheel_speed_rad_s,
        }),
        gyro: Some(GyroSample {
            t_s: m.t_s,
            yaw_rate_rad_s: m.yaw_rate_rad_s,
        }),
        pose: Some(PoseSample {
            measured_at_s: m.t_s,
            pose: m.pose,
        }),
    }
}
