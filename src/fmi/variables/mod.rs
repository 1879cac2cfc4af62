//! The variable tables: one per model, the single source of the FMU's interface. The
//! modelDescription.xml (both FMI versions), the documentation and the get/set code are all
//! generated from or dispatched through these tables, so code and XML cannot disagree.

pub mod controller;
pub mod raw;
pub mod robot;

pub use controller::{CONTROLLER, ControllerConfig, controller_inputs};
pub use robot::{ROBOT, RobotConfig, robot_inputs};

use crate::config::Scenario;
use crate::fmi::error::FmuError;

/// What both models' configurations start from: a scenario (file or built-in) and its path,
/// which individual parameters then override.
pub trait ScenarioConfig: Sized {
    /// The configuration of `scenario` loaded from `scenario_path` (no parameters set).
    fn from_scenario(scenario_path: String, scenario: Scenario) -> Self;
    /// "" for the built-in circle, else an absolute path.
    fn scenario_path(&self) -> &str;
    /// The scenario the configuration starts from.
    fn scenario(&self) -> &Scenario;

    /// The configuration an instance starts with: the built-in circle.
    fn builtin() -> Self {
        Self::from_scenario(String::new(), crate::fmi::scenario::builtin().clone())
    }

    /// The configuration an instance starts with: the FMU's baked scenario
    /// ([`BAKED`](crate::fmi::scenario::BAKED) in its resources) if it has one, else the
    /// built-in circle.
    fn default_of(baked: Option<&Scenario>) -> Self {
        match baked {
            Some(sc) => Self::from_scenario(crate::fmi::scenario::BAKED.into(), sc.clone()),
            None => Self::builtin(),
        }
    }

    /// The configuration of the scenario a `scenario` parameter names, a relative name
    /// resolving against the FMU's `resources` folder (see [`crate::fmi::scenario::load`]).
    fn load(path: String, resources: Option<&std::path::Path>) -> Result<Self, FmuError> {
        let scenario = crate::fmi::scenario::load(&path, resources)?;
        Ok(Self::from_scenario(path, scenario))
    }
}

/// A group of variables an importer connects as one (FMI 3.0 terminalsAndIcons.xml): the
/// members are variable names of the model's table, matched by name (`plug`).
pub struct Terminal {
    /// The terminal's name.
    pub name: &'static str,
    /// What it connects.
    pub description: &'static str,
    /// Its variables' names.
    pub members: &'static [&'static str],
}

/// FMI causality (the subset these models use; FMI 3.0's `independent` time is implicit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `parameter`: set before initialization.
    Parameter,
    /// `input`: set by the importer at any communication point.
    Input,
    /// `output`: computed by the model.
    Output,
    /// Computed, neither input nor output: the state derivatives of model exchange.
    Local,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// `fixed`: constant after initialization.
    Fixed,
    /// `discrete`: changes at events (communication points) only.
    Discrete,
    /// `continuous`: changes with time.
    Continuous,
}

/// FMI `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// `exact`: the start value is the value.
    Exact,
    /// `calculated`: computed at initialization.
    Calculated,
}

impl Causality {
    /// The XML attribute's value.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

impl Variability {
    /// The XML attribute's value.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// The XML attribute's value.
    pub fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Calculated => "calculated",
        }
    }
}

/// How a variable's value is reached. `C` is the model's configuration (its parameters).
pub enum Access<C: 'static> {
    /// The i-th input (held by the instance, read by the model when it computes).
    Input(usize),
    /// The i-th output (computed by the model).
    Output(usize),
    /// The derivative of the model's i-th continuous state ([`States`] order), computed by
    /// the model at the current time, states and inputs.
    Derivative(usize),
    /// A Real parameter of the configuration.
    Real {
        /// Reads it.
        get: fn(&C) -> f64,
        /// Writes it.
        set: fn(&mut C, f64),
    },
    /// Set only with a value inside the row's `range` (checked before `set`). With an
    /// `enumeration`, the XML declares an Enumeration of that type (FMI 2.0: through the
    /// Integer functions; FMI 3.0: through the Int64 functions).
    Integer {
        /// Reads it.
        get: fn(&C) -> i32,
        /// Writes it.
        set: fn(&mut C, i32),
        /// Its enumeration type, if it is one.
        enumeration: Option<&'static EnumType>,
    },
    /// A Boolean parameter of the configuration.
    Boolean {
        /// Reads it.
        get: fn(&C) -> bool,
        /// Writes it.
        set: fn(&mut C, bool),
    },
    /// The scenario file parameter (setting it loads the file).
    Scenario,
}

/// An enumeration type (TypeDefinitions): its name and its items (name, value, description).
pub struct EnumType {
    /// The type's name.
    pub name: &'static str,
    /// What it enumerates.
    pub description: &'static str,
    /// Its items: name, value, description.
    pub items: &'static [(&'static str, i32, &'static str)],
}

/// One row of a model's table.
pub struct Var<C: 'static> {
    /// The variable's name.
    pub name: &'static str,
    /// Value reference, the same in FMI 2.0 and 3.0 (FMI 3.0's `time` is VR 0).
    pub vr: u32,
    /// Its causality.
    pub causality: Causality,
    /// Its variability.
    pub variability: Variability,
    /// Its unit (one of the tables' `UNITS`), if it has one.
    pub unit: Option<&'static str>,
    /// The unit an importer shows it in, if not `unit`.
    pub display_unit: Option<&'static str>,
    /// What it is.
    pub description: &'static str,
    /// The declared `min` and `max` (inclusive): a set outside is refused, and the values a
    /// scenario file brings are checked against them when initialization ends.
    pub range: Option<(f64, f64)>,
    /// For outputs: what else than the inputs they depend on (ModelStructure).
    pub depends: Depends,
    /// How its value is reached.
    pub access: Access<C>,
}

/// What an output or a state derivative depends on: time, the knowns of continuous time
/// (inputs and continuous states) and, at initialization, parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Depends {
    /// It changes with time at fixed inputs (FMI 3.0 lists `time`, VR 0).
    pub time: bool,
    /// The parameters its initial value depends on, by name; `None`: all of them.
    pub parameters: Option<&'static [&'static str]>,
    /// The inputs and continuous states it depends on, by name; `None`: the model's default
    /// (every controller output on every input, a robot output on none: the pose and wheel
    /// outputs are the states themselves).
    pub knowns: Option<&'static [&'static str]>,
}

impl Depends {
    /// Not an output, or an output of everything.
    pub const ALL: Depends = Depends {
        time: true,
        parameters: None,
        knowns: None,
    };
}

/// A model's continuous states (model exchange): each the name of the variable that holds it
/// and the name of its derivative's variable, in the order of the state vector.
pub type States = &'static [(&'static str, &'static str)];

/// The scalar types the FMI sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    /// A 64-bit float.
    Real,
    /// A 32-bit integer.
    Integer,
    /// An integer of an enumeration type.
    Enumeration,
    /// A boolean.
    Boolean,
    /// A string.
    String,
}

impl<C> Var<C> {
    /// The enumeration type of an Enumeration row.
    pub fn enumeration(&self) -> Option<&'static EnumType> {
        match self.access {
            Access::Integer { enumeration, .. } => enumeration,
            _ => None,
        }
    }

    /// The variable's scalar type.
    pub fn ty(&self) -> Type {
        match self.access {
            Access::Input(_) | Access::Output(_) | Access::Derivative(_) | Access::Real { .. } => {
                Type::Real
            }
            Access::Integer {
                enumeration: Some(_),
                ..
            } => Type::Enumeration,
            Access::Integer { .. } => Type::Integer,
            Access::Boolean { .. } => Type::Boolean,
            Access::Scenario => Type::String,
        }
    }

    /// Parameters and inputs carry a start value (`exact`); outputs and derivatives are
    /// calculated.
    pub fn initial(&self) -> Initial {
        match self.causality {
            Causality::Output | Causality::Local => Initial::Calculated,
            Causality::Parameter | Causality::Input => Initial::Exact,
        }
    }
}

impl<C> Var<C> {
    /// An input row: continuous, read from the instance's inputs at `index` (as
    /// [`Var::output`] but for causality and access).
    pub const fn input(
        name: &'static str,
        vr: u32,
        index: usize,
        unit: &'static str,
        display_unit: Option<&'static str>,
        description: &'static str,
    ) -> Self {
        Var {
            causality: Causality::Input,
            access: Access::Input(index),
            ..Self::output(name, vr, index, unit, display_unit, description)
        }
    }

    /// An output row: continuous, written to the instance's outputs at `index`.
    pub const fn output(
        name: &'static str,
        vr: u32,
        index: usize,
        unit: &'static str,
        display_unit: Option<&'static str>,
        description: &'static str,
    ) -> Self {
        Var {
            name,
            vr,
            causality: Causality::Output,
            variability: Variability::Continuous,
            unit: Some(unit),
            display_unit,
            description,
            range: None,
            depends: Depends::ALL,
            access: Access::Output(index),
        }
    }

    /// A state derivative row: local, continuous, the derivative of the model's `index`-th
    /// continuous state ([`States`] order); it depends on `knowns` (inputs and states, by
    /// name) and, if `time`, on time at fixed knowns.
    pub const fn derivative(
        name: &'static str,
        vr: u32,
        index: usize,
        unit: &'static str,
        description: &'static str,
        time: bool,
        knowns: &'static [&'static str],
    ) -> Self {
        Var {
            causality: Causality::Local,
            access: Access::Derivative(index),
            depends: Depends {
                time,
                parameters: None,
                knowns: Some(knowns),
            },
            ..Self::output(name, vr, index, unit, None, description)
        }
    }

    /// The row, changing only at communication points.
    pub const fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }

    /// The row with its dependencies stated (see [`Depends`]).
    pub const fn depends(mut self, time: bool, parameters: &'static [&'static str]) -> Self {
        self.depends = Depends {
            time,
            parameters: Some(parameters),
            knowns: self.depends.knowns,
        };
        self
    }

    /// The row with the inputs and states it depends on stated (see [`Depends::knowns`]).
    pub const fn knowns(mut self, knowns: &'static [&'static str]) -> Self {
        self.depends.knowns = Some(knowns);
        self
    }

    /// Whether `v` lies in the declared range (a row without one takes any finite value).
    pub fn admits(&self, v: f64) -> bool {
        self.range.is_none_or(|(lo, hi)| lo <= v && v <= hi)
    }
}

/// The largest `plant_substeps`: with the step-work bound of doStep it keeps one control
/// period's work below a second or so.
pub const PLANT_SUBSTEPS_MAX: i32 = 1_000_000;

/// The `plant_substeps` parameter row of a configuration with a `scenario` (both models).
macro_rules! substeps_param {
    ($vr:expr, $desc:expr) => {
        $crate::fmi::variables::Var {
            name: "plant_substeps",
            vr: $vr,
            causality: $crate::fmi::variables::Causality::Parameter,
            variability: $crate::fmi::variables::Variability::Fixed,
            unit: None,
            display_unit: None,
            description: $desc,
            range: Some((1.0, $crate::fmi::variables::PLANT_SUBSTEPS_MAX as f64)),
            depends: $crate::fmi::variables::Depends::ALL,
            access: $crate::fmi::variables::Access::Integer {
                // Within the declared range (checked before set): the cast is exact.
                get: |c| c.scenario.plant_substeps.min(i32::MAX as u32) as i32,
                set: |c, v| c.scenario.plant_substeps = v.max(1) as u32,
                enumeration: None,
            },
        }
    };
}
pub(crate) use substeps_param;

/// A start value, as written into the XML.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// Shorthand for a fixed Real parameter row with its declared `[min, max]`.
macro_rules! real_param {
    ($name:expr, $vr:expr, $unit:expr, $display:expr, [$min:expr, $max:expr], $desc:expr, |$c:ident| $field:expr) => {
        $crate::fmi::variables::Var {
            name: $name,
            vr: $vr,
            causality: $crate::fmi::variables::Causality::Parameter,
            variability: $crate::fmi::variables::Variability::Fixed,
            unit: $unit,
            display_unit: $display,
            description: $desc,
            range: Some(($min, $max)),
            depends: $crate::fmi::variables::Depends::ALL,
            access: $crate::fmi::variables::Access::Real {
                get: |$c| $field,
                set: |$c, v| $field = v,
            },
        }
    };
}
pub(crate) use real_param;

/// The table's start values, taken from the default configuration (the built-in circle).
pub(crate) fn start_value<C>(
    var: &Var<C>,
    config: &C,
    scenario_path: &str,
    inputs: &[f64],
) -> Option<Start> {
    Some(match &var.access {
        Access::Input(i) => Start::Real(inputs[*i]),
        Access::Output(_) | Access::Derivative(_) => return None,
        Access::Real { get, .. } => Start::Real(get(config)),
        Access::Integer { get, .. } => Start::Integer(get(config)),
        Access::Boolean { get, .. } => Start::Boolean(get(config)),
        Access::Scenario => Start::String(scenario_path.to_string()),
    })
}

/// The units the tables use, with their SI base-unit exponents (kg, m, s, rad) and display
/// units (name, factor) — the `UnitDefinitions` of both XML versions.
pub(crate) struct UnitDef {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub display: &'static [(&'static str, f64)],
}

pub(crate) const UNITS: &[UnitDef] = &[
    UnitDef {
        name: "s",
        kg: 0,
        m: 0,
        s: 1,
        rad: 0,
        display: &[("ms", 1000.0)],
    },
    UnitDef {
        name: "m",
        kg: 0,
        m: 1,
        s: 0,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "m/s",
        kg: 0,
        m: 1,
        s: -1,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "m/s2",
        kg: 0,
        m: 1,
        s: -2,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "rad",
        kg: 0,
        m: 0,
        s: 0,
        rad: 1,
        display: &[("deg", 57.29577951308232)],
    },
    UnitDef {
        name: "rad/s",
        kg: 0,
        m: 0,
        s: -1,
        rad: 1,
        display: &[("deg/s", 57.29577951308232), ("rpm", 9.549296585513721)],
    },
    UnitDef {
        name: "rad/s2",
        kg: 0,
        m: 0,
        s: -2,
        rad: 1,
        display: &[],
    },
    UnitDef {
        name: "N.m",
        kg: 1,
        m: 2,
        s: -2,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "kg",
        kg: 1,
        m: 0,
        s: 0,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "kg.m2",
        kg: 1,
        m: 2,
        s: 0,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "1/s",
        kg: 0,
        m: 0,
        s: -1,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "1/s2",
        kg: 0,
        m: 0,
        s: -2,
        rad: 0,
        display: &[],
    },
    UnitDef {
        name: "N.m.s/rad",
        kg: 1,
        m: 2,
        s: -1,
        rad: -1,
        display: &[],
    },
];
