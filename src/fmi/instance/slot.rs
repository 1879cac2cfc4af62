//! One model's values behind the FMI: its configuration (parameters), the inputs the
//! importer set, and the running core — with the rules of which call may touch what when.

use super::bytes::{self, Reader, Writer};
use super::model::Model;
use super::{Fail, Mode};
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
pub const STEP_TOLERANCE: f64 = 1e-9;

pub struct Slot<M: Model> {
    pub config: M::Config,
    /// The parameters set so far, in order (not saved in an FMU state).
    overrides: Vec<(&'static Var<M::Config>, Override)>,
    pub inputs: Vec<f64>,
    inputs_set: Vec<bool>,
    pub core: Option<M>,
    pub start_time: f64,
}

impl<M: Model> Default for Slot<M> {
    fn default() -> Self {
        let config = M::Config::builtin();
        let inputs = M::start_inputs(&config);
        Slot {
            inputs_set: vec![false; inputs.len()],
            inputs,
            config,
            overrides: Vec::new(),
            core: None,
            start_time: 0.0,
        }
    }
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Real => "Real (Float64)",
        Type::Integer => "Integer (Int32)",
        Type::Boolean => "Boolean",
        Type::String => "String",
    }
}

impl<M: Model> Slot<M> {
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
            Causality::Output => false,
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
            let core = M::build(&self.config, self.start_time).map_err(Fail::error)?;
            self.core = Some(core);
        }
        Ok(self.core.as_mut().expect("just built"))
    }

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
                let r = self
                    .core()
                    .and_then(|c| c.output(*i, &inputs).map_err(Fail::error));
                self.inputs = inputs;
                r
            }
            Access::Real { get, .. } => Ok(get(&self.config)),
            _ => unreachable!("typed by var()"),
        }
    }

    pub fn set_real(&mut self, vr: u32, v: f64, mode: Mode) -> Result<(), Fail> {
        let var = Self::var(vr, Type::Real)?;
        Self::check_settable(var, mode)?;
        if !v.is_finite() {
            return Err(Fail::error(format!(
                "`{}` = {v} is not finite: rejected, the previous value {} is kept",
                var.name,
                self.get_real(vr, mode).unwrap_or(f64::NAN)
            )));
        }
        match &var.access {
            Access::Input(i) => {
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

    pub fn get_integer(&mut self, vr: u32) -> Result<i32, Fail> {
        match &Self::var(vr, Type::Integer)?.access {
            Access::Integer { get, .. } => Ok(get(&self.config)),
            _ => unreachable!(),
        }
    }

    pub fn set_integer(&mut self, vr: u32, v: i32, mode: Mode) -> Result<(), Fail> {
        let var = Self::var(vr, Type::Integer)?;
        Self::check_settable(var, mode)?;
        match &var.access {
            Access::Integer { set, .. } => {
                set(&mut self.config, v).map_err(Fail::error)?;
                self.overrides.push((var, Override::Integer(v)));
                self.parameters_changed();
                Ok(())
            }
            _ => unreachable!(),
        }
    }

    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, Fail> {
        match &Self::var(vr, Type::Boolean)?.access {
            Access::Boolean { get, .. } => Ok(get(&self.config)),
            _ => unreachable!(),
        }
    }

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

    pub fn get_string(&mut self, vr: u32) -> Result<String, Fail> {
        Self::var(vr, Type::String)?;
        Ok(self.config.scenario_path().to_string())
    }

    /// Loads the named scenario, then re-applies every parameter set so far.
    pub fn set_string(&mut self, vr: u32, v: &str, mode: Mode) -> Result<(), Fail> {
        let var = Self::var(vr, Type::String)?;
        Self::check_settable(var, mode)?;
        let mut config = M::Config::load(v.to_string()).map_err(Fail::error)?;
        for (var, o) in &self.overrides {
            match (&var.access, o) {
                (Access::Real { set, .. }, Override::Real(v)) => set(&mut config, *v),
                (Access::Integer { set, .. }, Override::Integer(v)) => {
                    set(&mut config, *v).map_err(Fail::error)?
                }
                (Access::Boolean { set, .. }, Override::Boolean(v)) => set(&mut config, *v),
                _ => unreachable!("overrides are typed"),
            }
        }
        self.config = config;
        self.parameters_changed();
        Ok(())
    }

    /// Advances from `t` by `h`: `h` must be a whole number n ≥ 1 of internal steps (within
    /// [`STEP_TOLERANCE`]) and `t` the model's time; otherwise nothing changes.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Fail> {
        let inputs = std::mem::take(&mut self.inputs);
        let r = self.do_step_with(t, h, &inputs);
        self.inputs = inputs;
        r
    }

    fn do_step_with(&mut self, t: f64, h: f64, inputs: &[f64]) -> Result<(), Fail> {
        let core = self.core()?;
        let step = core.internal_step();
        if !(h.is_finite() && h > 0.0) {
            return Err(Fail::error(format!(
                "communication step size must be finite and > 0, got {h}"
            )));
        }
        let n = (h / step).round();
        if n < 1.0 || (h - n * step).abs() > STEP_TOLERANCE * h {
            return Err(Fail::error(format!(
                "communication step size {h} s is not a whole number of internal steps of {step} s: \
                 rejected, the FMU's state is unchanged"
            )));
        }
        let now = core.time();
        if !t.is_finite() || (t - now).abs() > 1e-3 * step {
            return Err(Fail::error(format!(
                "communication point {t} s is not the FMU's time {now} s"
            )));
        }
        core.advance(n as u64, inputs).map_err(Fail::error)
    }

    /// The whole instance as bytes: configuration, inputs and the core's state.
    pub fn serialize(&self, mode: Mode) -> Result<Vec<u8>, Fail> {
        let mut w = Writer::default();
        w.bytes.extend_from_slice(bytes::MAGIC);
        w.u32(bytes::VERSION);
        w.u32(M::KIND as u32);
        w.u32(mode as u32);
        w.f64(self.start_time);
        w.str(&scenario::encode(self.config.scenario()).map_err(Fail::error)?);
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
                w.u32(1);
                w.f64s(&core.state_words());
            }
            None => {
                w.u32(0);
                w.f64s(&[]);
            }
        }
        Ok(w.bytes)
    }

    /// Rebuilds an instance from [`Slot::serialize`]'s bytes; returns it and its mode.
    pub fn deserialize(data: &[u8]) -> Result<(Self, Mode), Fail> {
        Self::read(data).map_err(|e| Fail::error(format!("cannot restore FMU state: {e}")))
    }

    fn read(data: &[u8]) -> Result<(Self, Mode), String> {
        let mut r = Reader::new(data);
        r.magic()?;
        let version = r.u32()?;
        if version != bytes::VERSION {
            return Err(format!(
                "format version {version}, this FMU reads {}",
                bytes::VERSION
            ));
        }
        let kind = r.u32()?;
        if kind != M::KIND as u32 {
            return Err(format!(
                "state of model code {kind}, this instance is {}",
                M::KIND.name()
            ));
        }
        let mode = Mode::from_code(r.u32()?).ok_or("bad mode")?;
        let start_time = r.f64()?;
        // Validated here: the core below is built without validating it again.
        let sc = scenario::decode(&r.str()?)?;
        let path = r.str()?;
        let config = M::config_from(sc, path, &r.f64s()?)?;
        let inputs = r.f64s()?;
        let expected = M::start_inputs(&config).len();
        if inputs.len() != expected || inputs.iter().any(|v| !v.is_finite()) {
            return Err("bad inputs".into());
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
        };
        if has_core == 1 {
            let mut core = M::build_valid_scenario(&slot.config, start_time)?;
            core.set_state_words(&words)?;
            slot.core = Some(core);
        }
        Ok((slot, mode))
    }
}
