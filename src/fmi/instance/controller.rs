//! The running `WmrController`: a law, its clock, and the pending outputs for the current
//! inputs.
//!
//! Direct feedthrough without stepping twice: the first output read after the inputs (or the
//! time) changed runs the law on a copy of its state (a plain-data clone, no heap) and keeps
//! the copy as *pending*; `doStep` commits the pending copy, so τ(t) is computed from the
//! measurement at t exactly once, as in the native loop.
//!
//! After a step, until the inputs are set again, the outputs are those of the last period
//! stepped: the torque that was applied over it (the zero-order hold's value).

use nalgebra::Vector2;

use super::model::{Model, ModelKind};
use crate::config::Scenario;
use crate::fmi::error::{FmuError, StateFormatError};
use crate::fmi::variables::controller::{LAW_CODE_MAX, output as o};
use crate::fmi::variables::{CONTROLLER, ControllerConfig, ScenarioConfig, Var, controller_inputs};
use crate::laws::{AnyLaw, ControlInput, ControlOutput, Law, LawContext};
use crate::model::{RobotParams, Trajectory};

pub struct Controller {
    /// The committed law and the pending copy, `laws[active]` and `laws[1 - active]`:
    /// committing flips the index instead of moving the (large) laws.
    laws: [AnyLaw; 2],
    active: usize,
    /// The outputs of `pending` for the current inputs and time, if computed.
    pending_out: Option<ControlOutput>,
    /// The outputs of the last period stepped, shown until the inputs change.
    held: Option<ControlOutput>,
    t_s: f64,
    dt_s: f64,
    substeps: u32,
    h_s: f64,
    target: Trajectory,
    target_from_inputs: bool,
}

impl Controller {
    /// The law's input for the instance's inputs (in the core's flat layout) at the
    /// controller's time.
    fn control_input(&self, u: &[f64]) -> ControlInput {
        let mut values = [0.0; ControlInput::COUNT];
        values.iter_mut().zip(u).for_each(|(v, x)| *v = *x);
        let mut input = ControlInput::from_array(self.t_s, &values);
        if !self.target_from_inputs {
            input.target = self.target.at(self.t_s);
        }
        input
    }

    /// The outputs for the current inputs, computed once per instant.
    pub fn pending(&mut self, inputs: &[f64]) -> Result<ControlOutput, FmuError> {
        if let Some(out) = self.pending_out {
            return Ok(out);
        }
        let input = self.control_input(inputs);
        let [a, b] = &mut self.laws;
        let (law, pending) = if self.active == 0 { (a, b) } else { (b, a) };
        copy_law(pending, law);
        let out = pending.step_checked(&input)?;
        self.pending_out = Some(out);
        Ok(out)
    }
}

impl Controller {
    /// One period: commit the pending law step (computed now if need be), advance the clock
    /// the way the plant's does (`plant_substeps` additions of period/substeps), so the times
    /// — and the scenario target evaluated at them — match the robot's bit for bit.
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

/// `dst = src.clone()` variant by variant: copies only the variant's bytes, not the whole
/// (largest-variant-sized) enum. (The laws' derived `clone_from` is `*self = src.clone()`:
/// a temporary of the variant's size, unless the optimizer elides it.)
fn copy_law(dst: &mut AnyLaw, src: &AnyLaw) {
    match (dst, src) {
        (AnyLaw::Ch4(d), AnyLaw::Ch4(s)) => d.clone_from(s),
        (AnyLaw::Ch3(d), AnyLaw::Ch3(s)) => d.clone_from(s),
        (AnyLaw::Ch2(d), AnyLaw::Ch2(s)) => d.clone_from(s),
        (AnyLaw::Baseline(d), AnyLaw::Baseline(s)) => d.clone_from(s),
        (d, s) => d.clone_from(s),
    }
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
        Ok(Controller {
            laws: [law.clone(), law],
            active: 0,
            pending_out: None,
            held: None,
            t_s: start_time_s,
            dt_s,
            substeps: sc.plant_substeps,
            h_s: sc.plant_step_s(),
            target: sc.target,
            target_from_inputs: config.target_from_inputs,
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
    /// additions count as one more.
    fn work(&self, n: u64) -> u64 {
        n.saturating_mul(1 + u64::from(self.substeps) / 100)
    }

    fn output(&mut self, index: usize, inputs: &[f64]) -> Result<f64, FmuError> {
        let out = match self.held {
            Some(out) => out,
            None => self.pending(inputs)?,
        };
        let s = out.s_rad_s.unwrap_or_else(Vector2::zeros);
        Ok(match index {
            o::TAU_R => out.torque_nm[0],
            o::TAU_L => out.torque_nm[1],
            o::E1 => out.e_m[0],
            o::E2 => out.e_m[1],
            o::S1 => s[0],
            o::S2 => s[1],
            _ => return Err(FmuError::NoSuchOutput(index)),
        })
    }

    fn inputs_changed(&mut self) {
        self.pending_out = None;
        self.held = None;
    }

    /// One law step per control period with the inputs held ([`Controller::advance_one`]).
    ///
    /// A failure (a non-finite torque) in period k leaves everything as before the call: one
    /// period fails before it commits; over several, the law's state at the start is kept
    /// aside (a copy only then) and put back.
    fn advance(&mut self, n: u64, inputs: &[f64]) -> Result<(), FmuError> {
        if n == 1 {
            return self.advance_one(inputs);
        }
        let before = (
            self.laws[self.active].clone(),
            self.active,
            self.t_s,
            self.held,
        );
        for _ in 0..n {
            if let Err(e) = self.advance_one(inputs) {
                // The pending copy was overwritten: it is recomputed (the same bits) when read.
                let (law, active, t_s, held) = before;
                self.active = active;
                copy_law(&mut self.laws[active], &law);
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
        ]
    }

    fn config_from(
        scenario: Scenario,
        path: String,
        w: &[f64],
    ) -> Result<ControllerConfig, StateFormatError> {
        let [m, ig, a, r, b, iw, law, tfi] = w else {
            return Err(StateFormatError::ConfigLength {
                what: "controller",
                got: w.len(),
                expected: 8,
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
        Ok(c)
    }

    /// `[t, held flag (0 none, 1 with s, 2 without), τ_R, τ_L, e1, e2, s1, s2, law…]`.
    fn state_words(&self) -> Vec<f64> {
        let mut w = vec![self.t_s];
        match self.held {
            None => w.extend([0.0; 7]),
            Some(o) => {
                let s = o.s_rad_s.unwrap_or_else(Vector2::zeros);
                let flag = if o.s_rad_s.is_some() { 1.0 } else { 2.0 };
                w.extend([
                    flag,
                    o.torque_nm[0],
                    o.torque_nm[1],
                    o.e_m[0],
                    o.e_m[1],
                    s[0],
                    s[1],
                ]);
            }
        }
        w.extend(crate::state::state_words(&self.laws[self.active]));
        w
    }

    fn set_state_words(&mut self, words: &[f64]) -> Result<(), StateFormatError> {
        if words.len() < 8 || words[..8].iter().any(|v| !v.is_finite()) {
            return Err(StateFormatError::Controller(
                "missing or non-finite time and outputs",
            ));
        }
        let (head, law) = words.split_at(8);
        let held = match head[1] {
            0.0 => None,
            flag @ (1.0 | 2.0) => Some(ControlOutput {
                torque_nm: Vector2::new(head[2], head[3]),
                e_m: Vector2::new(head[4], head[5]),
                s_rad_s: (flag == 1.0).then(|| Vector2::new(head[6], head[7])),
                ..ControlOutput::default()
            }),
            _ => return Err(StateFormatError::Controller("bad held-output flag")),
        };
        crate::state::set_state_words(&mut self.laws[self.active], law)?;
        self.t_s = head[0];
        self.held = held;
        self.pending_out = None;
        Ok(())
    }
}
