//! An FMU instance, whichever FMI version calls it: the model behind it, its mode (the FMI
//! state machine), its logger and its serializable state.

pub(crate) mod bytes;
pub(crate) mod calls;
pub(crate) mod controller;
pub(crate) mod exchange;
pub(crate) mod log;
pub(crate) mod model;
pub(crate) mod robot;
pub(crate) mod slot;

use std::ffi::CString;
use std::path::PathBuf;

use crate::config::Scenario;
use crate::fmi::error::{FmuError, StateFormatError};
use crate::fmi::identity::{FmiVersion, Interface};
use crate::fmi::variables::{ScenarioConfig, Type};
pub use calls::Call;

pub use controller::Controller;
pub use log::{Callback, Logger};
pub use model::Model;
// The models' names are their identity (`fmi::identity`); kept here too, where instances are
// made.
pub use crate::fmi::identity::ModelKind;
pub use robot::Robot;
pub use slot::Slot;

/// The FMI status codes, `fmi2Status` and `fmi3Status` (the same numbers in 2.0 and 3.0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The call succeeded.
    Ok = 0,
    /// It succeeded, with a message worth reading.
    Warning = 1,
    /// Its result cannot be used (a step refused); the instance can go on.
    Discard = 2,
    /// It failed; the instance can be reset or freed.
    Error = 3,
    /// It failed and the instance cannot be used any more.
    Fatal = 4,
}

/// A call that did not succeed: its status and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Fail {
    /// The status the C function returns.
    pub status: Status,
    /// What the importer's logger is told.
    pub message: String,
}

impl Fail {
    /// A failure with status `Error`.
    pub fn error(message: impl Into<String>) -> Fail {
        Fail {
            status: Status::Error,
            message: message.into(),
        }
    }
}

impl From<FmuError> for Fail {
    fn from(e: FmuError) -> Fail {
        Fail::error(e.to_string())
    }
}

impl From<StateFormatError> for Fail {
    fn from(e: StateFormatError) -> Fail {
        FmuError::from(e).into()
    }
}

/// The FMI state machines' modes: co-simulation steps in Step Mode, model exchange
/// alternates Event Mode and Continuous-Time Mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// After instantiation, before initialization.
    Instantiated = 0,
    /// Initialization Mode.
    Initialization = 1,
    /// Step Mode (co-simulation).
    Step = 2,
    /// After terminate.
    Terminated = 3,
    /// Event Mode (model exchange).
    Event = 4,
    /// Continuous-Time Mode (model exchange).
    ContinuousTime = 5,
}

impl Mode {
    /// The mode's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Instantiated => "the instantiated state",
            Mode::Initialization => "initialization mode",
            Mode::Step => "step mode",
            Mode::Terminated => "the terminated state",
            Mode::Event => "event mode",
            Mode::ContinuousTime => "continuous-time mode",
        }
    }

    /// The mode of its code (its discriminant), if one is.
    pub fn from_code(code: u32) -> Option<Mode> {
        [
            Mode::Instantiated,
            Mode::Initialization,
            Mode::Step,
            Mode::Terminated,
            Mode::Event,
            Mode::ContinuousTime,
        ]
        .into_iter()
        .find(|m| *m as u32 == code)
    }

    /// Whether an instance of `interface` can be in this mode.
    pub fn belongs_to(self, interface: Interface) -> bool {
        match self {
            Mode::Step => interface == Interface::CoSimulation,
            Mode::Event | Mode::ContinuousTime => interface == Interface::ModelExchange,
            Mode::Instantiated | Mode::Initialization | Mode::Terminated => true,
        }
    }
}

/// Either model. (An instance lives on the heap; the size difference does not matter.)
#[allow(clippy::large_enum_variant)]
pub enum AnyModel {
    /// `WmrController`.
    Controller(Slot<Controller>),
    /// `WmrRobot`.
    Robot(Slot<Robot>),
}

/// Calls `$body` with `$s` bound to the instance's slot, whichever model it is.
macro_rules! with_slot {
    ($model:expr, $s:ident => $body:expr) => {
        match $model {
            $crate::fmi::instance::AnyModel::Controller($s) => $body,
            $crate::fmi::instance::AnyModel::Robot($s) => $body,
        }
    };
}
// Beyond this module: for the C functions (fmi3/exports.rs).
#[cfg(feature = "fmi")]
pub(crate) use with_slot;

impl AnyModel {
    /// A fresh model of `kind`: the baked scenario's configuration, if any, else the circle's.
    pub fn new(kind: ModelKind, baked: Option<&Scenario>) -> AnyModel {
        match kind {
            ModelKind::Controller => AnyModel::Controller(Slot::new(baked)),
            ModelKind::Robot => AnyModel::Robot(Slot::new(baked)),
        }
    }

    /// Which model it is.
    pub fn kind(&self) -> ModelKind {
        match self {
            AnyModel::Controller(_) => ModelKind::Controller,
            AnyModel::Robot(_) => ModelKind::Robot,
        }
    }

    /// A model of `kind` rebuilt from [`Slot::serialize`]'s bytes, and its mode.
    pub fn deserialize(kind: ModelKind, bytes: &[u8]) -> Result<(AnyModel, Mode), Fail> {
        Ok(match kind {
            ModelKind::Controller => {
                let (s, mode) = Slot::deserialize(bytes)?;
                (AnyModel::Controller(s), mode)
            }
            ModelKind::Robot => {
                let (s, mode) = Slot::deserialize(bytes)?;
                (AnyModel::Robot(s), mode)
            }
        })
    }
}

/// A saved FMU state: the serialized bytes themselves (no pointer into the instance), so
/// get/set and serialize/deserialize are the same thing.
pub struct SavedState {
    /// The serialized state (checked by its CRC-32 when restored).
    pub bytes: Vec<u8>,
}

/// One FMU instance: its fields are the glue's (`pub(crate)`), so the importer's calls reach
/// the model only through the call table.
pub struct Instance {
    pub(crate) logger: Logger,
    /// Which standard's rules apply (the table of [`calls`]).
    pub(crate) version: FmiVersion,
    /// Co-simulation or model exchange (the robot only).
    pub(crate) interface: Interface,
    pub(crate) mode: Mode,
    pub(crate) model: AnyModel,
    /// The unzipped FMU's `resources` folder, if the importer named it at instantiation.
    pub(crate) resources: Option<PathBuf>,
    /// The scenario baked into the FMU (its default configuration), read at instantiation.
    pub(crate) baked: Option<Scenario>,
    /// After a panic the instance's values cannot be trusted: every call but reset,
    /// set-state and free fails.
    pub(crate) poisoned: bool,
    /// Strings handed out by GetString stay valid until the next call.
    // Only the C string getters (feature `fmi`) read it.
    #[cfg_attr(not(feature = "fmi"), allow(dead_code))]
    pub(crate) strings: Vec<CString>,
}

/// Checks a start or stop time the importer passed.
fn finite_time(what: &str, t: f64) -> Result<f64, Fail> {
    if t.is_finite() {
        Ok(t)
    } else {
        Err(Fail::error(format!("{what} {t:?} is not finite")))
    }
}

impl Instance {
    /// A new instance, its configuration the baked scenario's if there is one.
    pub fn new(
        kind: ModelKind,
        (version, interface): (FmiVersion, Interface),
        resources: Option<PathBuf>,
        baked: Option<Scenario>,
        logger: Logger,
    ) -> Instance {
        Instance {
            logger,
            version,
            interface,
            mode: Mode::Instantiated,
            model: AnyModel::new(kind, baked.as_ref()),
            resources,
            baked,
            poisoned: false,
            strings: Vec::new(),
        }
    }

    /// Logs `message` to the importer under the category `logEvents`.
    pub fn log_event(&self, message: &str) {
        self.logger.log(Status::Ok, "logEvents", message);
    }

    /// Logs a failure under its status's category and returns its status.
    pub fn report(&self, function: &str, fail: &Fail) -> Status {
        self.logger.log(
            fail.status,
            log::status_category(fail.status),
            &format!("{function}: {}", fail.message),
        );
        fail.status
    }

    /// Fails unless the standard allows `call` in the instance's mode ([`Call::allowed`]).
    pub fn require(&self, call: Call) -> Result<(), Fail> {
        if self.poisoned {
            return Err(Fail::error(
                "the instance failed internally; reset it, restore a state or free it",
            ));
        }
        let allowed = call.allowed(self.version, self.interface);
        if allowed.contains(self.mode) {
            Ok(())
        } else if allowed.is_empty() {
            Err(Fail::error(format!(
                "{} is not a function of {} (this instance was instantiated for it)",
                call.name(),
                self.interface.name()
            )))
        } else {
            Err(Fail::error(format!(
                "{} is not allowed in {}",
                call.name(),
                self.mode.name()
            )))
        }
    }

    /// Start and stop time: `stop` < `start` is refused, nothing is changed then.
    fn set_times(&mut self, start: f64, stop: Option<f64>) -> Result<(), Fail> {
        let start = finite_time("start time", start)?;
        let stop = stop.map(|t| finite_time("stop time", t)).transpose()?;
        if let Some(stop) = stop
            && stop < start
        {
            return Err(Fail::error(format!(
                "stop time {stop:?} s is before the start time {start:?} s"
            )));
        }
        with_slot!(&mut self.model, s => {
            s.start_time = start;
            s.stop_time = stop;
            s.core = None;
        });
        Ok(())
    }

    /// FMI 2.0 sets start and stop time in SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Fail> {
        self.require(Call::SetupExperiment)?;
        self.set_times(start, stop)
    }

    /// FMI 3.0 passes start and stop time here; FMI 2.0 passes `None` (SetupExperiment's
    /// stand).
    pub fn enter_initialization(&mut self, times: Option<(f64, Option<f64>)>) -> Result<(), Fail> {
        self.require(Call::EnterInitializationMode)?;
        if let Some((start, stop)) = times {
            self.set_times(start, stop)?;
        }
        let start_time = with_slot!(&mut self.model, s => {
            s.core = None;
            s.start_time
        });
        self.mode = Mode::Initialization;
        self.log_event(&format!("initialization mode at t = {start_time:?} s"));
        Ok(())
    }

    /// Checks every parameter against its declared range, then builds the model; a
    /// co-simulation instance goes to Step Mode, a model-exchange one to Event Mode.
    pub fn exit_initialization(&mut self) -> Result<(), Fail> {
        self.require(Call::ExitInitializationMode)?;
        let sensors = with_slot!(&self.model, s => s.config.scenario().sensors.is_some());
        if sensors && self.interface == Interface::ModelExchange {
            return Err(Fail::error(
                "the scenario declares `[sensors]`: their models are sampled at the control \
                 instants, which only co-simulation steps; model exchange has no such \
                 instants (use the co-simulation interface, or a scenario without `[sensors]`)",
            ));
        }
        with_slot!(&mut self.model, s => {
            s.check_ranges()?;
            s.core().map(|_| ())
        })?;
        self.mode = match self.interface {
            Interface::CoSimulation => Mode::Step,
            Interface::ModelExchange => Mode::Event,
        };
        self.log_event(self.mode.name());
        Ok(())
    }

    /// fmi2/fmi3Terminate: to the terminated state.
    pub fn terminate(&mut self) -> Result<(), Fail> {
        self.require(Call::Terminate)?;
        self.mode = Mode::Terminated;
        self.log_event("terminated");
        Ok(())
    }

    /// fmi2/fmi3Reset: back to the instantiated state with the default configuration (the baked
    /// scenario or the built-in circle).
    pub fn reset(&mut self) {
        self.model = AnyModel::new(self.model.kind(), self.baked.as_ref());
        self.mode = Mode::Instantiated;
        self.poisoned = false;
        self.log_event("reset");
    }

    /// fmi2/fmi3DoStep: from `t` by `h` \[s\].
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Fail> {
        self.require(Call::DoStep)?;
        with_slot!(&mut self.model, s => s.do_step(t, h))
    }

    /// fmi2/fmi3GetFMUState: the instance's state as bytes.
    pub fn save(&self) -> Result<SavedState, Fail> {
        if self.poisoned {
            return Err(Fail::error(
                "the instance failed internally; its state is not saved",
            ));
        }
        let bytes = with_slot!(&self.model, s => s.serialize(self.mode))?;
        Ok(SavedState { bytes })
    }

    /// Restores a saved state (of this model and interface, from this process or another).
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), Fail> {
        let (model, mode) = AnyModel::deserialize(self.model.kind(), bytes)?;
        if !mode.belongs_to(self.interface) {
            return Err(Fail::error(format!(
                "the state was saved in {}, which a {} instance does not have",
                mode.name(),
                self.interface.name()
            )));
        }
        self.model = model;
        self.mode = mode;
        self.poisoned = false;
        self.log_event("FMU state restored");
        Ok(())
    }

    /// The Real (Float64) variable `vr`.
    pub fn get_real(&mut self, vr: u32) -> Result<f64, Fail> {
        self.require(Call::GetValues)?;
        let mode = self.mode;
        with_slot!(&mut self.model, s => s.get_real(vr, mode))
    }

    /// Sets the Real (Float64) variable `vr`, if the mode admits it.
    pub fn set_real(&mut self, vr: u32, v: f64) -> Result<(), Fail> {
        self.require(Call::SetValues)?;
        let mode = self.mode;
        with_slot!(&mut self.model, s => s.set_real(vr, v, mode))
    }

    /// FMI 2.0 Integer (integers and enumerations) or FMI 3.0 Int32 (integers).
    pub fn get_integer(&mut self, vr: u32) -> Result<i32, Fail> {
        self.get_int(vr, Type::Integer)
    }

    /// Sets the Integer variable `vr` (FMI 2.0: an Enumeration too).
    pub fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), Fail> {
        self.set_int(vr, i64::from(v), Type::Integer)
    }

    /// FMI 3.0 Int64: the enumerations.
    pub fn get_enumeration(&mut self, vr: u32) -> Result<i64, Fail> {
        self.get_int(vr, Type::Enumeration).map(i64::from)
    }

    /// Sets the Enumeration variable `vr` (FMI 3.0, through Int64).
    pub fn set_enumeration(&mut self, vr: u32, v: i64) -> Result<(), Fail> {
        // The value as given: the range check (and its message) sees it whole.
        self.set_int(vr, v, Type::Enumeration)
    }

    fn get_int(&mut self, vr: u32, ty: Type) -> Result<i32, Fail> {
        self.require(Call::GetValues)?;
        let fmi2 = self.version == FmiVersion::Fmi2;
        with_slot!(&mut self.model, s => s.get_integer(vr, ty, fmi2))
    }

    fn set_int(&mut self, vr: u32, v: i64, ty: Type) -> Result<(), Fail> {
        self.require(Call::SetValues)?;
        let (mode, fmi2) = (self.mode, self.version == FmiVersion::Fmi2);
        with_slot!(&mut self.model, s => s.set_integer(vr, v, mode, ty, fmi2))
    }

    /// The Boolean variable `vr`.
    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, Fail> {
        self.require(Call::GetValues)?;
        with_slot!(&mut self.model, s => s.get_boolean(vr))
    }

    /// Sets the Boolean variable `vr`.
    pub fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), Fail> {
        self.require(Call::SetValues)?;
        let mode = self.mode;
        with_slot!(&mut self.model, s => s.set_boolean(vr, v, mode))
    }

    /// The String variable `vr` (the scenario parameter).
    pub fn get_string(&mut self, vr: u32) -> Result<String, Fail> {
        self.require(Call::GetValues)?;
        with_slot!(&mut self.model, s => s.get_string(vr))
    }

    /// Sets the String variable `vr` (loads the scenario it names).
    pub fn set_string(&mut self, vr: u32, v: &str) -> Result<(), Fail> {
        self.require(Call::SetValues)?;
        let mode = self.mode;
        let resources = self.resources.as_deref();
        with_slot!(&mut self.model, s => s.set_string(vr, v, mode, resources))
    }

    /// The model's time, if it runs.
    pub fn time(&self) -> Option<f64> {
        with_slot!(&self.model, s => s.core.as_ref().map(|c| c.time()))
    }
}
