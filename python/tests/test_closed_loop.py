"""A closed loop of Controller.step and Plant.step driven from Python is `wmr simulate`'s
run, bit for bit; the controller's state saves and restores."""

import math
import struct
from pathlib import Path

import pytest

import wmr
from conftest import read_csv, scenarios


def exact_sensing(repo: Path):
    """The shipped scenarios whose laws read the plant's state (no `[sensors]`): the ones a
    controller fed the measurement directly reproduces."""
    out = []
    for path in scenarios(repo):
        if "sensors" not in wmr.load_scenario(path):
            out.append(path.name)
    return out


def python_loop(scenario, law: str):
    controller = wmr.Controller(scenario, law)
    plant = wmr.Plant(scenario)
    table = wmr.load_scenario(scenario)
    steps = round(table["duration_s"] / table["control_period_s"])
    m = plant.measurement()
    rows = []
    for _ in range(steps):
        tau = controller.step(m["t_s"], m)
        rows.append((m["t_s"], m["x_m"], m["y_m"], m["theta_rad"], tau[0], tau[1]))
        m = plant.step(tau)
    return rows


@pytest.mark.parametrize("name,law", [("circle.toml", "ch4"), ("circle.toml", "baseline"),
                                      ("wet-patch.toml", "ch3"), ("saturated.toml", "ch2"),
                                      ("payload.toml", "ch3-bl")])
def test_python_closed_loop_equals_wmr_simulate(repo: Path, cli, tmp_path: Path, name: str, law: str) -> None:
    assert name in exact_sensing(repo)
    path = repo / "scenarios" / name
    cli("simulate", "--scenario", str(path), "--law", law, "--out", str(tmp_path))
    (csv_path,) = tmp_path.glob("*.csv")
    csv = read_csv(csv_path)
    rows = python_loop(path, law)
    assert len(rows) == len(csv["t_s"])
    for column, k in [("t_s", 0), ("x_m", 1), ("y_m", 2), ("theta_rad", 3), ("tau_r_nm", 4), ("tau_l_nm", 5)]:
        got = [r[k] for r in rows]
        assert struct.pack(f"<{len(got)}d", *got) == struct.pack(f"<{len(got)}d", *csv[column]), column


def test_a_saved_state_restores_the_controller_bit_for_bit() -> None:
    c = wmr.Controller(None, "ch4")
    p = wmr.Plant(None)
    m = p.measurement()
    for _ in range(500):
        m = p.step(c.step(m["t_s"], m))
    saved_c, saved_p = c.state(), p.state()
    assert saved_c[:8] == b"WMRFMUST"
    first = []
    for _ in range(300):
        tau = c.step(m["t_s"], m)
        first.append(tau)
        m = p.step(tau)
    c.set_state(saved_c)
    p.set_state(saved_p)
    m = p.measurement()
    again = []
    for _ in range(300):
        tau = c.step(m["t_s"], m)
        again.append(tau)
        m = p.step(tau)
    assert again == first
    # A state restores into a fresh controller of another law too: it carries its own.
    fresh = wmr.Controller(None, "baseline")
    fresh.set_state(saved_c)
    assert fresh.law == "ch4"


def test_resume_restarts_the_laws_rates_after_a_gap() -> None:
    a, b = wmr.Controller(None, "ch2"), wmr.Controller(None, "ch2")
    p = wmr.Plant(None)
    m = p.measurement()
    for _ in range(100):
        tau = a.step(m["t_s"], m)
        assert b.step(m["t_s"], m) == tau
        m = p.step(tau)
    # The robot coasts for 50 periods the controllers do not see (a hold).
    for _ in range(50):
        m = p.step((0.0, 0.0))
    # ch2 measures ζ̇ by backward difference: without resume it spans the gap in one period.
    b.resume()
    t = a.t_s
    assert a.step(t, m) != b.step(t, m)


def test_a_target_given_as_inputs_is_the_one_the_law_tracks() -> None:
    a, b = wmr.Controller(None, "ch3"), wmr.Controller(None, "ch3")
    m = wmr.Plant(None).measurement()
    still = {name: 0.0 for name in wmr.TARGET_FIELDS}
    assert a.step(m["t_s"], m, still) != b.step(m["t_s"], m, None)


def test_raw_sensors_through_the_estimator_equal_wmr_simulate(repo: Path, cli, tmp_path: Path) -> None:
    """The robot's raw readings (quantized encoders, biased gyro, late noisy pose) handed to a
    raw-sensors controller: its estimator and law reproduce `wmr simulate` bit for bit."""
    path = repo / "scenarios" / "realistic-sensing.toml"
    table = wmr.load_scenario(path)
    assert "sensors" in table
    table["duration_s"] = 5.0
    law = "ch4"
    result = wmr.simulate(table, law)
    controller = wmr.Controller(table, law, inputs="raw_sensors")
    assert controller.inputs == "raw_sensors"
    plant = wmr.Plant(table)
    steps = round(table["duration_s"] / table["control_period_s"])
    m = plant.measurement()
    tau_r, x_est, slip_est = [], [], []
    for _ in range(steps):
        sensors = plant.sensors()
        assert set(sensors) == set(wmr.SENSOR_FIELDS)
        tau = controller.step(m["t_s"], sensors)
        estimate = controller.estimate()
        tau_r.append(tau[0])
        x_est.append(estimate["x_m"])
        slip_est.append(estimate["slip_r_m_s"])
        m = plant.step(tau)
    series = result.series
    assert len(tau_r) == len(series["tau_r_nm"])
    for got, column in [(tau_r, "tau_r_nm"), (x_est, "est_x_m"), (slip_est, "est_slip_r_m_s")]:
        assert struct.pack(f"<{len(got)}d", *got) == series[column].astype("<f8").tobytes(), column
    # No estimate before the first pose (the first 10 ms): NaN, and the law has not run.
    assert math.isnan(x_est[0]) and tau_r[0] == 0.0
    # The estimate is not the truth (the sensors are not exact), and the raw pose is noisy.
    assert x_est != list(series["x_m"])


def test_a_raw_sensors_controller_refuses_state_readings() -> None:
    c = wmr.Controller(None, "ch4", inputs="raw_sensors")
    m = wmr.Plant(None).measurement()
    with pytest.raises(ValueError, match="missing `encoder_angle_R`"):
        c.step(m["t_s"], m)
    with pytest.raises(ValueError, match="`inputs`"):
        wmr.Controller(None, "ch4", inputs="raw")
