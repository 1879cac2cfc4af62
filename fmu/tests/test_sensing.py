"""Sensor models in the FMUs. WmrRobot outputs raw sensor readings through the scenario's
`[sensors]` models (the core's, seeded: the simulator's bits), sampled once per control
instant; WmrController with `inputs = raw_sensors` takes them, stamps included, and runs the
scenario's estimator inside. Connected, the two reproduce `wmr simulate` of realistic-sensing
(shortened) bit for bit; the controller alone on recorded readings gives the native torques;
a state saved mid-run reruns the rest identically here and in another process; bad raw
inputs are refused with Error."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu

import wmrfmu
from wmrfmu import CTRL_OUT, ESTIMATE_OUT, H, RAW, RAW_SENSORS, ROBOT_OUT, status_of

DURATION = 60.0  # s of realistic-sensing: 60 000 control instants, ~6000 late poses

# Where a raw-mode Pair row holds each value (see wmrfmu.Pair).
AT = {name: 1 + k for k, name in enumerate(ROBOT_OUT + RAW + CTRL_OUT + ESTIMATE_OUT)}
# CSV column ← row value, compared at every instant.
ALWAYS = {"t_s": 0, "x_m": AT["x"], "y_m": AT["y"], "theta_rad": AT["theta"],
          "phi_dot_r_rad_s": AT["wheel_speed_R"], "phi_dot_l_rad_s": AT["wheel_speed_L"],
          "tau_r_nm": AT["tau_R"], "tau_l_nm": AT["tau_L"]}
# ... and once the estimator has its first pose (the CSV's estimate columns are empty before).
ESTIMATED = {"est_x_m": AT["estimated_x"], "est_y_m": AT["estimated_y"],
             "est_theta_rad": AT["estimated_theta"],
             "est_phi_dot_r_rad_s": AT["estimated_wheel_speed_R"],
             "est_phi_dot_l_rad_s": AT["estimated_wheel_speed_L"],
             "est_slip_r_m_s": AT["estimated_slip_R"], "est_slip_l_m_s": AT["estimated_slip_L"],
             "est_slip_lateral_m_s": AT["estimated_slip_lateral"],
             "est_gyro_bias_rad_s": AT["estimated_gyro_bias"]}


@pytest.fixture(scope="module")
def sensing(tmp_path_factory):
    """The short scenario's file and `wmr simulate`'s CSV of it (law ch4)."""
    folder = tmp_path_factory.mktemp("sensing")
    path = wmrfmu.short_sensing(folder, DURATION)
    header, rows = wmrfmu.reference_csv(folder, scenario=path, name="short-sensing")
    return path, header, rows


def raw_pair(version, path, name):
    return wmrfmu.Pair(version, name=name, raw=True,
                       ctrl_params={"scenario": path, "inputs": RAW_SENSORS},
                       robot_params={"scenario": path})


@pytest.mark.parametrize("version", [2, 3])
def test_cosimulation_with_raw_sensors_reproduces_wmr_simulate_bit_for_bit(version, sensing):
    path, header, ref = sensing
    pair = raw_pair(version, path, f"sensing{version}")
    pair.run_until(DURATION)
    pair.free()
    rows = pair.rows
    assert len(rows) == len(ref) == round(DURATION / H)
    worst = {}
    for name, j in ALWAYS.items():
        i = header.index(name)
        mismatches = sum(1 for a, b in zip(rows, ref) if a[j] != b[i])
        worst[name] = max(abs(a[j] - b[i]) for a, b in zip(rows, ref))
        assert mismatches == 0, f"{name}: {mismatches} rows differ, worst by {worst[name]}"
    # The law waits for the first pose (10 ms late): zero torque, ready 0, no estimate.
    ready = [a[AT["ready"]] for a in rows]
    estimated = [not math.isnan(b[header.index("est_x_m")]) for b in ref]
    assert ready == [1.0 if e else 0.0 for e in estimated]
    assert not estimated[0] and estimated[20] and sum(estimated) > 0.99 * len(ref)
    for name, j in ESTIMATED.items():
        i = header.index(name)
        mismatches = sum(1 for a, b, e in zip(rows, ref, estimated) if e and a[j] != b[i])
        assert mismatches == 0, f"{name}: {mismatches} rows differ"
    # The readings are the models', not the plant's: quantized, noisy, late.
    q = 2 * math.pi / 4096
    assert all(abs(a[AT["encoder_angle_R"]] / q - round(a[AT["encoder_angle_R"]] / q)) < 1e-6
               for a in rows[::97])
    assert rows[-1][AT["gyro_yaw_rate"]] != rows[-1][AT["yaw_rate"]]
    assert rows[-1][AT["pose_t"]] < rows[-1][0] - 0.009
    print(f"FMI {version}.0 raw-sensor co-simulation vs wmr simulate over {len(rows)} rows: "
          f"max |difference| per column = {worst} (estimate columns: 0 as well)")


@pytest.mark.parametrize("version", [2, 3])
def test_simulate_fmu_of_the_raw_controller_on_recorded_readings_gives_the_native_torques(
        version, sensing):
    """fmpy's simulate_fmu, the controller alone with `inputs = raw_sensors`, fed the robot's
    raw outputs as an input table (stamps included): the native torques, bit for bit, one
    row late (fmpy records after each doStep, the zero-order hold's value)."""
    path, header, ref = sensing
    n = 5000
    pair = raw_pair(version, path, f"record{version}")
    pair.run_until(n * H)
    pair.free()
    dtype = [("time", np.float64)] + [(name, np.float64) for name in RAW]
    raw0 = AT[RAW[0]]
    table = np.array([(k * H, *row[raw0:raw0 + len(RAW)]) for k, row in enumerate(pair.rows)],
                     dtype=dtype)
    result = simulate_fmu(
        str(wmrfmu.fmu_path("WmrController", version)),
        fmi_type="CoSimulation", start_time=0.0, stop_time=(n - 1) * H, step_size=H,
        output_interval=H, input=table, output=["tau_R", "tau_L", "ready"],
        start_values={"scenario": path, "inputs": RAW_SENSORS},
    )
    i_r, i_l = header.index("tau_r_nm"), header.index("tau_l_nm")
    got_r, got_l = list(result["tau_R"]), list(result["tau_L"])
    assert len(got_r) == n
    assert got_r[1:] == [row[i_r] for row in ref[:n - 1]]
    assert got_l[1:] == [row[i_l] for row in ref[:n - 1]]
    assert any(v != 0.0 for v in got_r) and result["ready"][-1] == 1.0


@pytest.mark.parametrize("version", [2, 3])
def test_a_state_saved_mid_run_reruns_the_rest_here_and_in_another_process(version, sensing,
                                                                         tmp_path):
    path, _, _ = sensing
    pair = raw_pair(version, path, f"state{version}")
    pair.run_until(5.0, record=False)
    saved = pair.save()
    pair.run_until(8.0)
    first = pair.rows
    assert len(first) == 3000
    pair.rows = []
    pair.restore(saved)
    pair.run_until(8.0)
    assert pair.rows == first
    pair.free()
    # A fresh pair, its configuration from the states (the scenario, `inputs`).
    fresh = wmrfmu.Pair(version, name=f"fresh-sensing{version}", raw=True)
    fresh.restore(saved)
    fresh.run_until(8.0)
    fresh.free()
    assert fresh.rows == first
    (tmp_path / "ctrl.bin").write_bytes(saved["ctrl"])
    (tmp_path / "robot.bin").write_bytes(saved["robot"])
    out = subprocess.run(
        [sys.executable, os.path.join(os.path.dirname(__file__), "restore_and_run.py"), str(version),
         str(tmp_path / "ctrl.bin"), str(tmp_path / "robot.bin"), saved["t"].hex(), "8.0", "raw"],
        check=True, capture_output=True, text=True,
        env=os.environ | {"PYTHONPATH": os.path.dirname(__file__)},
    ).stdout
    assert [tuple(float.fromhex(v) for v in line.split()) for line in out.splitlines()] == first
    print(f"FMI {version}.0 serialized state with sensors: controller {len(saved['ctrl'])} B, "
          f"robot {len(saved['robot'])} B")


@pytest.mark.parametrize("version", [2, 3])
def test_bad_raw_inputs_are_refused_with_error_and_change_nothing(version, sensing):
    path, _, _ = sensing
    pair = raw_pair(version, path, f"bad{version}")
    pair.run_until(0.1)
    c = pair.ctrl
    set_real = c.slave.setReal if version == 2 else c.slave.setFloat64
    before = c.get_reals(["pose_t", "gyro_yaw_rate", "tau_R"])
    for bad in [math.nan, math.inf]:
        assert status_of(set_real, [c.vr["gyro_yaw_rate"]], [bad]) == 3
        assert "`gyro_yaw_rate`" in c.log.text() and "not finite" in c.log.text()
    # A pose stamped later than the controller's time cannot have been measured yet.
    assert status_of(set_real, [c.vr["pose_t"]], [pair.t + 1.0]) == 3
    assert "`pose_t`" in c.log.text() and "stamped in the future" in c.log.text()
    assert c.get_reals(["pose_t", "gyro_yaw_rate", "tau_R"]) == before
    pair.run_until(0.2)  # the instances carry on
    pair.free()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_with_sensor_models_is_refused_naming_why(version, sensing):
    from fmpy.fmi2 import FMU2Model
    from fmpy.fmi3 import FMU3Model

    path, _, _ = sensing
    md, unzip = wmrfmu.unpacked("WmrRobot", version)
    cls = FMU2Model if version == 2 else FMU3Model
    f = cls(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.modelExchange.modelIdentifier,
            instanceName=f"me-sensing{version}")
    log = wmrfmu.Log()
    if version == 2:
        wmrfmu._LOGS[f"me-sensing{version}"] = log
        f.instantiate(callbacks=wmrfmu._fmi2_callbacks(), loggingOn=False)
    else:
        f.instantiate(loggingOn=False,
                      logMessage=lambda env, s, c, m: log.lines.append((s, c.decode(), m.decode())))
    wmrfmu.enter_init(f, version)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f.setString([vr["scenario"]], [path])
    assert status_of(f.exitInitializationMode) == 3
    assert "[sensors]" in log.text() and "co-simulation" in log.text()
    f.freeInstance()
