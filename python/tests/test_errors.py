"""Errors are exceptions that name what is at fault; none crashes the interpreter."""

import math
from pathlib import Path

import numpy as np
import pytest

import wmr


def test_a_bad_gain_names_its_field() -> None:
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.simulate(overrides={"laws.ch4.rho": 1.5})
    assert isinstance(e.value, ValueError)
    assert e.value.field == "laws.ch4.rho"
    assert "laws.ch4.rho" in str(e.value)


def test_a_wrong_type_names_its_field() -> None:
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.simulate(overrides={"duration_s": "long"})
    assert e.value.field == "duration_s"
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.simulate(overrides={"robot.mass_kg": object()})
    assert e.value.field == "robot.mass_kg"


def test_an_unknown_field_and_a_bad_file_are_named(tmp_path: Path) -> None:
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.simulate(overrides={"laws.ch4.no_such_gain": 1.0})
    assert "no_such_gain" in str(e.value)
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.load_scenario(tmp_path / "missing.toml")
    assert "missing.toml" in str(e.value) and e.value.field is None
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "nowhere.toml"\n')
    with pytest.raises(wmr.ScenarioError):
        wmr.load_scenario(bad)


def test_nan_and_non_finite_values_are_refused() -> None:
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.simulate(overrides={"duration_s": math.nan})
    assert e.value.field == "duration_s"
    c = wmr.Controller(None, "ch4")
    m = wmr.Plant(None).measurement()
    m["x_m"] = math.nan
    with pytest.raises(ValueError, match="measurement.x_m"):
        c.step(0.0, m)
    with pytest.raises(ValueError, match="t_s"):
        c.step(math.inf, wmr.Plant(None).measurement())
    with pytest.raises(ValueError, match="torques.tau_l_nm"):
        wmr.Plant(None).step((1.0, math.inf))


def test_wrong_shapes_and_types_are_refused() -> None:
    c = wmr.Controller(None, "baseline")
    with pytest.raises(ValueError, match="8 values"):
        c.step(0.0, [0.0] * 7)
    with pytest.raises(TypeError, match="not a str"):
        c.step(0.0, "x_m")
    with pytest.raises(TypeError):
        c.step(0.0, 3.0)
    with pytest.raises(TypeError, match="measurement.y_m"):
        c.step(0.0, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, "1", 0.0])
    with pytest.raises(ValueError, match="missing `theta_rad`"):
        c.step(0.0, {name: 0.0 for name in wmr.MEASUREMENT_FIELDS if name != "theta_rad"})
    with pytest.raises(ValueError, match="6 values"):
        c.step(0.0, [0.0] * 8, target=np.zeros(5))
    with pytest.raises(TypeError):
        wmr.simulate(scenario=42)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="law"):
        wmr.simulate(law="ch9")
    with pytest.raises(TypeError):
        wmr.compare(laws="ch4")
    # NumPy arrays are sequences of numbers.
    m = wmr.Plant(None).measurement()
    tau = c.step(0.0, np.array([m[k] for k in wmr.MEASUREMENT_FIELDS]))
    assert len(tau) == 2


def test_a_step_at_another_time_than_the_controllers_is_refused() -> None:
    c = wmr.Controller(None, "ch4")
    m = wmr.Plant(None).measurement()
    c.step(0.0, m)
    with pytest.raises(wmr.ControlError, match="not the FMU's time"):
        c.step(0.0, m)
    assert c.t_s == pytest.approx(c.control_period_s)


def test_a_bad_state_is_refused() -> None:
    c = wmr.Controller(None, "ch4")
    with pytest.raises(ValueError, match="state"):
        c.set_state(b"not a state")
    with pytest.raises(ValueError, match="state"):
        c.set_state(wmr.Plant(None).state())  # the robot's, not a controller's
    with pytest.raises(ValueError, match="state"):
        c.set_state(c.state()[:-3])
