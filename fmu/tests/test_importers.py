"""Importers we did not write, from PyPI (pinned in fmu/requirements.txt):

- Renault's fmu-manipulation-toolbox: `fmutool -check` on all four FMUs must say compliant,
  with no semantic error;
- OSP libcosim through libcosimpy: the FMI 2.0 closed loop of the 60 s circle.

libcosim's fixed-step algorithm steps every FMU, then copies outputs to inputs (Jacobi): the
robot applies over [t, t + h] the torque the controller computed at t − h, one period later
than `wmr simulate`, whose law and plant are coupled in sequence. So the run is not the
native one; it is checked (a) bit for bit against an fmpy master that couples the same two
FMUs in libcosim's order, and (b) against the native run within stated tolerances."""

import math
import subprocess

import pytest

import wmrfmu
from wmrfmu import CTRL_IN, CTRL_OUT, H, ROBOT_OUT

N = 60000


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", ["WmrController", "WmrRobot"])
def test_fmutool_check_says_compliant(model, version):
    fmutool = wmrfmu.VENV_BIN / "fmutool"
    assert fmutool.exists(), f"{fmutool} is missing: scripts/test-fmu installs it"
    out = subprocess.run([str(fmutool), "-input", str(wmrfmu.fmu_path(model, version)), "-check"],
                         capture_output=True, text=True)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert f"This FMU seems to be compliant with FMI-{version}.0." in text, text
    assert f"No semantic error against the FMI-{version} standard." in text, text
    assert "ERROR" not in text and "WARNING" not in text, text


def libcosim_run(ssp=False):
    """The FMI 2.0 closed loop in libcosim, 1 ms steps to 60 s — the FMUs connected through
    libcosimpy's API, or `WmrClosedLoop.ssp` as `wmr fmu` wrote it: per step the robot's pose
    and the controller's τ_R, e1, e2 as libcosim's time-series observer recorded them."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    if ssp:
        path = wmrfmu.FMU_DIR / "WmrClosedLoop.ssp"
        assert path.exists(), f"{path} is missing: `wmr fmu` writes it"
        # The step size comes from the SSD's DefaultExperiment (osp:FixedStepAlgorithm).
        ex = CosimExecution.from_ssp_file(ssp_path=str(path))
        c = ex.slave_index_from_instance_name("controller")
        r = ex.slave_index_from_instance_name("robot")
    else:
        ex = CosimExecution.from_step_size(step_size=int(H * 1e9))  # ns
        c = ex.add_local_slave(CosimLocalSlave(fmu_path=str(wmrfmu.fmu_path("WmrController", 2)),
                                               instance_name="controller"))
        r = ex.add_local_slave(CosimLocalSlave(fmu_path=str(wmrfmu.fmu_path("WmrRobot", 2)),
                                               instance_name="robot"))
    assert ex.num_slaves() == 2
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(c)}
    rv = {v.name.decode(): v.reference for v in ex.slave_variables(r)}
    if not ssp:
        for name in CTRL_IN:
            assert ex.connect_real_variables(r, rv[name], c, cv[name]) == 0, name
        for name in ["tau_R", "tau_L"]:
            assert ex.connect_real_variables(c, cv[name], r, rv[name]) == 0, name
    obs = CosimObserver.create_time_series(buffer_size=N + 1000)
    assert ex.add_observer(obs)
    series = [(r, rv, "x"), (r, rv, "y"), (c, cv, "tau_R"), (c, cv, "e1"), (c, cv, "e2")]
    for slave, vrs, name in series:
        assert obs.start_time_series(slave, vrs[name], CosimVariableType.REAL)
    assert ex.simulate_until(target_time=int(60e9))
    assert ex.status().current_time == int(60e9)
    out = {}
    for slave, vrs, name in series:
        times_ns, steps, values = obs.time_series_real_samples(slave, vrs[name], from_step=0,
                                                               sample_count=N + 1)
        # Step 0 (the initial values, t = 0) to N − 1 (t = 59.999 s).
        assert list(steps[:N]) == list(range(N)), name
        assert times_ns[N - 1] == (N - 1) * int(H * 1e9), name
        out[name] = list(values[:N])
    return out


def fmpy_in_libcosim_order():
    """The same two FMUs through fmpy, coupled as libcosim does: step both, then read all
    outputs, then set all inputs."""
    ctrl = wmrfmu.Slave("WmrController", 2, name="jacobi-ctrl")
    robot = wmrfmu.Slave("WmrRobot", 2, name="jacobi-robot")
    ctrl.initialize()
    robot.initialize()
    u = ctrl.get_reals(CTRL_OUT)
    robot.set_reals(["tau_R", "tau_L"], u[:2])
    rows = {"x": [], "y": [], "tau_R": [], "e1": [], "e2": []}
    t = 0.0
    y = robot.get_reals(ROBOT_OUT)
    for _ in range(N):
        for name, v in zip(["x", "y", "tau_R", "e1", "e2"], [y[5], y[6], u[0], u[2], u[3]]):
            rows[name].append(v)
        ctrl.step(t, H)
        robot.step(t, H)
        t += H
        y = robot.get_reals(ROBOT_OUT)
        u = ctrl.get_reals(CTRL_OUT)
        ctrl.set_reals(CTRL_IN, y)
        robot.set_reals(["tau_R", "tau_L"], u[:2])
    ctrl.free()
    robot.free()
    return rows


@pytest.fixture(scope="module")
def cosim():
    return libcosim_run()


def test_libcosim_runs_the_closed_loop_as_an_fmpy_master_in_its_coupling_order(cosim):
    replica = fmpy_in_libcosim_order()
    for name in ["x", "y", "tau_R", "e1", "e2"]:
        mismatches = sum(1 for a, b in zip(cosim[name], replica[name]) if a != b)
        assert mismatches == 0, f"{name}: {mismatches} of {N} samples differ"


def test_libcosim_runs_the_ssp_of_the_closed_loop(cosim):
    """WmrClosedLoop.ssp (SSP 1.0: both FMUs, their connections, the circle's parameters as
    SSVs, a 1 ms fixed-step experiment) loaded by libcosim gives the run of the FMUs
    connected by hand, bit for bit: the same coupling order (see the module doc; its
    distance to `wmr simulate` is the next test's)."""
    from_ssp = libcosim_run(ssp=True)
    for name in ["x", "y", "tau_R", "e1", "e2"]:
        mismatches = sum(1 for a, b in zip(from_ssp[name], cosim[name]) if a != b)
        assert mismatches == 0, f"{name}: {mismatches} of {N} samples differ"


def test_the_ssp_is_well_formed():
    import zipfile

    from lxml import etree

    z = zipfile.ZipFile(wmrfmu.FMU_DIR / "WmrClosedLoop.ssp")
    assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/WmrController.fmu",
                                    "resources/WmrRobot.fmu", "resources/controller.ssv",
                                    "resources/robot.ssv"]
    assert z.read("resources/WmrRobot.fmu") == wmrfmu.fmu_path("WmrRobot", 2).read_bytes()
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    links = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in ssd.iterfind(".//ssd:Connection", ns)}
    # Every robot output to the controller input of the same name: the state and the raw
    # sensor readings (which the controller reads when its `inputs` is raw_sensors).
    assert links == {("robot", n, "controller", n) for n in CTRL_IN + wmrfmu.RAW} | \
        {("controller", n, "robot", n) for n in ["tau_R", "tau_L"]}
    robot = etree.fromstring(z.read("resources/robot.ssv"))
    values = {p.get("name"): p[0].get("value") for p in robot.iterfind(".//ssv:Parameter", ns)}
    assert values["mass"] == "12.0" and values["x0"] == "-4.0" and values["scenario"] == ""


def test_libcosim_closed_loop_tracks_like_the_native_run_within_tolerance(cosim, reference):
    header, ref = reference
    ix, iy, it = header.index("x_m"), header.index("y_m"), header.index("tau_r_nm")
    i1, i2 = header.index("e1_m"), header.index("e2_m")
    # The first period applies the same torque in both: the same bits.
    assert cosim["x"][1] == ref[1][ix] and cosim["tau_R"][0] == ref[0][it]
    pose = max(math.hypot(cosim["x"][k] - ref[k][ix], cosim["y"][k] - ref[k][iy]) for k in range(N))
    steady = range(40000, N)  # the circle's steady window, 40–60 s
    e_max = max(math.hypot(cosim["e1"][k], cosim["e2"][k]) for k in steady)
    e_max_native = max(math.hypot(ref[k][i1], ref[k][i2]) for k in steady)
    rms = math.sqrt(sum(cosim["e1"][k] ** 2 + cosim["e2"][k] ** 2 for k in steady) / len(steady))
    rms_native = math.sqrt(sum(ref[k][i1] ** 2 + ref[k][i2] ** 2 for k in steady) / len(steady))
    print(f"libcosim (Jacobi, one period of actuation delay) vs wmr simulate: max pose "
          f"difference {pose:.3e} m; steady max|e| {e_max:.3e} vs {e_max_native:.3e} m, "
          f"rms {rms:.3e} vs {rms_native:.3e} m")
    # Measured: 1.07e-3 m; 1.147e-3 vs 1.140e-3 m; 1.108e-3 vs 1.115e-3 m.
    assert pose < 3e-3
    assert e_max < 1.5 * e_max_native and rms < 1.5 * rms_native


def test_libcosim_applies_the_ssps_parameter_values(tmp_path):
    """The SSV is what sets the parameters: the SSP with the robot's x0 edited to -3.5 starts
    there in libcosim."""
    import zipfile

    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    src = zipfile.ZipFile(wmrfmu.FMU_DIR / "WmrClosedLoop.ssp")
    edited = tmp_path / "edited.ssp"
    with zipfile.ZipFile(edited, "w") as z:
        for name in src.namelist():
            data = src.read(name)
            if name == "resources/robot.ssv":
                old = b'<ssv:Parameter name="x0"><ssv:Real value="-4.0"'
                assert old in data
                data = data.replace(old, b'<ssv:Parameter name="x0"><ssv:Real value="-3.5"')
            z.writestr(name, data)
    ex = CosimExecution.from_ssp_file(ssp_path=str(edited))
    r = ex.slave_index_from_instance_name("robot")
    x = next(v.reference for v in ex.slave_variables(r) if v.name.decode() == "x")
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    assert ex.step(1)
    assert abs(obs.last_real_values(r, [x])[0] + 3.5) < 1e-3
