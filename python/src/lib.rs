//! `wmr._wmr`: the Python face of the core. It only translates: Python values in, the core's
//! functions called with the GIL released, Python values out. Every error becomes an
//! exception (a panic too: PyO3 turns it into `pyo3_runtime.PanicException`, never an abort).
//!
//! The friendly API (`wmr.simulate`, `wmr.campaign.run`, …) is the Python package around this
//! module (`python/wmr/`); the names here that start with `_` are its plumbing.

use std::path::{Path, PathBuf};

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use wmr::campaign::{self, Campaign, Known, Options, Report};
use wmr::config::{Scenario, ScenarioError as CoreScenarioError};
use wmr::fmi::instance::{self as fmu, Mode, Model, Slot};
use wmr::fmi::variables::controller::{INPUTS_RAW, INPUTS_STATE, input as ci, output as co};
use wmr::fmi::variables::raw;
use wmr::fmi::variables::robot::{input as ri, output as ro};
use wmr::laws::LawKind;
use wmr::model::{Reading, TargetComponent};
use wmr::sim::{LawReport, Run, run_with_ablation, write_csv};

create_exception!(
    _wmr,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be run: `field` names the field at fault (`laws.ch4.rho`), \
     `path` the file (or `<dict>`)."
);
create_exception!(
    _wmr,
    ControlError,
    PyRuntimeError,
    "A controller or plant step the core refused (a non-finite torque, a time that is not the \
     model's): nothing changed."
);
create_exception!(
    _wmr,
    CampaignError,
    PyValueError,
    "A campaign that cannot be read, run or resumed."
);

// ---------------------------------------------------------------------------------------
// Errors

fn scenario_error(py: Python<'_>, e: &CoreScenarioError, path: &Path) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let value = err.value(py);
    let _ = value.setattr("field", e.field());
    let _ = value.setattr("path", path.display().to_string());
    err
}

fn law_of(name: &str) -> PyResult<LawKind> {
    name.parse::<LawKind>().map_err(|_| {
        let names: Vec<&str> = LawKind::ALL.iter().map(|l| l.name()).collect();
        PyValueError::new_err(format!(
            "`law`: unknown law {name:?}; one of {}",
            names.join(", ")
        ))
    })
}

// ---------------------------------------------------------------------------------------
// TOML and JSON values <-> Python

fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, toml_to_py(py, v)?)?;
    }
    Ok(d)
}

/// A Python value as TOML, `at` its dotted key (named in a type error).
fn py_to_toml(v: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(py_to_table(d, at)?));
    }
    if v.cast::<PyList>().is_ok() || v.cast::<PyTuple>().is_ok() {
        let mut out = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            out.push(py_to_toml(&x?, &format!("{at}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    if v.cast::<PyFloat>().is_ok() {
        return Ok(toml::Value::Float(v.extract::<f64>()?));
    }
    if v.cast::<PyInt>().is_ok() {
        return Ok(toml::Value::Integer(v.extract::<i64>()?));
    }
    // NumPy scalars and other numbers: an index is an integer, anything with __float__ a float.
    if v.hasattr("__index__")?
        && let Ok(i) = v.extract::<i64>()
    {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(ScenarioError::new_err(format!(
        "`{at}`: a {} is not a scenario value (bool, int, float, str, list or dict)",
        v.get_type().name()?
    )))
    .inspect_err(|e: &PyErr| {
        Python::attach(|py| {
            let _ = e.value(py).setattr("field", at);
            let _ = e.value(py).setattr("path", "<dict>");
        });
    })
}

fn py_to_table(d: &Bound<'_, PyDict>, at: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("`{at}`: a scenario's keys are strings, got {k}"))
        })?;
        let path = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        t.insert(key, py_to_toml(&v, &path)?);
    }
    Ok(t)
}

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

// ---------------------------------------------------------------------------------------
// Scenarios

/// Where a scenario comes from: the built-in circle, a file, or a table (a dict).
fn scenario_of(py: Python<'_>, source: Option<&Bound<'_, PyAny>>) -> PyResult<Scenario> {
    let Some(source) = source.filter(|s| !s.is_none()) else {
        return Ok(Scenario::builtin_circle());
    };
    if let Ok(d) = source.cast::<PyDict>() {
        let table = py_to_table(d, "")?;
        let origin = std::env::current_dir().unwrap_or_default().join("<dict>");
        return py
            .detach(|| Scenario::from_table_at(table, &origin))
            .map_err(|e| scenario_error(py, &e, Path::new("<dict>")));
    }
    let path: PathBuf = source.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "`scenario`: a path (str or os.PathLike), a dict from wmr.load_scenario or None, \
             not a {}",
            source
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    py.detach(|| Scenario::load(&path))
        .map_err(|e| scenario_error(py, &e, &path))
}

/// A scenario file's table, `base` resolved.
#[pyfunction]
fn _load_scenario<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let table = py
        .detach(|| Scenario::resolved_table(&path))
        .map_err(|e| scenario_error(py, &e, &path))?;
    // Parse it now too, so a file that loads is a file that runs.
    let checked = table.clone();
    py.detach(|| Scenario::from_table_at(checked, &path))
        .map_err(|e| scenario_error(py, &e, &path))?;
    table_to_py(py, &table)
}

/// The built-in circle as a table.
#[pyfunction]
fn _builtin_scenario<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let table = toml::Table::try_from(Scenario::builtin_circle())
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    table_to_py(py, &table)
}

// ---------------------------------------------------------------------------------------
// Simulation

/// A run's CSV columns (the simulator's own CSV, read back): names and little-endian f64
/// bytes, NaN for an empty cell.
fn columns(run: &Run) -> Result<Vec<(String, Vec<u8>)>, String> {
    let mut csv = Vec::new();
    write_csv(run, &mut csv).map_err(|e| e.to_string())?;
    let text = String::from_utf8(csv).map_err(|e| e.to_string())?;
    let mut lines = text.lines();
    let header = lines.next().ok_or("an empty CSV")?;
    let names: Vec<&str> = header.split(',').collect();
    let mut cols: Vec<Vec<u8>> = vec![Vec::with_capacity(8 * run.samples.len()); names.len()];
    for (row, line) in lines.enumerate() {
        let mut n = 0;
        for (col, cell) in cols.iter_mut().zip(line.split(',')) {
            let v = if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse::<f64>()
                    .map_err(|e| format!("CSV row {row}: {cell:?}: {e}"))?
            };
            col.extend_from_slice(&v.to_le_bytes());
            n += 1;
        }
        if n != names.len() {
            return Err(format!("CSV row {row} has {n} cells, not {}", names.len()));
        }
    }
    Ok(names.into_iter().map(str::to_owned).zip(cols).collect())
}

/// `[(law, report, columns)]` of `laws` on the scenario, with the ablation as `wmr compare`.
type LawRuns = Vec<(LawKind, LawReport, Vec<(String, Vec<u8>)>)>;

fn run_laws(sc: &Scenario, laws: &[LawKind]) -> Result<LawRuns, String> {
    laws.iter()
        .map(|&law| {
            let (run, report) = run_with_ablation(sc, law).map_err(|e| e.to_string())?;
            Ok((law, report, columns(&run)?))
        })
        .collect()
}

/// `{"scenario", "laws": {law: report as `wmr compare --json`}, "series": {law: [(column,
/// bytes)]}, "default_law"}`.
#[pyfunction]
#[pyo3(signature = (scenario=None, laws=None))]
fn _run<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    laws: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario_of(py, scenario)?;
    let laws: Vec<LawKind> = match laws {
        None => vec![sc.default_law],
        Some(names) => names.iter().map(|n| law_of(n)).collect::<PyResult<_>>()?,
    };
    if laws.is_empty() {
        return Err(PyValueError::new_err("`laws`: name at least one law"));
    }
    let runs = py
        .detach(|| run_laws(&sc, &laws))
        .map_err(PyRuntimeError::new_err)?;
    let reports: std::collections::BTreeMap<&str, &LawReport> =
        runs.iter().map(|(l, r, _)| (l.name(), r)).collect();
    let value =
        wmr::sim::json::to_value(&reports).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("scenario", &sc.name)?;
    out.set_item("default_law", sc.default_law.name())?;
    out.set_item("laws", json_to_py(py, &value)?)?;
    let series = PyDict::new(py);
    for (law, _, cols) in &runs {
        let list = PyList::empty(py);
        for (name, bytes) in cols {
            list.append((name, PyBytes::new(py, bytes)))?;
        }
        series.set_item(law.name(), list)?;
    }
    out.set_item("series", series)?;
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Controller and plant

/// Reads `names.len()` floats from a mapping (by name, `keys` the names as Python strings,
/// interned once) or a sequence (in `names`' order); every value must be finite.
fn read_floats<const N: usize>(
    what: &str,
    obj: &Bound<'_, PyAny>,
    names: &[&'static str; N],
    keys: &[Py<PyString>],
) -> PyResult<[f64; N]> {
    let py = obj.py();
    let mut out = [0.0; N];
    let number = |v: &Bound<'_, PyAny>, name: &str| -> PyResult<f64> {
        if let Ok(f) = v.cast::<PyFloat>() {
            return Ok(f.value());
        }
        v.extract::<f64>().map_err(|_| {
            PyTypeError::new_err(format!("`{what}.{name}`: a number, got {}", type_name(v)))
        })
    };
    if let Ok(d) = obj.cast::<PyDict>() {
        for ((slot, name), key) in out.iter_mut().zip(names).zip(keys) {
            let v = d
                .get_item(key.bind(py))?
                .ok_or_else(|| PyValueError::new_err(format!("`{what}`: missing `{name}`")))?;
            *slot = number(&v, name)?;
        }
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() != N {
            return Err(wrong_length(what, names, t.len()));
        }
        for (i, (slot, name)) in out.iter_mut().zip(names).enumerate() {
            *slot = number(&t.get_item(i)?, name)?;
        }
    } else {
        if obj.cast::<PyString>().is_ok() {
            return Err(PyTypeError::new_err(format!(
                "`{what}`: a dict or a sequence of {N} numbers, not a str"
            )));
        }
        let len = obj.len().map_err(|_| {
            PyTypeError::new_err(format!(
                "`{what}`: a dict or a sequence of {N} numbers, got {}",
                type_name(obj)
            ))
        })?;
        if len != N {
            return Err(wrong_length(what, names, len));
        }
        for (i, (slot, name)) in out.iter_mut().zip(names).enumerate() {
            *slot = number(&obj.get_item(i)?, name)?;
        }
    }
    if let Some((name, v)) = names.iter().zip(out).find(|(_, v)| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "`{what}.{name}` = {v:?} is not finite"
        )));
    }
    Ok(out)
}

fn wrong_length(what: &str, names: &[&str], got: usize) -> PyErr {
    PyValueError::new_err(format!(
        "`{what}`: {} values ({}), got {got}",
        names.len(),
        names.join(", ")
    ))
}

fn interned(py: Python<'_>, names: &[&str]) -> Vec<Py<PyString>> {
    names
        .iter()
        .map(|n| PyString::intern(py, n).unbind())
        .collect()
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

const READINGS: [&str; Reading::COUNT] = {
    let mut names = [""; Reading::COUNT];
    let mut i = 0;
    while i < Reading::COUNT {
        names[i] = Reading::ALL[i].name();
        i += 1;
    }
    names
};

/// The target's components without the `target_` prefix: `x_m`, `vx_m_s`, …
const TARGET: [&str; TargetComponent::COUNT] =
    ["x_m", "y_m", "vx_m_s", "vy_m_s", "ax_m_s2", "ay_m_s2"];

const TORQUES: [&str; 2] = ["tau_r_nm", "tau_l_nm"];

/// The raw sensor readings with their stamps, as the FMUs name them (`encoder_angle_R`, …,
/// `pose_t`): what `Plant.sensors()` gives and a raw-sensors `Controller.step` takes.
const SENSORS: [&str; raw::COUNT] = raw::NAMES;

/// The estimate a raw-sensors controller hands its law (`Controller.estimate()`), named as
/// the CSV's `est_*` columns without the prefix, by the FMU's output it is read from.
const ESTIMATE: [(&str, usize); 9] = [
    ("x_m", co::EST_X),
    ("y_m", co::EST_Y),
    ("theta_rad", co::EST_THETA),
    ("phi_dot_r_rad_s", co::EST_WHEEL_SPEED_R),
    ("phi_dot_l_rad_s", co::EST_WHEEL_SPEED_L),
    ("slip_r_m_s", co::EST_SLIP_R),
    ("slip_l_m_s", co::EST_SLIP_L),
    ("slip_lateral_m_s", co::EST_SLIP_LATERAL),
    ("gyro_bias_rad_s", co::EST_GYRO_BIAS),
];

fn fail(e: fmu::Fail) -> PyErr {
    ControlError::new_err(e.message)
}

/// The law of a scenario as the FMU's `WmrController` runs it: `step(t_s, measurement,
/// target)` gives the wheel torques. With `inputs="state"` (the default) the measurement is
/// the plant's state, fed to the law directly; with `inputs="raw_sensors"` it is the raw
/// sensor readings (`wmr.SENSOR_FIELDS`, as `Plant.sensors()` gives them), which go through the
/// scenario's estimator first, as on a robot.
///
/// `state()` is the FMU's serialized state (`WMRFMUST`, versioned): a state taken here
/// restores in the FMU and back.
#[pyclass(module = "wmr._wmr")]
struct Controller {
    slot: Slot<fmu::Controller>,
    dt_s: f64,
    target: wmr::model::Trajectory,
    law: LawKind,
    reading_keys: Vec<Py<PyString>>,
    sensor_keys: Vec<Py<PyString>>,
    target_keys: Vec<Py<PyString>>,
}

impl Controller {
    fn core(&mut self) -> PyResult<&mut fmu::Controller> {
        self.slot.core().map_err(fail)
    }

    /// Copies the measurement into the inputs: the state readings, or the raw ones.
    fn read_measurement(&mut self, measurement: &Bound<'_, PyAny>) -> PyResult<()> {
        if self.slot.config.raw_inputs() {
            let m = read_floats("measurement", measurement, &SENSORS, &self.sensor_keys)?;
            self.slot.inputs[ci::RAW..ci::COUNT].copy_from_slice(&m);
        } else {
            let m = read_floats("measurement", measurement, &READINGS, &self.reading_keys)?;
            self.slot.inputs[..Reading::COUNT].copy_from_slice(&m);
        }
        Ok(())
    }
}

fn inputs_code(inputs: &str) -> PyResult<i32> {
    match inputs {
        "state" => Ok(INPUTS_STATE),
        "raw_sensors" => Ok(INPUTS_RAW),
        other => Err(PyValueError::new_err(format!(
            "`inputs` = {other:?}: \"state\" or \"raw_sensors\""
        ))),
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (scenario=None, law=None, inputs="state"))]
    fn new(
        py: Python<'_>,
        scenario: Option<&Bound<'_, PyAny>>,
        law: Option<&str>,
        inputs: &str,
    ) -> PyResult<Self> {
        let inputs = inputs_code(inputs)?;
        let sc = scenario_of(py, scenario)?;
        let law = law.map(law_of).transpose()?.unwrap_or(sc.default_law);
        let mut slot: Slot<fmu::Controller> = Slot::new(Some(&sc));
        slot.config.law = LawKind::ALL
            .iter()
            .position(|&l| l == law)
            .expect("every law is in ALL") as i32;
        slot.config.target_from_inputs = true;
        slot.config.inputs = inputs;
        slot.inputs = fmu::Controller::start_inputs(&slot.config);
        let mut c = Controller {
            slot,
            dt_s: sc.control_period_s,
            target: sc.target.clone(),
            law,
            reading_keys: interned(py, &READINGS),
            sensor_keys: interned(py, &SENSORS),
            target_keys: interned(py, &TARGET),
        };
        c.core()?;
        Ok(c)
    }

    /// The law's name.
    #[getter]
    fn law(&self) -> &'static str {
        self.law.name()
    }

    /// The control period \[s\]: each `step` advances the controller's clock by it.
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.dt_s
    }

    /// What the measurement given to `step` is: "state" or "raw_sensors".
    #[getter]
    fn inputs(&self) -> &'static str {
        if self.slot.config.raw_inputs() {
            "raw_sensors"
        } else {
            "state"
        }
    }

    /// The controller's time \[s\]: the `t_s` the next `step` must be given.
    #[getter]
    fn t_s(&mut self) -> PyResult<f64> {
        Ok(self.core()?.time())
    }

    /// One control period: the torques `(tau_r_nm, tau_l_nm)` for the measurement at `t_s`
    /// (a dict with `wmr.MEASUREMENT_FIELDS`, or with `wmr.SENSOR_FIELDS` when the inputs are
    /// raw sensors, or a sequence in that order) and the target's
    /// motion (a dict with `wmr.TARGET_FIELDS`, a sequence in that order, or None for the
    /// scenario's trajectory at `t_s`).
    #[pyo3(signature = (t_s, measurement, target=None))]
    fn step(
        &mut self,
        t_s: f64,
        measurement: &Bound<'_, PyAny>,
        target: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(f64, f64)> {
        self.read_measurement(measurement)?;
        let now = self.core()?.time();
        if !t_s.is_finite() {
            return Err(PyValueError::new_err(format!(
                "`t_s` = {t_s:?} is not finite"
            )));
        }
        let d = match target.filter(|t| !t.is_none()) {
            Some(t) => read_floats("target", t, &TARGET, &self.target_keys)?,
            None => self.target.at(now).to_array(),
        };
        self.slot.inputs[ci::TARGET_X..=ci::TARGET_AY].copy_from_slice(&d);
        let core = self.slot.core.as_mut().expect("built");
        core.inputs_changed();
        let inputs = &self.slot.inputs;
        let control = |e: wmr::fmi::error::FmuError| ControlError::new_err(e.to_string());
        let tau_r = core.output(co::TAU_R, inputs).map_err(control)?;
        let tau_l = core.output(co::TAU_L, inputs).map_err(control)?;
        self.slot.do_step(t_s, self.dt_s).map_err(fail)?;
        Ok((tau_r, tau_l))
    }

    /// What the law was given at the last step (`wmr.ESTIMATE_FIELDS`): the estimator's
    /// pose, wheel speeds, slip and gyro bias (raw sensors), else the state inputs themselves
    /// (slip and bias zero). All NaN while the estimator waits for its first pose (the law
    /// has not run: the torques are zero), as in the CSV's `est_*` columns.
    fn estimate<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inputs = std::mem::take(&mut self.slot.inputs);
        let read = self.core().and_then(|core| {
            let mut out = |index| {
                core.output(index, &inputs)
                    .map_err(|e| ControlError::new_err(e.to_string()))
            };
            let ready = out(co::READY)? != 0.0;
            let d = PyDict::new(py);
            for (name, index) in ESTIMATE {
                d.set_item(name, if ready { out(index)? } else { f64::NAN })?;
            }
            Ok(d)
        });
        self.slot.inputs = inputs;
        read
    }

    /// The next step does not follow the last by one period (after a hold or a gap).
    fn resume(&mut self) -> PyResult<()> {
        self.core()?.resume();
        Ok(())
    }

    /// The FMU's serialized state (bytes): configuration, inputs and the law's state.
    fn state<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.core()?;
        let bytes = self.slot.serialize(Mode::Step).map_err(fail)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Restores a state from `state()` (or from the FMU's `WmrController`).
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let (slot, _mode) = Slot::<fmu::Controller>::deserialize(state)
            .map_err(|e| PyValueError::new_err(format!("`state`: {}", e.message)))?;
        let sc = slot.config.scenario.clone();
        self.law = slot.config.law_kind();
        self.dt_s = sc.control_period_s;
        self.target = sc.target.clone();
        self.slot = slot;
        self.core()?;
        Ok(())
    }
}

/// The plant of a scenario (the true robot, with its slip and disturbance) as the FMU's
/// `WmrRobot` steps it: `step(torques)` holds the torques over one control period.
#[pyclass(module = "wmr._wmr")]
struct Plant {
    slot: Slot<fmu::Robot>,
    dt_s: f64,
    torque_keys: Vec<Py<PyString>>,
}

impl Plant {
    fn measured<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inputs = std::mem::take(&mut self.slot.inputs);
        let core = self.slot.core().map_err(fail);
        let r = core.and_then(|core| {
            let d = PyDict::new(py);
            d.set_item("t_s", core.time())?;
            for (i, name) in READINGS.iter().enumerate() {
                let v = core
                    .output(ro::WHEEL_ANGLE_R + i, &inputs)
                    .map_err(|e| ControlError::new_err(e.to_string()))?;
                d.set_item(*name, v)?;
            }
            Ok(d)
        });
        self.slot.inputs = inputs;
        r
    }
}

#[pymethods]
impl Plant {
    #[new]
    #[pyo3(signature = (scenario=None))]
    fn new(py: Python<'_>, scenario: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let sc = scenario_of(py, scenario)?;
        let slot: Slot<fmu::Robot> = Slot::new(Some(&sc));
        let mut p = Plant {
            slot,
            dt_s: sc.control_period_s,
            torque_keys: interned(py, &TORQUES),
        };
        p.slot.core().map_err(fail)?;
        Ok(p)
    }

    /// The control period \[s\]: each `step` advances the plant by it.
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.dt_s
    }

    /// The plant's exact readings now: a dict with `t_s` and `wmr.MEASUREMENT_FIELDS`.
    fn measurement<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.measured(py)
    }

    /// The latest raw sensor readings now (the scenario's `[sensors]` models; exact readings
    /// taken now without them): a dict with `wmr.SENSOR_FIELDS`, each kind with the time it
    /// was taken (`encoder_t`, `gyro_t`; `pose_t` when the pose was measured, before its
    /// latency). A kind not read yet is stamped before the start time.
    fn sensors<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inputs = std::mem::take(&mut self.slot.inputs);
        let read = self.slot.core().map_err(fail).and_then(|core| {
            let d = PyDict::new(py);
            for (i, name) in SENSORS.iter().enumerate() {
                let v = core
                    .output(ro::RAW + i, &inputs)
                    .map_err(|e| ControlError::new_err(e.to_string()))?;
                d.set_item(*name, v)?;
            }
            Ok(d)
        });
        self.slot.inputs = inputs;
        read
    }

    /// Holds `torques` (`(tau_r_nm, tau_l_nm)`, or a dict with those keys) over one control
    /// period; returns the readings at its end (as `measurement()`).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        torques: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let tau = read_floats("torques", torques, &TORQUES, &self.torque_keys)?;
        self.slot.inputs[ri::TAU_R] = tau[0];
        self.slot.inputs[ri::TAU_L] = tau[1];
        let core = self.slot.core().map_err(fail)?;
        core.inputs_changed();
        let t = core.time();
        let dt = self.dt_s;
        py.detach(|| self.slot.do_step(t, dt)).map_err(fail)?;
        self.measured(py)
    }

    /// The FMU's serialized state (bytes) of the robot.
    fn state<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = self.slot.serialize(Mode::Step).map_err(fail)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Restores a state from `state()` (or from the FMU's `WmrRobot`).
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let (slot, _mode) = Slot::<fmu::Robot>::deserialize(state)
            .map_err(|e| PyValueError::new_err(format!("`state`: {}", e.message)))?;
        self.dt_s = slot.config.scenario.control_period_s;
        self.slot = slot;
        self.slot.core().map_err(fail)?;
        Ok(())
    }
}

/// The bench's native side: `steps` periods of the closed loop in Rust, the plant's readings
/// handed to the same controller as `Controller.step` drives, and the time of each
/// controller step \[ns\] (what one `Controller.step` costs without Python).
#[pyfunction]
#[pyo3(signature = (scenario=None, law=None, steps=10_000))]
fn _native_step_ns(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    law: Option<&str>,
    steps: usize,
) -> PyResult<Vec<u64>> {
    let mut c = Controller::new(py, scenario, law, "state")?;
    let mut p = Plant::new(py, scenario)?;
    py.detach(move || {
        let mut times = Vec::with_capacity(steps);
        for _ in 0..steps {
            let robot = p.slot.core.as_mut().expect("built");
            let t = robot.time();
            let mut m = [0.0; Reading::COUNT];
            for (i, v) in m.iter_mut().enumerate() {
                *v = robot
                    .output(ro::WHEEL_ANGLE_R + i, &p.slot.inputs)
                    .map_err(|e| e.to_string())?;
            }
            let started = std::time::Instant::now();
            let ctl = c.slot.core.as_mut().expect("built");
            let now = ctl.time();
            let d = c.target.at(now).to_array();
            c.slot.inputs[..Reading::COUNT].copy_from_slice(&m);
            c.slot.inputs[ci::TARGET_X..=ci::TARGET_AY].copy_from_slice(&d);
            ctl.inputs_changed();
            let tau_r = ctl
                .output(co::TAU_R, &c.slot.inputs)
                .map_err(|e| e.to_string())?;
            let tau_l = ctl
                .output(co::TAU_L, &c.slot.inputs)
                .map_err(|e| e.to_string())?;
            c.slot.do_step(t, c.dt_s).map_err(|e| e.message)?;
            times.push(started.elapsed().as_nanos() as u64);
            p.slot.inputs[ri::TAU_R] = tau_r;
            p.slot.inputs[ri::TAU_L] = tau_l;
            p.slot.core.as_mut().expect("built").inputs_changed();
            p.slot.do_step(t, p.dt_s).map_err(|e| e.message)?;
        }
        Ok::<_, String>(times)
    })
    .map_err(ControlError::new_err)
}

// ---------------------------------------------------------------------------------------
// Campaigns

fn campaign_error(e: impl std::fmt::Display) -> PyErr {
    CampaignError::new_err(e.to_string())
}

fn load_campaign(py: Python<'_>, config: &Path) -> PyResult<Campaign> {
    py.detach(|| Campaign::load(config))
        .map_err(|e| campaign_error(format!("`{}`: {e}", config.display())))
}

/// `{"name", "config_hash", "samples", "seed"}` of a campaign file.
#[pyfunction]
fn _campaign_info<'py>(py: Python<'py>, config: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let c = load_campaign(py, &config)?;
    let d = PyDict::new(py);
    d.set_item("name", c.name())?;
    d.set_item("config_hash", c.config_hash())?;
    d.set_item("samples", c.distribution().samples)?;
    d.set_item("seed", c.distribution().seed)?;
    Ok(d)
}

/// The JSON lines of samples `start..stop` (every law), as `wmr campaign` writes them.
#[pyfunction]
fn _campaign_batch(
    py: Python<'_>,
    config: PathBuf,
    seed: u64,
    start: u64,
    stop: u64,
) -> PyResult<Vec<String>> {
    let c = load_campaign(py, &config)?;
    py.detach(|| campaign::batch_lines(&c, seed, start..stop))
        .map_err(campaign_error)
}

/// Checks lines of an earlier run (as `--resume` does) and returns the samples below
/// `samples` that some law's line is missing for.
#[pyfunction]
fn _campaign_incomplete(
    py: Python<'_>,
    config: PathBuf,
    samples: u64,
    seed: u64,
    origin: PathBuf,
    lines: Vec<String>,
) -> PyResult<Vec<u64>> {
    let c = load_campaign(py, &config)?;
    let options = Options {
        samples,
        seed,
        threads: 1,
    };
    let mut text = lines.join("\n");
    text.push('\n');
    py.detach(|| Known::from_text(&c, &options, &origin, &text))
        .map(|k| k.incomplete_samples(samples))
        .map_err(campaign_error)
}

/// The CLI's summary of a campaign's lines: `(summary JSON text, table text)`.
#[pyfunction]
fn _campaign_summary(
    py: Python<'_>,
    config: PathBuf,
    samples: u64,
    seed: u64,
    lines: Vec<String>,
) -> PyResult<(String, String)> {
    let c = load_campaign(py, &config)?;
    let options = Options {
        samples,
        seed,
        threads: 1,
    };
    py.detach(|| Report::of(&c, &options, &lines).map(|r| (r.json(), r.table())))
        .map_err(campaign_error)
}

#[pymodule]
fn _wmr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ControlError", py.get_type::<ControlError>())?;
    m.add("CampaignError", py.get_type::<CampaignError>())?;
    m.add("MEASUREMENT_FIELDS", PyTuple::new(py, READINGS)?)?;
    m.add("TARGET_FIELDS", PyTuple::new(py, TARGET)?)?;
    m.add("SENSOR_FIELDS", PyTuple::new(py, SENSORS)?)?;
    m.add(
        "ESTIMATE_FIELDS",
        PyTuple::new(py, ESTIMATE.iter().map(|(name, _)| *name))?,
    )?;
    m.add(
        "LAWS",
        PyTuple::new(py, LawKind::ALL.iter().map(|l| l.name()))?,
    )?;
    m.add_class::<Controller>()?;
    m.add_class::<Plant>()?;
    m.add_function(wrap_pyfunction!(_load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(_builtin_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(_run, m)?)?;
    m.add_function(wrap_pyfunction!(_native_step_ns, m)?)?;
    m.add_function(wrap_pyfunction!(_campaign_info, m)?)?;
    m.add_function(wrap_pyfunction!(_campaign_batch, m)?)?;
    m.add_function(wrap_pyfunction!(_campaign_incomplete, m)?)?;
    m.add_function(wrap_pyfunction!(_campaign_summary, m)?)?;
    Ok(())
}
