"""Helpers of the FMU tests: where the FMUs are, a logging slave, and the co-simulation
master that connects WmrController and WmrRobot the way `wmr simulate` connects law and plant."""

import atexit
import csv
import math
import os
import pathlib
import shutil
import subprocess
import sys
from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy
from ctypes import cdll, c_void_p, c_size_t

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = pathlib.Path(os.environ.get("WMR_FMU_DIR", ROOT / "target" / "fmu"))
WMR = pathlib.Path(os.environ.get("WMR_BIN", ROOT / "target" / "release" / "wmr"))
VENV_BIN = pathlib.Path(sys.executable).parent  # the console scripts of the test venv
H = 0.001  # the circle's control period = the DefaultExperiment's stepSize

# The robot's sensor outputs are the controller's measurement inputs: the same names.
CTRL_IN = ["wheel_angle_R", "wheel_angle_L", "wheel_speed_R", "wheel_speed_L", "yaw_rate", "x", "y", "theta"]
ROBOT_OUT = CTRL_IN
CTRL_OUT = ["tau_R", "tau_L", "e1", "e2", "s1", "s2"]
# The raw sensor readings with their stamps: the robot's outputs and the controller's inputs
# (used when its `inputs` parameter is raw_sensors = 1), and what the controller's estimator says.
RAW = ["encoder_angle_R", "encoder_angle_L", "encoder_speed_R", "encoder_speed_L", "encoder_t",
       "gyro_yaw_rate", "gyro_t", "pose_x", "pose_y", "pose_theta", "pose_t"]
ESTIMATE_OUT = ["ready", "estimated_x", "estimated_y", "estimated_theta", "estimated_wheel_speed_R",
                "estimated_wheel_speed_L", "estimated_slip_R", "estimated_slip_L",
                "estimated_slip_lateral", "estimated_gyro_bias"]
RAW_SENSORS = 1  # the `inputs` enumeration's raw_sensors


def fmu_path(model, version):
    path = FMU_DIR / f"{model}-fmi{version}.fmu"
    assert path.exists(), f"{path} is missing: run `wmr fmu --out {FMU_DIR}` first"
    return path


_extracted = {}


def unpacked(model, version, fmu_dir=None):
    path = fmu_path(model, version) if fmu_dir is None else pathlib.Path(fmu_dir) / f"{model}-fmi{version}.fmu"
    key = str(path)
    if key not in _extracted:
        unzipped = extract(str(path))
        # fmpy's extract() leaves a folder in /tmp per call: removed when the tests end.
        atexit.register(shutil.rmtree, unzipped, True)
        _extracted[key] = (read_model_description(str(path)), unzipped)
    return _extracted[key]


class Log:
    """Collects (status, category, message) of one instance."""

    def __init__(self):
        self.lines = []

    def text(self):
        return "\n".join(f"[{s}] {c}: {m}" for s, c, m in self.lines)


_libc = cdll.LoadLibrary("libc.so.6")
_libc.calloc.restype = c_void_p
_libc.calloc.argtypes = [c_size_t, c_size_t]
_libc.free.argtypes = [c_void_p]


# fmpy's C logger proxy (which formats the printf-style FMI 2.0 message) keeps one target
# per process, so one callback serves every FMI 2.0 instance and routes by instance name.
_LOGS = {}
_CALLBACKS = []


def _fmi2_callbacks():
    if not _CALLBACKS:
        def logger(env, inst, status, cat, msg):
            log = _LOGS.get(inst.decode())
            if log is not None:
                log.lines.append((status, cat.decode(), msg.decode()))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_libc.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(_libc.free)
        addLoggerProxy(byref(cb))
        _CALLBACKS.extend([cb, logger])
    return _CALLBACKS[0]


class Slave:
    """One FMU instance (FMI 2.0 or 3.0) with value references by name and a log."""

    def __init__(self, model, version, name=None, logging_on=True, fmu_dir=None):
        self.version = version
        md, unzip = unpacked(model, version, fmu_dir)
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.log = Log()
        name = name or f"{model}{version}"
        if version == 2:
            self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            _LOGS[name] = self.log
            self.slave.instantiate(callbacks=_fmi2_callbacks(), loggingOn=logging_on)
        else:
            self.slave = FMU3Slave(guid=md.guid, unzipDirectory=unzip,
                                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)

            def logger(env, status, cat, msg):
                self.log.lines.append((status, cat.decode(), msg.decode()))

            self.slave.instantiate(loggingOn=logging_on, logMessage=logger)

    def initialize(self, start=0.0, params=None):
        s = self.slave
        if self.version == 2:
            s.setupExperiment(startTime=start)
            s.enterInitializationMode()
        else:
            s.enterInitializationMode(startTime=start)
        for name, value in (params or {}).items():
            self.set(name, value)
        s.exitInitializationMode()

    def set(self, name, value):
        vr = [self.vr[name]]
        if isinstance(value, bool):
            self.slave.setBoolean(vr, [value])
        elif isinstance(value, int):
            if self.version == 2:
                self.slave.setInteger(vr, [value])
            elif self.types[name] == "Enumeration":
                self.slave.setInt64(vr, [value])  # FMI 3.0 enumerations are Int64
            else:
                self.slave.setInt32(vr, [value])
        elif isinstance(value, str):
            self.slave.setString(vr, [value])
        else:
            self.set_reals([name], [value])

    def get_reals(self, names):
        vrs = [self.vr[n] for n in names]
        return self.slave.getReal(vrs) if self.version == 2 else self.slave.getFloat64(vrs)

    def set_reals(self, names, values):
        vrs = [self.vr[n] for n in names]
        if self.version == 2:
            self.slave.setReal(vrs, values)
        else:
            self.slave.setFloat64(vrs, values)

    def step(self, t, h):
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def save(self):
        """The FMU state, serialized to bytes."""
        s = self.slave
        if self.version == 2:
            state = s.getFMUstate()
            data = bytes(s.serializeFMUstate(state))
            s.freeFMUstate(state)
        else:
            state = s.getFMUState()
            data = bytes(s.serializeFMUState(state))
            s.freeFMUState(state)
        return data

    def restore(self, data):
        s = self.slave
        if self.version == 2:
            state = s.deSerializeFMUstate(data)
            s.setFMUstate(state)
            s.freeFMUstate(state)
        else:
            state = s.deserializeFMUState(data)
            s.setFMUState(state)
            s.freeFMUState(state)

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


class Pair:
    """WmrController and WmrRobot connected as the native loop connects law and plant:
    robot outputs at t → controller inputs → controller outputs τ(t) → robot inputs →
    both step from t to t + h.

    With `raw`, the robot's raw sensor outputs feed the controller's raw inputs, and a row is
    (t, ROBOT_OUT…, RAW…, CTRL_OUT…, ESTIMATE_OUT…); else (t, ROBOT_OUT…, CTRL_OUT…)."""

    def __init__(self, version, name="pair", ctrl_params=None, robot_params=None, fmu_dir=None,
                 raw=False):
        self.ctrl = Slave("WmrController", version, name=f"{name}-ctrl", fmu_dir=fmu_dir)
        self.robot = Slave("WmrRobot", version, name=f"{name}-robot", fmu_dir=fmu_dir)
        self.ctrl.initialize(params=ctrl_params)
        self.robot.initialize(params=robot_params)
        self.raw = raw
        self.t = 0.0
        self.rows = []

    def run_until(self, t_end, record=True):
        """Steps at H until t reaches t_end (times by repeated addition, as the plant's)."""
        c, r = self.ctrl, self.robot
        n = round((t_end - self.t) / H)
        y_names = ROBOT_OUT + RAW if self.raw else ROBOT_OUT
        u_names = CTRL_OUT + ESTIMATE_OUT if self.raw else CTRL_OUT
        for _ in range(n):
            y = r.get_reals(y_names)
            if self.raw:
                c.set_reals(RAW, y[len(ROBOT_OUT):])
            else:
                c.set_reals(CTRL_IN, y)
            u = c.get_reals(u_names)
            r.set_reals(["tau_R", "tau_L"], u[:2])
            if record:
                self.rows.append((self.t, *y, *u))
            c.step(self.t, H)
            r.step(self.t, H)
            self.t += H

    def save(self):
        return {"t": self.t, "ctrl": self.ctrl.save(), "robot": self.robot.save()}

    def restore(self, saved):
        self.ctrl.restore(saved["ctrl"])
        self.robot.restore(saved["robot"])
        self.t = saved["t"]

    def free(self):
        self.ctrl.free()
        self.robot.free()


class _NoInput:
    """fmpy's CVodeSolver applies an input object in its root function, which a model
    without event indicators never calls."""

    def apply(self, *args, **kwargs):
        pass


EVENT_TOLERANCE = 1e-9  # two times closer than this are one event instant (as the FMU's)


class ExchangeRobot:
    """WmrRobot as model exchange (FMI 2.0 FMU2Model or 3.0 FMU3Model), integrated by fmpy's
    CVode (BDF, relative tolerance `rtol`, absolute tolerance rtol × the FMU's nominals) with
    its torque inputs held over each `advance`: the solver restarts where they jump, and it
    stops at every time event the FMU announces, where the master runs the event update."""

    def __init__(self, version, rtol, name="me-robot", params=None):
        from fmpy.fmi2 import FMU2Model
        from fmpy.fmi3 import FMU3Model
        from fmpy.sundials import CVodeSolver

        self.version = version
        md, unzip = unpacked("WmrRobot", version)
        assert md.modelExchange is not None, "WmrRobot declares no ModelExchange interface"
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.log = Log()
        ident = md.modelExchange.modelIdentifier
        if version == 2:
            f = FMU2Model(guid=md.guid, unzipDirectory=unzip, modelIdentifier=ident, instanceName=name)
            _LOGS[name] = self.log
            f.instantiate(callbacks=_fmi2_callbacks(), loggingOn=False)
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            self.get_dx = f.getDerivatives
        else:
            f = FMU3Model(guid=md.guid, unzipDirectory=unzip, modelIdentifier=ident, instanceName=name)

            def logger(env, status, cat, msg):
                self.log.lines.append((status, cat.decode(), msg.decode()))

            f.instantiate(loggingOn=False, logMessage=logger)
            f.enterInitializationMode(startTime=0.0)
            self.get_dx = f.getContinuousStateDerivatives
        self.fmu = f
        for key, value in (params or {}).items():
            vr = [self.vr[key]]
            if isinstance(value, str):
                f.setString(vr, [value])
            else:
                self.set([key], [value])
        f.exitInitializationMode()
        self.event_times = []
        self.next_event = None
        self.update()
        f.enterContinuousTimeMode()
        self.solver = CVodeSolver(nx=md.numberOfContinuousStates, nz=md.numberOfEventIndicators,
                                  get_x=f.getContinuousStates, set_x=f.setContinuousStates,
                                  get_dx=self.get_dx, get_z=f.getEventIndicators,
                                  get_nominals=f.getNominalsOfContinuousStates, set_time=f.setTime,
                                  input=_NoInput(), startTime=0.0, relativeTolerance=rtol,
                                  maxNumSteps=100000)

    def update(self):
        """The event iteration: event updates until no discrete state needs another."""
        update = self.fmu.newDiscreteStates if self.version == 2 else self.fmu.updateDiscreteStates
        while True:
            need, terminate, _, _, defined, next_time = update()
            assert not terminate
            if not need:
                break
        self.next_event = next_time if defined else None

    def get(self, names):
        vrs = [self.vr[n] for n in names]
        return self.fmu.getReal(vrs) if self.version == 2 else self.fmu.getFloat64(vrs)

    def set(self, names, values):
        vrs = [self.vr[n] for n in names]
        (self.fmu.setReal if self.version == 2 else self.fmu.setFloat64)(vrs, values)

    def advance(self, t, t_end):
        """Integrates from t to t_end with the inputs held, handling the time events on the
        way (an event within EVENT_TOLERANCE of t_end is taken at t_end)."""
        self.solver.reset(t)
        while t < t_end - EVENT_TOLERANCE:
            event = self.next_event is not None and self.next_event <= t_end + EVENT_TOLERANCE
            target = t_end if not event or abs(self.next_event - t_end) <= EVENT_TOLERANCE \
                else self.next_event
            _, _, t = self.solver.step(t, target)
            self.fmu.setTime(t)
            if event and t >= self.next_event - EVENT_TOLERANCE:
                self.event_times.append(t)
                self.fmu.enterEventMode()
                self.update()
                self.fmu.enterContinuousTimeMode()
                self.solver.reset(t)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def exchange_loop(version, rtol, t_end=60.0, scenario=None, name="me"):
    """The closed loop with the robot as model exchange under CVode and the controller as
    co-simulation, coupled as `Pair` couples them: robot outputs at t → controller inputs →
    controller outputs τ(t) → robot inputs (held over [t, t + H]) → controller doStep, robot
    integrated to t + H. Returns the rows (as `Pair`'s) and the robot."""
    params = {"scenario": scenario} if scenario else None
    ctrl = Slave("WmrController", version, name=f"{name}-ctrl")
    ctrl.initialize(params=params)
    robot = ExchangeRobot(version, rtol, name=f"{name}-robot", params=params)
    t, rows = 0.0, []
    for _ in range(round(t_end / H)):
        y = robot.get(ROBOT_OUT)
        ctrl.set_reals(CTRL_IN, y)
        u = ctrl.get_reals(CTRL_OUT)
        robot.set(["tau_R", "tau_L"], u[:2])
        rows.append((t, *y, *u))
        ctrl.step(t, H)
        robot.advance(t, t + H)
        t += H  # by repeated addition, as the native clock
    ctrl.free()
    robot.free()
    return rows, robot


def short_sensing(folder, duration_s, name="short-sensing"):
    """scenarios/realistic-sensing.toml shortened to `duration_s` (metric windows within it),
    as a file in `folder`; returns its absolute path."""
    path = pathlib.Path(folder) / f"{name}.toml"
    path.write_text(
        f'base = "{ROOT / "scenarios" / "realistic-sensing.toml"}"\nname = "{name}"\n'
        f"duration_s = {duration_s!r}\n\n[metrics]\nsteady_from_s = {duration_s / 4!r}\n"
        f"steady_to_s = {duration_s!r}\ninitial_to_s = 1.0\n")
    return str(path)


def reference_csv(out_dir, scenario=None, name="circle"):
    """`wmr simulate` of the circle (or of the scenario file `scenario`, whose `name` is
    `name`), law ch4: its CSV rows as floats, parsed exactly."""
    out_dir = pathlib.Path(out_dir)
    csv_path = out_dir / f"{name}-ch4.csv"
    # Always rerun (≈ 0.1 s): a CSV left by an older binary would compare against stale rows.
    args = ["--scenario", str(scenario)] if scenario else []
    subprocess.run([str(WMR), "simulate", *args, "--out", str(out_dir)], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL)
    with open(csv_path) as f:
        rows = csv.reader(f)
        header = next(rows)
        # An empty cell is "none" (f_true of the last instant, which has no next period).
        return header, [[float(v) if v else math.nan for v in row] for row in rows]


def status_of(call, *args, **kwargs):
    """The FMI status a call returns (fmpy raises on anything but OK)."""
    from fmpy.fmi1 import FMICallException
    try:
        call(*args, **kwargs)
    except FMICallException as e:
        return e.status
    return 0


def enter_init(slave, version, start=0.0, stop=None):
    """setupExperiment (2.0) + enterInitializationMode with start and stop time."""
    if version == 2:
        slave.setupExperiment(startTime=start, stopTime=stop)
        slave.enterInitializationMode()
    else:
        slave.enterInitializationMode(startTime=start, stopTime=stop)


def circle_with(tmp_path, replacements, name="edited.toml"):
    """A copy of scenarios/circle.toml with `old → new` line edits, as an absolute path."""
    text = (ROOT / "scenarios" / "circle.toml").read_text()
    for old, new in replacements.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return str(path)
