//! One model's values behind the FMI: its configuration (parameters), the inputs the
//! importer set, and the running core — with the rules of which call may touch what when.

use std::path::Path;

use super::bytes::{self, Reader, Writer};
use super::model::Model;
use super::{Fail, Mode};
use crate::config::Scenario;
use crate::fmi::error::{FmuError, StateFormatError};
use crate::fmi::scenario;
use crate::fmi::variables::{Access, Causality, ScenarioConfig, Type, Var};

/// A parameter value the importer set: re-applied when the scenario parameter changes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Override {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// A communication step is `n` internal steps if it is within this relative tolerance of one.
pub(crate) const STEP_TOLERANCE: f64 = 1e-9;

/// The most work one doStep may do, in robot RK4 steps ([`Model::work`]): about 2–5 s of
/// CPU here. A longer step is refused (split it into several).
pub(crate) const MAX_STEP_WORK: u64 = 10_000_000;

/// One model's instance data behind the FMI: its configuration, inputs, running core and
/// experiment times.
pub struct Slot<M: Model> {
    /// The parameters' values.
    pub config: M::Config,
    /// The parameters set so far, in order (not saved in an FMU state).
    overrides: Vec<(&'static Var<M::Config>, Override)>,
    /// The inputs' values, in the table's input order.
    pub inputs: Vec<f64>,
    inputs_set: Vec<bool>,
    /// The running core, from the end of initialization on.
    pub core: Option<M>,
    /// The experiment's start time \[s\].
    pub start_time: f64,
    /// The stop time the importer defined, if it did: no step may end after it.
    pub stop_time: Option<f64>,
}

impl<M: Model> Slot<M> {
    /// A fresh instance's values: the default configuration, the start inputs.
    pub fn new(baked: Option<&Scenario>) -> Self {
        let config = M::Config::default_of(baked);
        let inputs = M::start_inputs(&config);
        Slot {
            inputs_set: vec![false; inputs.len()],
            inputs,
            config,
            overrides: Vec::new(),
            core: None,
            start_time: 0.0,
            stop_time: None,
        }
    }
}

/// A value an out-of-range message shows: an integer as it was given, a real as the shortest
/// round trip.
enum Shown {
    Int(i64),
    Real(f64),
}

impl From<i64> for Shown {
    fn from(v: i64) -> Self {
        Shown::Int(v)
    }
}

impl From<f64> for Shown {
    fn from(v: f64) -> Self {
        Shown::Real(v)
    }
}

fn out_of_range<C>(var: &Var<C>, v: impl Into<Shown>) -> FmuError {
    let (min, max) = var.range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    let integer = matches!(var.ty(), Type::Integer | Type::Enumeration);
    let show = |x: Shown| match x {
        Shown::Int(i) => i.to_string(),
        Shown::Real(x) if integer && x.is_finite() => format!("{}", x as i64),
        Shown::Real(x) => format!("{x:?}"),
    };
    let (v, min, max) = (v.into(), Shown::Real(min), Shown::Real(max));
    FmuError::OutOfRange {
        name: var.name,
        value: show(v),
        min: show(min),
        max: show(max),
    }
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Real => "Real (Float64)",
        Type::Integer => "Integer (Int32)",
        Type::Enumeration => "Enumeration (FMI 2.0 Integer, FMI 3.0 Int64)",
        Type::Boolean => "Boolean",
        Type::String => "String",
    }
}

impl<M: Model> Slot<M> {
    /// An Integer row read or written as `ty`: FMI 2.0 reaches enumerations through its
    /// Integer functions (`Type::Integer` accepts both there), FMI 3.0 through Int64.
    fn int_var(vr: u32, ty: Type, fmi2: bool) -> Result<&'static Var<M::Config>, Fail> {
        match Self::var(vr, ty) {
            Err(_) if fmi2 && ty == Type::Integer => Self::var(vr, Type::Enumeration),
            r => r,
        }
    }

    fn var(vr: u32, ty: Type) -> Result<&'static Var<M::Config>, Fail> {
        // The tables are sorted by value reference (a unit test checks it).
        let table = M::table();
        let var = table
            .binary_search_by_key(&vr, |v| v.vr)
            .map(|i| &table[i])
            .map_err(|_| Fail::error(format!("unknown value reference {vr}")))?;
        if var.ty() != ty {
            return Err(Fail::error(format!(
                "value reference {vr} (`{}`) is a {}, not a {}",
                var.name,
                type_name(var.ty()),
                type_name(ty)
            )));
        }
        Ok(var)
    }

    fn check_settable(var: &Var<M::Config>, mode: Mode) -> Result<(), Fail> {
        let ok = match var.causality {
            Causality::Parameter => matches!(mode, Mode::Instantiated | Mode::Initialization),
            Causality::Input => !matches!(mode, Mode::Terminated),
            Causality::Output | Causality::Local => false,
        };
        if ok {
            Ok(())
        } else {
            Err(Fail::error(format!(
                "`{}` ({}) cannot be set in {}",
                var.name,
                var.causality.name(),
                mode.name()
            )))
        }
    }

    /// A parameter changed: the core must be rebuilt and unset inputs take new start values.
    fn parameters_changed(&mut self) {
        self.core = None;
        let starts = M::start_inputs(&self.config);
        for (i, v) in starts.into_iter().enumerate() {
            if !self.inputs_set[i] {
                self.inputs[i] = v;
            }
        }
    }

    /// The running core, built from the configuration if needed.
    pub fn core(&mut self) -> Result<&mut M, Fail> {
        if self.core.is_none() {
            let core = M::build(&self.config, self.start_time)?;
            self.core = Some(core);
        }
        Ok(self.core.as_mut().expect("just built"))
    }

    /// Every parameter inside its declared range: what a scenario file brought is checked
    /// like what the importer set (exitInitializationMode).
    pub fn check_ranges(&self) -> Result<(), Fail> {
        for var in M::table() {
            let value = match &var.access {
                Access::Real { get, .. } => get(&self.config),
                Access::Integer { get, .. } => f64::from(get(&self.config)),
                _ => continue,
            };
            if !var.admits(value) {
                return Err(out_of_range(var, value).into());
            }
        }
        // `plant_substeps` beyond i32 reads as i32::MAX above, which is out of range too.
        Ok(())
    }

    /// The Real variable `vr` in `mode`.
    pub fn get_real(&mut self, vr: u32, mode: Mode) -> Result<f64, Fail> {
        let var = Self::var(vr, Type::Real)?;
        match &var.access {
            Access::Input(i) => Ok(self.inputs[*i]),
            Access::Output(i) => {
                if mode == Mode::Instantiated {
                    return Err(Fail::error(format!(
                        "output `{}` cannot be read before initialization mode",
                        var.name
                    )));
                }
                let inputs = std::mem::take(&mut self.inputs);
                let r = self.core().and_then(|c| Ok(c.output(*i, &inputs)?));
                self.inputs = inputs;
                r
            }
            Access::Derivative(i) => {
                if mode == Mode::Instantiated {
                    return Err(Fail::error(format!(
                        "`{}` cannot be read before initialization mode",
                        var.name
                    )));
                }
                self.core()?;
                let core = self.core.as_mut().expect("just built");
                Ok(core.derivative(*i, &self.inputs)?)
            }
            Access::Real { get, .. } => Ok(get(&self.config)),
            _ => unreachable!("typed by var()"),
        }
    }

    /// Sets the Real variable `vr` in `mode`, if it admits it.
    pub fn set_real(&mut self, vr: u32, v: f64, mode: Mode) -> Result<(), Fail> {
        let var = Self::var(vr, Type::Real)?;
        Self::check_settable(var, mode)?;
        if !v.is_finite() || !var.admits(v) {
            let why = if v.is_finite() {
                out_of_range(var, v).to_string()
            } else {
                format!("`{}` = {v:?} is not finite", var.name)
            };
            return Err(Fail::error(format!(
                "{why}: rejected, the previous value {:?} is kept",
                self.get_real(vr, mode).unwrap_or(f64::NAN)
            )));
        }
        match &var.access {
            Access::Input(i) => {
                let now_s = self.core.as_ref().map_or(self.start_time, M::time);
                M::check_input(&self.config, now_s, *i, var.name, v).map_err(|e| {
                    Fail::error(format!(
                        "{e}: rejected, the previous value {:?} is kept",
                        self.inputs[*i]
                    ))
                })?;
                self.inputs[*i] = v;
                self.inputs_set[*i] = true;
                if let Some(core) = &mut self.core {
                    core.inputs_changed();
                }
            }
            Access::Real { set, .. } => {
                set(&mut self.config, v);
                self.overrides.push((var, Override::Real(v)));
                self.parameters_changed();
            }
            _ => unreachable!("outputs are not settable"),
        }
        Ok(())
    }

    /// The Integer or Enumeration (`ty`) variable `vr`.
    pub fn get_integer(&mut self, vr: u32, ty: Type, fmi2: bool) -> Result<i32, Fail> {
        match &Self::int_var(vr, ty, fmi2)?.access {
            Access::Integer { get, .. } => Ok(get(&self.config)),
            _ => unreachable!(),
        }
    }

    /// Sets the Integer or Enumeration variable `vr` in `mode`, within its range.
    pub fn set_integer(
        &mut self,
        vr: u32,
        v: i64,
        mode: Mode,
        ty: Type,
        fmi2: bool,
    ) -> Result<(), Fail> {
        let var = Self::int_var(vr, ty, fmi2)?;
        Self::check_settable(var, mode)?;
        // Every integer variable's range lies within i32 (FMI 3.0's Int64 enumerations too).
        let in_range = i32::try_from(v).ok().filter(|&v| var.admits(f64::from(v)));
        let Some(v) = in_range else {
            return Err(Fail::error(format!(
                "{}: rejected, the previous value {} is kept",
                out_of_range(var, v),
                self.get_integer(vr, ty, fmi2)?
            )));
        };
        match &var.access {
            Access::Integer { set, .. } => {
                set(&mut self.config, v);
                self.overrides.push((var, Override::Integer(v)));
                self.parameters_changed();
                Ok(())
            }
            _ => unreachable!(),
        }
    }

    /// The Boolean variable `vr`.
    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, Fail> {
        match &Self::var(vr, Type::Boolean)?.access {
            Access::Boolean { get, .. } => Ok(get(&self.config)),
            _ => unreachable!(),
        }
    }

    /// Sets the Boolean variable `vr` in `mode`.
    pub fn set_boolean(&mut self, vr: u32, v: bool, mode: Mode) -> Result<(), Fail> {
        let var = Self::var(vr, Type::Boolean)?;
        Self::check_settable(var, mode)?;
        match &var.access {
            Access::Boolean { set, .. } => {
                set(&mut self.config, v);
                self.overrides.push((var, Override::Boolean(v)));
                self.parameters_changed();
                Ok(())
            }
            _ => unreachable!(),
        }
    }

    /// The String variable `vr`.
    pub fn get_string(&mut self, vr: u32) -> Result<String, Fail> {
        Self::var(vr, Type::String)?;
        Ok(self.config.scenario_path().to_string())
    }

    /// Loads the named scenario (a relative name from `resources`), then re-applies every
    /// parameter set so far.
    pub fn set_string(
        &mut self,
        vr: u32,
        v: &str,
        mode: Mode,
        resources: Option<&Path>,
    ) -> Result<(), Fail> {
        let var = Self::var(vr, Type::String)?;
        Self::check_settable(var, mode)?;
        let mut config = M::Config::load(v.to_string(), resources)?;
        for (var, o) in &self.overrides {
            match (&var.access, o) {
                (Access::Real { set, .. }, Override::Real(v)) => set(&mut config, *v),
                (Access::Integer { set, .. }, Override::Integer(v)) => set(&mut config, *v),
                (Access::Boolean { set, .. }, Override::Boolean(v)) => set(&mut config, *v),
                _ => unreachable!("overrides are typed"),
            }
        }
        self.config = config;
        self.parameters_changed();
        Ok(())
    }

    /// Advances from `t` by `h`: `h` must be a whole number n ≥ 1 of internal steps (within
    /// `STEP_TOLERANCE`), at most `MAX_STEP_WORK` of work, not past a defined stop time,
    /// and `t` the model's time; otherwise nothing changes.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Fail> {
        let inputs = std::mem::take(&mut self.inputs);
        let r = self.do_step_with(t, h, &inputs);
        self.inputs = inputs;
        r
    }

    fn do_step_with(&mut self, t: f64, h: f64, inputs: &[f64]) -> Result<(), Fail> {
        let stop_time = self.stop_time;
        let core = self.core()?;
        let step = core.internal_step();
        if !(h.is_finite() && h > 0.0) {
            return Err(Fail::error(format!(
                "communication step size must be finite and > 0, got {h:?}"
            )));
        }
        let n = (h / step).round();
        if n < 1.0 || (h - n * step).abs() > STEP_TOLERANCE * h {
            return Err(Fail::error(format!(
                "communication step size {h:?} s is not a whole number of internal steps of {step:?} s \
                 (set by `control_period` and `plant_substeps`; fixedInternalStepSize is the default \
                 configuration's): rejected, the FMU's state is unchanged"
            )));
        }
        // n ≤ 2^64 here only if h/step is; `as` saturates, and the bound below refuses it.
        let work = core.work(n as u64);
        if work > MAX_STEP_WORK {
            return Err(Fail::error(format!(
                "communication step size {h:?} s is {n:?} internal steps of {step:?} s, {work} units of work; \
                 one doStep does at most {MAX_STEP_WORK}: rejected, the FMU's state is unchanged \
                 (split the step)"
            )));
        }
        let now = core.time();
        if !t.is_finite() || (t - now).abs() > 1e-3 * step {
            return Err(Fail::error(format!(
                "communication point {t:?} s is not the FMU's time {now:?} s"
            )));
        }
        // Far from 0 a double cannot hold t + h: the step would not advance time (at 1e22 s
        // a millisecond is below the resolution) and the next doStep would repeat it.
        let advanced = (now + h) - now;
        if (advanced - h).abs() > 1e-3 * step {
            return Err(Fail::error(format!(
                "at {now:?} s a step of {h:?} s advances time by {advanced:?} s (the time is \
                 beyond what a double resolves at this step): rejected, the FMU's state is unchanged"
            )));
        }
        if let Some(stop) = stop_time
            && t + h > stop + 1e-3 * step
        {
            return Err(Fail::error(format!(
                "a step from {t:?} s by {h:?} s ends after the stop time {stop:?} s: rejected, \
                 the FMU's state is unchanged"
            )));
        }
        Ok(core.advance(n as u64, inputs)?)
    }

    /// The whole instance as bytes: configuration, inputs and the core's state.
    pub fn serialize(&self, mode: Mode) -> Result<Vec<u8>, Fail> {
        let mut w = Writer::default();
        w.bytes.extend_from_slice(bytes::MAGIC);
        w.u32(bytes::VERSION);
        w.u32(M::KIND as u32);
        w.u32(mode as u32);
        w.f64(self.start_time);
        w.f64(self.stop_time.unwrap_or(f64::INFINITY));
        w.str(&scenario::encode(self.config.scenario())?);
        w.str(self.config.scenario_path());
        w.f64s(&M::config_words(&self.config));
        w.f64s(&self.inputs);
        let bits = self
            .inputs_set
            .iter()
            .enumerate()
            .fold(0u32, |b, (i, s)| b | (u32::from(*s) << i));
        w.u32(bits);
        match &self.core {
            Some(core) => {
                let words = core.state_words();
                // Only finite numbers restore: refuse now rather than hand out a state that
                // setFMUState would refuse (doSteps are transactional, so this does not occur).
                if let Some(v) = words.iter().find(|v| !v.is_finite()) {
                    return Err(Fail::error(format!(
                        "the model's state holds {v:?}: it is not saved"
                    )));
                }
                w.u32(1);
                w.f64s(&words);
            }
            None => {
                w.u32(0);
                w.f64s(&[]);
            }
        }
        Ok(w.finish())
    }

    /// Rebuilds an instance from [`Slot::serialize`]'s bytes; returns it and its mode.
    pub fn deserialize(data: &[u8]) -> Result<(Self, Mode), Fail> {
        Ok(Self::read(data)?)
    }

    fn read(data: &[u8]) -> Result<(Self, Mode), FmuError> {
        let mut r = Reader::new(data);
        r.magic()?;
        let version = r.u32()?;
        if version != bytes::VERSION {
            return Err(StateFormatError::Version {
                found: version,
                expected: bytes::VERSION,
            }
            .into());
        }
        // Nothing of a damaged state is parsed (a flipped bit in the scenario's text could
        // make it one no file gives).
        let mut r = Reader::new(bytes::checked(data)?);
        r.magic()?;
        r.u32()?;
        let kind = r.u32()?;
        if kind != M::KIND as u32 {
            return Err(StateFormatError::WrongModel {
                found: kind,
                expected: M::KIND.name(),
            }
            .into());
        }
        let code = r.u32()?;
        let mode = Mode::from_code(code).ok_or(StateFormatError::BadMode(code))?;
        let start_time = r.f64()?;
        let stop_time = Some(r.f64()?).filter(|t| t.is_finite());
        let sc = scenario::decode(&r.str()?).map_err(StateFormatError::from)?;
        let path = r.str()?;
        let config = M::config_from(sc, path, &r.f64s()?)?;
        let inputs = r.f64s()?;
        let expected = M::INPUT_COUNT;
        if inputs.len() != expected || inputs.iter().any(|v| !v.is_finite()) {
            return Err(StateFormatError::Inputs.into());
        }
        let bits = r.u32()?;
        let has_core = r.u32()?;
        let words = r.f64s()?;
        r.end()?;
        let mut slot: Slot<M> = Slot {
            inputs_set: (0..inputs.len()).map(|i| bits & (1 << i) != 0).collect(),
            inputs,
            config,
            overrides: Vec::new(),
            core: None,
            start_time,
            stop_time,
        };
        // A running core was built from a valid configuration: check it again before
        // rebuilding. Without one, the configuration restores as it was (exitInitialization
        // checks it, as it would have).
        if has_core == 1 {
            scenario::validate(slot.config.scenario())?;
            let mut core = M::build_valid_scenario(&slot.config, start_time)?;
            core.set_state_words(&words)?;
            slot.core = Some(core);
        }
        Ok((slot, mode))
    }
}
