//! The robot node's pure core: the plant model plays the robot's drives (the configured
//! profile's drive side), its IMU and its localization. Frames and times in, frames out; no
//! socket and no clock, so the gateway core and this one close the loop in process, and the
//! SocketCAN loop (`node.rs`) only moves frames.
//!
//! What the frames carry is what the scenario's sensor models read ([`Sensors`], the same type
//! and seed as the simulator's, sampled on the plant's instants): the drives report their
//! encoders' latest count and speed estimate every cycle, the IMU frame goes out with each
//! gyro reading, the pose frame when a pose arrives (after its latency), followed by its age
//! (`WMR_PoseAge`, with the pose frame's alive counter). Without `[sensors]` every reading is
//! the plant's own, at every cycle, with age 0.
//!
//! The node is also the bus's commander (`WMR_Commander`): its heartbeat at the DBC's cycle,
//! and at once on a change of its e-stop (`estop@…` sets it; `no-commander@…` silences it).

use nalgebra::Vector2;

use super::drives::{DriveEmulator, FeedbackFaults};
use super::faults::{FaultKind, FaultPlan};
use super::planner::Planner;
use crate::can::drives::EmulatedDrives;
use crate::can::mapping::WmrSignals;
use crate::can::protocol::{CodecError, MAX_SIGNALS, Plan, PlanError};
use crate::can::sensing::SensingError;
use crate::can::sensing::check_timing;
use crate::can::{Frame, TxFrames};
use crate::config::Scenario;
use crate::model::{Measurement, Plant, PlantState, Trajectory};
use crate::sensors::{LatestSamples, SensorFrame, Sensors};

/// Why the robot node cannot run a scenario on this bus.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotSetupError {
    /// The DBC does not carry what the node needs.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The scenario's sensors cannot be carried by the bus.
    #[error(transparent)]
    Sensing(#[from] SensingError),
}

/// What the robot node did.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RobotReport {
    /// Control periods the plant ran.
    pub cycles: u64,
    /// Torque commands the drives took.
    pub commands_accepted: u64,
    /// Torque commands the drives refused (bad CRC, counter or length).
    pub commands_rejected: u64,
    /// Cycles the drives applied zero torque because no valid command came in time.
    pub watchdog_cycles: u64,
    /// The plant's pose at the end.
    pub final_pose: crate::model::Pose,
}

impl std::fmt::Display for RobotReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "robot: {} cycles, commands accepted {}, rejected {}, watchdog zero-torque cycles {}, \
             final pose ({:.4}, {:.4}, {:.4})",
            self.cycles,
            self.commands_accepted,
            self.commands_rejected,
            self.watchdog_cycles,
            self.final_pose.x_m,
            self.final_pose.y_m,
            self.final_pose.theta_rad
        )
    }
}

/// The robot: plant, sensors, drives (of any profile by default; `E` one profile's).
pub struct RobotCore<E: DriveEmulator = EmulatedDrives> {
    plan: Plan,
    sig: WmrSignals,
    plant: Plant,
    sensors: Sensors,
    /// Every sensor's latest reading (the drives report their last one every cycle).
    latest: LatestSamples,
    /// What the sensors delivered at the last `sense`.
    last_frame: Option<SensorFrame>,
    /// Bus time per model time (a pose's age goes out in bus time).
    scale: u32,
    drives: E,
    faults: Vec<FaultPlan>,
    /// Pose (and its age), IMU alive counters.
    counters: [u8; 2],
    /// The commander's alive counter, its cycle in control periods, its last e-stop.
    commander_counter: u8,
    commander_every: u64,
    commander_estop: Option<bool>,
    /// The planner it also plays, if it does.
    planner: Option<Planner>,
    substeps: u32,
    h_s: f64,
    /// The cycle the next `sense` reports.
    k: u64,
    applied: [f64; 2],
    watchdog_cycles: u64,
    /// Control periods the plant has run (since the drives were first enabled).
    cycles: u64,
    started: bool,
    drive_fault: bool,
}

impl<E: DriveEmulator> RobotCore<E> {
    /// The robot of `scenario` with its sensors, on a bus slowed `scale` times.
    pub fn new(
        scenario: &Scenario,
        plan: Plan,
        drives: E,
        faults: Vec<FaultPlan>,
        scale: u32,
    ) -> Result<RobotCore<E>, RobotSetupError> {
        let sig = WmrSignals::new(&plan)?;
        let commander_every = (u64::from(plan.messages[sig.commander.msg].cycle_us)
            / plan.control_period_us().max(1))
        .max(1);
        if let Some(s) = &scenario.sensors {
            check_timing(s, scenario.control_period_s, &plan, scale)?;
        }
        Ok(RobotCore {
            sig,
            plant: scenario.plant(),
            sensors: scenario.sensors(),
            latest: LatestSamples::default(),
            last_frame: None,
            scale: scale.max(1),
            drives,
            faults,
            counters: [0; 2],
            commander_counter: 0,
            commander_every,
            commander_estop: None,
            planner: None,
            substeps: scenario.plant_substeps,
            h_s: scenario.plant_step_s(),
            k: 0,
            applied: [0.0; 2],
            watchdog_cycles: 0,
            cycles: 0,
            started: false,
            drive_fault: false,
            plan,
        })
    }

    /// The node also plays the planner: `target` streamed on the bus (`WMR_Target`,
    /// `WMR_TargetMotion`) at the DBC's cycle, for a gateway whose config says `target = "bus"`.
    pub fn stream_target(&mut self, target: Trajectory) -> Result<(), PlanError> {
        self.planner = Some(Planner::new(&self.plan, target)?);
        Ok(())
    }

    fn on(&self, kind: FaultKind) -> bool {
        self.faults
            .iter()
            .any(|f| f.kind == kind && f.active(self.k))
    }

    /// A frame from the bus at `t_us` (commands, and whatever else the drives answer).
    pub fn on_frame(&mut self, t_us: u64, f: &Frame, out: &mut TxFrames) {
        let before = out.as_slice().len();
        self.drives.on_frame(&self.plan, t_us, f, out);
        self.repeat_since(before, out);
    }

    /// With `repeat@…` active: every frame the drives added to `out` since `before` is sent
    /// again right after, when it is feedback (`DriveEmulator::is_feedback`).
    fn repeat_since(&self, before: usize, out: &mut TxFrames) {
        if !self.on(FaultKind::Repeat) {
            return;
        }
        let added = *out;
        for f in added.as_slice().iter().skip(before) {
            if self.drives.is_feedback(f) {
                out.push(*f);
            }
        }
    }

    /// Whether the drives got a command since the last `sense` (the answer to it, in lockstep).
    pub fn answered(&self) -> bool {
        self.drives.answered()
    }

    /// What the sensors read now, as frames: a pose that arrives now and its age, a gyro
    /// reading, then the drives' feedback with the encoders' latest reading (the right drive's
    /// frame closes the cycle). Injected faults apply. The sensors sample at every call, on
    /// the plant's instants (which stand still until the drives first arm), so their readings
    /// are the simulator's whatever reaches the bus.
    pub fn sense(&mut self, out: &mut TxFrames) -> Result<(), CodecError> {
        let truth = self.plant.measure();
        let frame = self.sensors.sample(&truth);
        self.latest.update(&frame);
        self.last_frame = Some(frame);
        // The encoders sample at t = 0 (every schedule is due then), so `latest` has them.
        let enc = self
            .latest
            .encoders
            .unwrap_or(crate::sensors::EncoderSample {
                t_s: truth.t_s,
                angle_rad: truth.wheel_angle_rad,
                speed_rad_s: truth.wheel_speed_rad_s,
            });
        // Until the robot's time runs (its drives arming) the IMU repeats its reading of
        // t = 0, as the drives repeat their encoders': the bus runs, the robot's clock not yet.
        let gyro = frame.gyro.or(self.latest.gyro.filter(|_| !self.started));
        let m = Measurement {
            t_s: truth.t_s,
            wheel_angle_rad: enc.angle_rad,
            wheel_speed_rad_s: enc.speed_rad_s,
            yaw_rate_rad_s: gyro.map_or(truth.yaw_rate_rad_s, |g| g.yaw_rate_rad_s),
            pose: frame.pose.map_or(truth.pose, |p| p.pose),
        };
        self.commander(out)?;
        let target_silent = self.on(FaultKind::NoTarget);
        if let Some(p) = &mut self.planner
            && !target_silent
        {
            p.stream(&self.plan, self.k, truth.t_s, out)?;
        }
        let fault_now = self.on(FaultKind::DriveFault);
        if fault_now != self.drive_fault {
            self.drive_fault = fault_now;
            self.drives.drive_fault(fault_now);
        }
        let silent = self.on(FaultKind::Silence);
        let stale = self.on(FaultKind::StaleCounter);
        if !silent {
            let vals = self.sig.sensor_values(&self.plan, &m);
            let counter = |c: u8| if stale { c.wrapping_sub(1) & 0x0F } else { c };
            if let Some(p) = frame.pose {
                let c = counter(self.counters[0]);
                let mut age = [0.0; MAX_SIGNALS];
                age[self.sig.pose_age.age] =
                    ((truth.t_s - p.measured_at_s) * 1e6 * f64::from(self.scale)).round();
                for (msg, v) in [(self.sig.pose.msg, vals.pose), (self.sig.pose_age.msg, age)] {
                    let m = &self.plan.messages[msg];
                    let mut v = v;
                    m.saturate(&mut v);
                    out.push(m.encode(&v, c)?);
                }
                if !stale {
                    self.counters[0] = (self.counters[0] + 1) & 0x0F;
                }
            }
            if gyro.is_some() {
                let m = &self.plan.messages[self.sig.imu.msg];
                let mut v = vals.imu;
                m.saturate(&mut v);
                out.push(m.encode(&v, counter(self.counters[1]))?);
                if !stale {
                    self.counters[1] = (self.counters[1] + 1) & 0x0F;
                }
            }
            let faults = FeedbackFaults {
                drop: self.on(FaultKind::DropEnc),
                bad_crc: self.on(FaultKind::BadCrc),
                stale_counter: stale,
                bad_length: self.on(FaultKind::BadLength),
                out_of_range: self.on(FaultKind::OutOfRange),
            };
            let before = out.as_slice().len();
            self.drives.feedback(&self.plan, &m, faults, out)?;
            self.repeat_since(before, out);
        }
        self.k += 1;
        Ok(())
    }

    /// The commander's frame, at its cycle or when its e-stop changes (not while
    /// `no-commander@…` silences it).
    fn commander(&mut self, out: &mut TxFrames) -> Result<(), CodecError> {
        let estop = self.on(FaultKind::EStop);
        let due =
            self.k.is_multiple_of(self.commander_every) || self.commander_estop != Some(estop);
        if !due || self.on(FaultKind::NoCommander) {
            return Ok(());
        }
        let m = &self.plan.messages[self.sig.commander.msg];
        let mut v = [0.0; MAX_SIGNALS];
        v[self.sig.commander.estop] = f64::from(u8::from(estop));
        out.push(m.encode(&v, self.commander_counter)?);
        self.commander_counter = (self.commander_counter + 1) & 0x0F;
        self.commander_estop = Some(estop);
        Ok(())
    }

    /// What the sensors delivered at the last [`RobotCore::sense`] (before the bus's codecs).
    pub fn last_readings(&self) -> Option<&SensorFrame> {
        self.last_frame.as_ref()
    }

    /// The plant's true readings now (what the next `sense` samples).
    pub fn truth(&self) -> Measurement {
        self.plant.measure()
    }

    /// Integrates the plant over one control period with the torques the drives apply at
    /// `now_us` (zero-order hold, as the native simulator). Until the drives are first
    /// enabled the robot stands still and its scenario time does not run (the run starts when
    /// its drives are armed); afterwards time runs whatever the drives do.
    pub fn advance(&mut self, now_us: u64) {
        let a = self.drives.applied(now_us);
        self.applied = a.torque_nm;
        if a.watchdog {
            self.watchdog_cycles += 1;
        }
        self.started |= self.drives.enabled();
        if !self.started {
            return;
        }
        self.cycles += 1;
        let tau = Vector2::new(self.applied[0], self.applied[1]);
        for _ in 0..self.substeps {
            self.plant.step(self.h_s, &tau);
        }
    }

    /// The plant's state now.
    pub fn plant_state(&self) -> PlantState {
        self.plant.state()
    }

    /// The plant's time \[s\].
    pub fn t_s(&self) -> f64 {
        self.plant.t_s()
    }

    /// The torques applied over the last period [N·m].
    pub fn applied(&self) -> [f64; 2] {
        self.applied
    }

    /// The drives' cycles must be one real control period apart in lockstep (see
    /// [`DriveEmulator::paced`]).
    pub fn paced(&self) -> bool {
        self.drives.paced()
    }

    /// Control periods the plant has run.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// What the node did so far.
    pub fn report(&self) -> RobotReport {
        let c = self.drives.counts();
        RobotReport {
            cycles: self.cycles,
            commands_accepted: c.accepted,
            commands_rejected: c.rejected,
            watchdog_cycles: self.watchdog_cycles,
            final_pose: self.plant.state().pose,
        }
    }
}
