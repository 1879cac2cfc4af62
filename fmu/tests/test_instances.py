"""Any number of independent instances per process: two side by side do not interfere."""

import pytest

import wmrfmu


@pytest.mark.parametrize("version", [2, 3])
def test_two_instances_side_by_side_stay_independent(version, reference):
    """Two pairs stepped in turn — one of them with another law and another start — and the
    first still reproduces the native run."""
    header, ref = reference
    a = wmrfmu.Pair(version, name="a")
    b = wmrfmu.Pair(version, name="b", ctrl_params={"law": 2}, robot_params={"x0": -3.0})
    for _ in range(10):
        a.run_until(a.t + 0.5)
        b.run_until(b.t + 0.5)
    tau = header.index("tau_r_nm")
    assert [r[9] for r in a.rows] == [row[tau] for row in ref[: len(a.rows)]]
    assert [r[9] for r in b.rows] != [r[9] for r in a.rows]
    a.free()
    b.free()


@pytest.mark.parametrize("version", [2, 3])
def test_instances_with_other_parameters_do_not_change_each_other(version):
    x = wmrfmu.Slave("WmrRobot", version, name="x")
    y = wmrfmu.Slave("WmrRobot", version, name="y")
    x.initialize()
    y.initialize(params={"x0": 1.5, "mass": 20.0})
    for k in range(100):
        t = k * wmrfmu.H
        x.set_reals(["tau_R", "tau_L"], [1.0, 1.0])
        y.set_reals(["tau_R", "tau_L"], [-1.0, 2.0])
        x.step(t, wmrfmu.H)
        y.step(t, wmrfmu.H)
    xs = x.get_reals(["x", "y", "wheel_speed_R"])
    ys = y.get_reals(["x", "y", "wheel_speed_R"])
    assert xs != ys and abs(ys[0] - 1.5) < 0.1 and abs(xs[0] + 4.0) < 0.1
    x.free()
    y.free()
