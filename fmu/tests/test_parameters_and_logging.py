"""Parameters (scenario file, overrides, target from inputs) and logging categories."""

import math

import pytest
from fmpy.fmi1 import FMICallException

import wmrfmu


@pytest.mark.parametrize("version", [2, 3])
def test_a_scenario_file_parameter_reproduces_wmr_simulate_on_that_scenario(version, tmp_path):
    path = str(wmrfmu.ROOT / "scenarios" / "wet-patch.toml")
    import subprocess, csv
    subprocess.run([str(wmrfmu.WMR), "simulate", "--scenario", path, "--out", str(tmp_path)],
                   cwd=wmrfmu.ROOT, check=True, stdout=subprocess.DEVNULL)
    (csv_path,) = tmp_path.glob("*.csv")
    with open(csv_path) as f:
        rows = csv.reader(f)
        header = next(rows)
        ref = [[float(v) for v in row] for _, row in zip(range(3000), rows)]
    pair = wmrfmu.Pair(version, name="wet", ctrl_params={"scenario": path},
                       robot_params={"scenario": path})
    pair.run_until(3.0)
    pair.free()
    tau = header.index("tau_r_nm")
    x = header.index("x_m")
    assert [r[9] for r in pair.rows] == [row[tau] for row in ref]
    assert [r[6] for r in pair.rows] == [row[x] for row in ref]


@pytest.mark.parametrize("version", [2, 3])
def test_real_parameters_override_the_scenario_and_read_back(version):
    c = wmrfmu.Slave("WmrController", version, name=f"over{version}")
    c.initialize(params={"C": 1.5, "law": 0})
    assert c.get_reals(["C", "lambda_1"]) == [1.5, 1.0]
    get_int = c.slave.getInteger if version == 2 else c.slave.getInt64  # an Enumeration
    assert get_int([c.vr["law"]]) == [0]
    base = wmrfmu.Slave("WmrController", version, name=f"base{version}")
    base.initialize()
    assert c.get_reals(["tau_R", "e1"]) != base.get_reals(["tau_R", "e1"])
    c.free()
    base.free()


@pytest.mark.parametrize("version", [2, 3])
def test_target_from_inputs_matches_the_scenario_trajectory(version):
    """The circle (2.36) fed as inputs gives the torques of the built-in trajectory, to
    rounding: Python's and Rust's sin/cos may differ in the last bit, and the closed loop
    (ch4's sig^ρ terms) amplifies such differences over time, so the window is 50 ms."""
    a = wmrfmu.Pair(version, name="traj")
    b = wmrfmu.Pair(version, name="inputs", ctrl_params={"target_from_inputs": True})
    for _ in range(50):
        t = b.t
        s, c = math.sin(0.2 * t), math.cos(0.2 * t)
        b.ctrl.set_reals(["target_x", "target_y", "target_vx", "target_vy", "target_ax", "target_ay"],
                         [-3.0 * c, 3.0 * s + 0.5, 0.6 * s, 0.6 * c, 0.12 * c, -0.12 * s])
        b.run_until(t + wmrfmu.H)
    a.run_until(0.05)
    worst = max(abs(p[9] - q[9]) for p, q in zip(a.rows, b.rows))
    assert worst < 1e-9, worst
    a.free()
    b.free()


@pytest.mark.parametrize("version", [2, 3])
def test_logging_respects_logging_on_and_categories(version):
    quiet = wmrfmu.Slave("WmrController", version, name=f"quiet{version}", logging_on=False)
    quiet.initialize()
    get_real = quiet.slave.getReal if version == 2 else quiet.slave.getFloat64
    with pytest.raises(FMICallException):
        get_real([999])
    cats = [c for _, c, _ in quiet.log.lines]
    assert cats == ["logStatusError"], quiet.log.text()  # errors are always reported

    only = wmrfmu.Slave("WmrController", version, name=f"only{version}")
    only.slave.setDebugLogging(True, ["logStatusError"])
    only.initialize()
    with pytest.raises(FMICallException):
        (only.slave.getReal if version == 2 else only.slave.getFloat64)([999])
    cats = [c for _, c, _ in only.log.lines]
    assert "logEvents" in cats[:1] and cats[1:] == ["logStatusError"], only.log.text()
    with pytest.raises(FMICallException):
        only.slave.setDebugLogging(True, ["noSuchCategory"])
    quiet.free()
    only.free()


def test_fmi3_time_is_value_reference_0():
    c = wmrfmu.Slave("WmrController", 3, name="time3")
    c.initialize()
    c.step(0.0, 10 * wmrfmu.H)
    (t,) = c.slave.getFloat64([0])
    assert t == sum([0.001] * 10) or abs(t - 0.01) < 1e-15
    c.free()
