"""`simulate_fmu` of WmrController alone, fed the native loop's measurements as an input
table, gives the torques of the Rust API (`wmr simulate`) for the same inputs.

fmpy records the outputs right after each doStep, before it applies the next inputs: the
controller then shows the torque it applied over the step just taken (zero-order hold), so
fmpy's row k + 1 holds the native τ_k. The tolerance is zero (identical bits)."""

import numpy as np
import pytest
from fmpy import simulate_fmu

import wmrfmu

N = 5000  # 5 s of the circle


@pytest.mark.parametrize("version", [2, 3])
def test_simulate_fmu_with_an_input_table_gives_the_rust_torques(version, reference):
    header, ref = reference
    # The measurements the native loop fed its law: the robot FMU's outputs, which the
    # co-simulation test shows equal to the native plant's.
    pair = wmrfmu.Pair(version, name="table")
    pair.run_until(N * wmrfmu.H)
    pair.free()
    dtype = [("time", np.float64)] + [(n, np.float64) for n in wmrfmu.CTRL_IN]
    table = np.array([(k * wmrfmu.H, *row[1:9]) for k, row in enumerate(pair.rows)], dtype=dtype)
    result = simulate_fmu(
        str(wmrfmu.fmu_path("WmrController", version)),
        fmi_type="CoSimulation",
        start_time=0.0,
        stop_time=(N - 1) * wmrfmu.H,
        step_size=wmrfmu.H,
        output_interval=wmrfmu.H,
        input=table,
        output=["tau_R", "tau_L"],
    )
    i_r, i_l = header.index("tau_r_nm"), header.index("tau_l_nm")
    native_r = [row[i_r] for row in ref[:N]]
    native_l = [row[i_l] for row in ref[:N]]
    got_r, got_l = list(result["tau_R"]), list(result["tau_L"])
    assert len(got_r) == N
    assert got_r[0] == native_r[0] and got_l[0] == native_l[0]
    assert got_r[1:] == native_r[: N - 1]
    assert got_l[1:] == native_l[: N - 1]
