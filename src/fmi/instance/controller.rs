//! The running `WmrController`: the core's [`control::Controller`] (a law and what feeds it),
//! its clock, and the pending outputs for the current inputs.
//!
//! What feeds the law is the `inputs` parameter's: the state inputs directly (the plant's
//! state, or an estimate made outside), or the raw sensor inputs through the scenario's
//! estimator. Raw inputs hold the latest reading of each kind with its time stamp; a
//! [`FrameAssembler`] turns them back into the frames the robot's sensors delivered (a
//! reading is new when its stamp is later than the last one taken), so the controller steps
//! exactly as the native loop's.
//!
//! Direct feedthrough without stepping twice: the first output read after the inputs (or the
//! time) changed steps a copy of the controller (copied into storage kept for it, so no heap
//! allocation) and keeps the copy as *pending*; `doStep` commits the pending copy, so τ(t) is
//! computed from the readings at t exactly once, as in the native loop.
//!
//! After a step, until the inputs are set again, the outputs are those of the last period
//! stepped: the torque that was applied over it (the zero-order hold's value).

use nalgebra::Vector2;

use super::model::Model;
use crate::config::Scenario;
use crate::control::{self, ControllerStep};
use crate::fmi::error::{FmuError, StateFormatError};
use crate::fmi::identity::ModelKind;
use crate::fmi::variables::controller::{
    INPUTS_RAW, INPUTS_STATE, LAW_CODE_MAX, input as i, output as o,
};
use crate::fmi::variables::{
    CONTROLLER, ControllerConfig, ScenarioConfig, Var, controller_inputs, raw,
};
use crate::laws::{AnyLaw, LawContext};
use crate::model::{Pose, RobotParams, TargetState, Trajectory};
use crate::sensors::{EncoderSample, FrameAssembler, GyroSample, PoseSample, SensorFrame};

/// The outputs' values, in [`output`](o) order.
type Outputs = [f64; o::COUNT];

/// `WmrController`'s running core: the laws behind the FMI.
pub struct Controller {
    /// The committed controller and the pending copy, `controllers[active]` and
    /// `controllers[1 − active]`: committing flips the index instead of moving them.
    controllers: [control::Controller; 2],
    /// The frame assembler that goes with each (raw inputs; unused with state inputs).
    assemblers: [FrameAssembler; 2],
    active: usize,
    /// Where a step over several periods keeps the committed controller, to put it back if
    /// a period fails (copied into, never reallocated).
    spare: control::Controller,
    /// The outputs of `pending` for the current inputs and time, if computed.
    pending_out: Option<Outputs>,
    /// The outputs of the last period stepped, shown until the inputs change.
    held: Option<Outputs>,
    t_s: f64,
    /// The time the instance started at: a raw reading stamped before it is none yet.
    start_s: f64,
    dt_s: f64,
    substeps: u32,
    h_s: f64,
    target: Trajectory,
    target_from_inputs: bool,
    raw_inputs: bool,
}

/// The outputs of one controller step: τ, e, s of the law (0 while the estimator waits, and
/// s for a law without one), whether it ran, and what the law was given.
fn outputs_of(step: &ControllerStep) -> Outputs {
    let mut y = [0.0; o::COUNT];
    if let Some(out) = &step.output {
        let s = out.s_rad_s.unwrap_or_else(Vector2::zeros);
        y[o::TAU_R] = out.torque_nm[0];
        y[o::TAU_L] = out.torque_nm[1];
        y[o::E1] = out.e_m[0];
        y[o::E2] = out.e_m[1];
        y[o::S1] = s[0];
        y[o::S2] = s[1];
        y[o::READY] = 1.0;
    }
    let m = &step.input.measurement;
    y[o::EST_X] = m.pose.x_m;
    y[o::EST_Y] = m.pose.y_m;
    y[o::EST_THETA] = m.pose.theta_rad;
    y[o::EST_WHEEL_SPEED_R] = m.wheel_speed_rad_s[0];
    y[o::EST_WHEEL_SPEED_L] = m.wheel_speed_rad_s[1];
    if let Some(e) = &step.estimate {
        y[o::EST_SLIP_R] = e.slip_m_s[0];
        y[o::EST_SLIP_L] = e.slip_m_s[1];
        y[o::EST_SLIP_LATERAL] = e.slip_m_s[2];
        y[o::EST_GYRO_BIAS] = e.gyro_bias_rad_s;
    }
    y
}

/// The state inputs at `t_s` as a frame of exact readings, all taken now: the law is fed them
/// as they are (`HeldReadings` of a full frame is the measurement itself).
fn state_frame(t_s: f64, u: &[f64]) -> SensorFrame {
    SensorFrame {
        t_s,
        encoders: Some(EncoderSample {
            t_s,
            angle_rad: Vector2::new(u[i::WHEEL_ANGLE_R], u[i::WHEEL_ANGLE_L]),
            speed_rad_s: Vector2::new(u[i::WHEEL_SPEED_R], u[i::WHEEL_SPEED_L]),
        }),
        gyro: Some(GyroSample {
            t_s,
            yaw_rate_rad_s: u[i::YAW_RATE],
        }),
        pose: Some(PoseSample {
            measured_at_s: t_s,
            pose: Pose {
                x_m: u[i::X],
                y_m: u[i::Y],
                theta_rad: u[i::THETA],
            },
        }),
    }
}

impl Controller {
    /// The target's motion now: from the inputs, or the scenario's trajectory at the
    /// controller's time.
    fn target_now(&self, u: &[f64]) -> TargetState {
        if self.target_from_inputs {
            let mut d = [0.0; 6];
            d.copy_from_slice(&u[i::TARGET_X..=i::TARGET_AY]);
            TargetState::from_array(&d)
        } else {
            self.target.at(self.t_s)
        }
    }

    /// The law's next step does not follow its last one by a period (a face that held the
    /// drives, a gap): [`control::Controller::resume`] on the committed controller.
    pub fn resume(&mut self) {
        self.controllers[self.active].resume();
        self.pending_out = None;
        self.held = None;
    }

    /// The outputs for the current inputs, computed once per instant on the pending copy.
    pub fn pending(&mut self, inputs: &[f64]) -> Result<Outputs, FmuError> {
        if let Some(out) = self.pending_out {
            return Ok(out);
        }
        let target = self.target_now(inputs);
        let [a, b] = &mut self.controllers;
        let (committed, pending) = if self.active == 0 { (a, b) } else { (b, a) };
        pending.clone_from(committed);
        let mut assembler = self.assemblers[self.active];
        let frame = if self.raw_inputs {
            let latest = raw::from_values(&inputs[i::RAW..i::COUNT], self.start_s);
            assembler.frame(self.t_s, &latest)
        } else {
            state_frame(self.t_s, inputs)
        };
        let step = pending.step(&frame, &target)?;
        self.assemblers[1 - self.active] = assembler;
        let out = outputs_of(&step);
        self.pending_out = Some(out);
        Ok(out)
    }

    /// One period: commit the pending step (computed now if need be), advance the clock the
    /// way the plant's does (`plant_substeps` additions of period/substeps), so the times —
    /// and the scenario target evaluated at them — match the robot's bit for bit.
    fn advance_one(&mut self, inputs: &[f64]) -> Result<(), FmuError> {
        let out = self.pending(inputs)?;
        self.active = 1 - self.active;
        self.pending_out = None;
        self.held = Some(out);
        for _ in 0..self.substeps {
            self.t_s += self.h_s;
        }
        Ok(())
    }
}

/// The words of a core controller's evolving state (law, estimator, held torque).
fn controller_words(c: &control::Controller) -> Vec<f64> {
    let mut copy = c.clone();
    let mut words = Vec::new();
    copy.visit_state(&mut |v| words.push(*v));
    words
}

impl Model for Controller {
    type Config = ControllerConfig;
    const KIND: ModelKind = ModelKind::Controller;

    fn terminals() -> &'static [crate::fmi::variables::Terminal] {
        crate::fmi::variables::controller::CONTROLLER_TERMINALS
    }

    fn table() -> &'static [Var<ControllerConfig>] {
        CONTROLLER
    }

    fn start_inputs(config: &ControllerConfig) -> Vec<f64> {
        controller_inputs(config)
    }

    const INPUT_COUNT: usize = i::COUNT;

    /// With raw inputs, a reading stamped after the controller's time is refused: it cannot
    /// have been taken yet (the robot's stamps are its own clock's, the same sums).
    fn check_input(
        config: &ControllerConfig,
        now_s: f64,
        index: usize,
        name: &'static str,
        v: f64,
    ) -> Result<(), FmuError> {
        let stamp = index
            .checked_sub(i::RAW)
            .is_some_and(|k| raw::STAMPS.contains(&k));
        if config.raw_inputs() && stamp && v > now_s + raw::STAMP_TOLERANCE_S {
            return Err(FmuError::FutureStamp {
                name,
                stamp_s: v,
                now_s,
            });
        }
        Ok(())
    }

    fn build_valid_scenario(
        config: &ControllerConfig,
        start_time_s: f64,
    ) -> Result<Self, FmuError> {
        let sc = &config.scenario;
        config.nominal.validate().map_err(FmuError::Nominal)?;
        let dt_s = sc.control_period_s;
        let ctx = LawContext {
            nominal: config.nominal,
            ..sc.law_context()
        };
        let law = AnyLaw::new(config.law_kind(), &sc.laws, &ctx)?;
        // As `Scenario::controller`, with the law's nominal robot the parameters' and the
        // estimator only for raw inputs: state inputs are the state, fed directly.
        let controller = match (&sc.sensors, config.raw_inputs()) {
            (Some(sensors), true) => control::Controller::estimated(
                law,
                &sc.estimator_config(),
                sensors,
                &config.nominal,
                dt_s,
            ),
            _ => control::Controller::direct(law),
        };
        Ok(Controller {
            controllers: [controller.clone(), controller.clone()],
            assemblers: [FrameAssembler::default(); 2],
            active: 0,
            spare: controller,
            pending_out: None,
            held: None,
            t_s: start_time_s,
            start_s: start_time_s,
            dt_s,
            substeps: sc.plant_substeps,
            h_s: sc.plant_step_s(),
            target: sc.target.clone(),
            target_from_inputs: config.target_from_inputs,
            raw_inputs: config.raw_inputs(),
        })
    }

    fn time(&self) -> f64 {
        self.t_s
    }

    fn internal_step(&self) -> f64 {
        self.dt_s
    }

    fn internal_step_of(config: &ControllerConfig) -> f64 {
        config.scenario.control_period_s
    }

    /// A law step costs about as much as an RK4 step of the robot; a hundred clock
    /// additions count as one more; the estimator with its pending copy (≈ 60 kB of state
    /// history for realistic-sensing), twenty more: `cargo bench --bench fmu` measured a raw
    /// sensor period through the C ABI at 3.2–5.6 µs against 0.8–1.8 µs for the bare core
    /// controller (both on a loaded 2-core VM), where an RK4 step is 0.2–0.5 µs.
    fn work(&self, n: u64) -> u64 {
        let estimator = if self.controllers[0].estimator().is_some() {
            ESTIMATOR_WORK
        } else {
            0
        };
        n.saturating_mul(1 + u64::from(self.substeps) / 100 + estimator)
    }

    fn output(&mut self, index: usize, inputs: &[f64]) -> Result<f64, FmuError> {
        let out = match self.held {
            Some(out) => out,
            None => self.pending(inputs)?,
        };
        out.get(index).copied().ok_or(FmuError::NoSuchOutput(index))
    }

    fn inputs_changed(&mut self) {
        self.pending_out = None;
        self.held = None;
    }

    /// One controller step per control period with the inputs held
    /// (`Controller::advance_one`).
    ///
    /// A failure (a non-finite torque) in period k leaves everything as before the call: one
    /// period fails before it commits; over several, the committed controller at the start
    /// is kept aside (copied into `spare`) and put back.
    fn advance(&mut self, n: u64, inputs: &[f64]) -> Result<(), FmuError> {
        if n == 1 {
            return self.advance_one(inputs);
        }
        self.spare.clone_from(&self.controllers[self.active]);
        let before = (
            self.assemblers[self.active],
            self.active,
            self.t_s,
            self.held,
        );
        for _ in 0..n {
            if let Err(e) = self.advance_one(inputs) {
                // The pending copy was overwritten: it is recomputed (the same bits) when read.
                let (assembler, active, t_s, held) = before;
                self.active = active;
                self.controllers[active].clone_from(&self.spare);
                self.assemblers[active] = assembler;
                (self.t_s, self.held, self.pending_out) = (t_s, held, None);
                return Err(e);
            }
        }
        Ok(())
    }

    fn config_words(config: &ControllerConfig) -> Vec<f64> {
        let n = &config.nominal;
        vec![
            n.mass_kg,
            n.yaw_inertia_kg_m2,
            n.com_offset_m,
            n.wheel_radius_m,
            n.half_track_m,
            n.wheel_inertia_kg_m2,
            f64::from(config.law),
            if config.target_from_inputs { 1.0 } else { 0.0 },
            f64::from(config.inputs),
        ]
    }

    fn config_from(
        scenario: Scenario,
        path: String,
        w: &[f64],
    ) -> Result<ControllerConfig, StateFormatError> {
        let [m, ig, a, r, b, iw, law, tfi, inputs] = w else {
            return Err(StateFormatError::ConfigLength {
                what: "controller",
                got: w.len(),
                expected: 9,
            });
        };
        let mut c = ControllerConfig::from_scenario(path, scenario);
        c.nominal = RobotParams {
            mass_kg: *m,
            yaw_inertia_kg_m2: *ig,
            com_offset_m: *a,
            wheel_radius_m: *r,
            half_track_m: *b,
            wheel_inertia_kg_m2: *iw,
        };
        if law.fract() != 0.0 || !(-1.0..=f64::from(LAW_CODE_MAX)).contains(law) {
            return Err(StateFormatError::LawCode(*law));
        }
        c.law = *law as i32;
        c.target_from_inputs = *tfi != 0.0;
        c.inputs = match *inputs {
            x if x == f64::from(INPUTS_STATE) => INPUTS_STATE,
            x if x == f64::from(INPUTS_RAW) => INPUTS_RAW,
            _ => return Err(StateFormatError::Controller("bad inputs code")),
        };
        Ok(c)
    }

    /// `[t, held flag (0 none, 1 held), the held outputs…, the frame assembler's three
    /// stamps, the controller's state (law, estimator, held torque)…]`.
    fn state_words(&self) -> Vec<f64> {
        let mut w = vec![self.t_s];
        match self.held {
            None => w.extend([0.0; 1 + o::COUNT]),
            Some(out) => {
                w.push(1.0);
                w.extend(out);
            }
        }
        let mut assembler = self.assemblers[self.active];
        assembler.visit_state(&mut |v| w.push(*v));
        w.extend(controller_words(&self.controllers[self.active]));
        w
    }

    fn set_state_words(&mut self, words: &[f64]) -> Result<(), StateFormatError> {
        const HEAD: usize = 2 + o::COUNT + 3;
        if words.len() < HEAD || words[..HEAD].iter().any(|v| !v.is_finite()) {
            return Err(StateFormatError::Controller(
                "missing or non-finite time, outputs and stamps",
            ));
        }
        let (head, rest) = words.split_at(HEAD);
        let held = match head[1] {
            0.0 => None,
            1.0 => {
                let mut out = [0.0; o::COUNT];
                out.copy_from_slice(&head[2..2 + o::COUNT]);
                Some(out)
            }
            _ => return Err(StateFormatError::Controller("bad held-output flag")),
        };
        let expected = controller_words(&self.controllers[self.active]).len();
        if rest.len() != expected {
            return Err(crate::state::StateError::Length {
                expected,
                got: rest.len(),
            }
            .into());
        }
        if let Some((k, v)) = rest.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(crate::state::StateError::NotFinite {
                index: HEAD + k,
                value: *v,
            }
            .into());
        }
        let mut stamps = head[2 + o::COUNT..].iter();
        let mut assembler = FrameAssembler::default();
        assembler.visit_state(&mut |v| *v = *stamps.next().expect("three stamps"));
        let mut values = rest.iter();
        let committed = &mut self.controllers[self.active];
        committed.visit_state(&mut |v| *v = *values.next().expect("length checked"));
        self.assemblers[self.active] = assembler;
        self.t_s = head[0];
        self.held = held;
        self.pending_out = None;
        Ok(())
    }
}

/// The estimator's work per period in robot RK4 steps, with its pending copy (see
/// [`Controller::work`]).
const ESTIMATOR_WORK: u64 = 20;
