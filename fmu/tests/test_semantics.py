"""The exact FMI semantics, through fmpy, each point of issue 9 (deliverable 1): declared
min/max enforced when set and again when initialization ends, a bound on one step's work,
stop time, the state machines' tables, transactional doStep, restorable FMU states, no
panic text on the host's stderr, freeFMUState(NULL), numbers in logs, dependencies."""

import os
import subprocess
import sys
import textwrap

import pytest

import wmrfmu
from wmrfmu import H, status_of

ERROR = 3


def time_of(slave, version):
    if version == 3:
        return slave.slave.getFloat64([0])[0]
    return slave.slave.getRealStatus(2)  # fmi2LastSuccessfulTime


@pytest.mark.parametrize("version", [2, 3])
def test_declared_ranges_are_in_the_xml_with_units(version):
    md, _ = wmrfmu.unpacked("WmrRobot", version)
    v = {x.name: x for x in md.modelVariables}
    for name, unit in [("mass", "kg"), ("yaw_inertia", "kg.m2"), ("wheel_inertia", "kg.m2"),
                       ("wheel_radius", "m"), ("half_track", "m"), ("control_period", "s")]:
        assert v[name].unit == unit, name
        assert float(v[name].min) > 0.0 and float(v[name].max) > float(v[name].min), name
    assert int(v["plant_substeps"].min) == 1 and int(v["plant_substeps"].max) == 1_000_000


@pytest.mark.parametrize("version", [2, 3])
def test_a_value_outside_min_max_is_refused_when_set_and_nothing_changes(version):
    r = wmrfmu.Slave("WmrRobot", version, name=f"range{version}")
    wmrfmu.enter_init(r.slave, version)
    assert status_of(r.set, "mass", 1e-300) == ERROR
    assert "`mass` = 1e-300 is outside its declared range" in r.log.text(), r.log.text()
    assert r.get_reals(["mass"]) == [12.0]
    assert status_of(r.set, "plant_substeps", 2147483647) == ERROR
    assert "`plant_substeps` = 2147483647 is outside its declared range [1, 1000000]" in r.log.text()
    get_int = r.slave.getInteger if version == 2 else r.slave.getInt32
    assert get_int([r.vr["plant_substeps"]]) == [1]
    r.slave.exitInitializationMode()
    r.step(0.0, H)
    r.free()


@pytest.mark.parametrize("version", [2, 3])
def test_ranges_are_checked_again_when_initialization_ends(version, tmp_path):
    """A scenario file may bring values the parameters' ranges refuse: exitInitializationMode
    refuses them, naming the parameter, instead of panicking in the dynamics."""
    path = wmrfmu.circle_with(tmp_path, {"mass_kg = 12.0": "mass_kg = 1e-300",
                                         "yaw_inertia_kg_m2 = 0.6": "yaw_inertia_kg_m2 = 1e-300",
                                         "wheel_inertia_kg_m2 = 0.01": "wheel_inertia_kg_m2 = 1e-300"})
    r = wmrfmu.Slave("WmrRobot", version, name=f"recheck{version}")
    wmrfmu.enter_init(r.slave, version)
    r.set("scenario", path)
    assert status_of(r.slave.exitInitializationMode) == ERROR
    assert "`mass` = 1e-300 is outside its declared range" in r.log.text(), r.log.text()
    assert "panic" not in r.log.text()
    r.slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_a_step_whose_work_exceeds_the_bound_is_refused_at_once(version):
    r = wmrfmu.Slave("WmrRobot", version, name=f"work{version}")
    r.initialize()
    before = r.save()
    assert status_of(r.slave.doStep, 0.0, 1e16) == ERROR
    assert "one doStep does at most 10000000" in r.log.text(), r.log.text()
    assert r.save() == before
    r.free()
    big = wmrfmu.Slave("WmrRobot", version, name=f"work-sub{version}")
    big.initialize(params={"plant_substeps": 1_000_000})
    assert status_of(big.slave.doStep, 0.0, 20 * H) == ERROR  # 2e7 RK4 steps
    big.step(0.0, H)  # 1e6 RK4 steps: allowed
    big.free()


@pytest.mark.parametrize("version", [2, 3])
def test_stop_before_start_is_refused_and_no_step_goes_past_the_stop_time(version):
    c = wmrfmu.Slave("WmrController", version, name=f"stop{version}")
    assert status_of(wmrfmu.enter_init, c.slave, version, 1.0, 0.5) == ERROR
    assert "stop time 0.5 s is before the start time 1.0 s" in c.log.text(), c.log.text()
    c.slave.reset()
    wmrfmu.enter_init(c.slave, version, 0.0, 0.005)
    c.slave.exitInitializationMode()
    t = 0.0
    for _ in range(5):
        c.step(t, H)
        t += H
    before = c.save()
    assert status_of(c.slave.doStep, t, H) == ERROR
    assert "ends after the stop time 0.005 s" in c.log.text(), c.log.text()
    assert c.save() == before
    c.free()


@pytest.mark.parametrize("version", [2, 3])
def test_terminate_in_initialization_mode_is_an_error(version):
    c = wmrfmu.Slave("WmrController", version, name=f"term{version}")
    wmrfmu.enter_init(c.slave, version)
    assert status_of(c.slave.terminate) == ERROR
    assert "Terminate is not allowed in initialization mode" in c.log.text()
    c.slave.exitInitializationMode()
    c.free()  # terminate in step mode is fine


def test_fmi2_has_no_getter_before_initialization_but_fmi3_gives_start_values():
    two = wmrfmu.Slave("WmrController", 2, name="get-inst2")
    assert status_of(two.slave.getReal, [two.vr["C"]]) == ERROR
    assert "Get is not allowed in the instantiated state" in two.log.text()
    two.slave.freeInstance()
    three = wmrfmu.Slave("WmrController", 3, name="get-inst3")
    assert three.slave.getFloat64([three.vr["C"]]) == [1.0]
    three.slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_a_failed_step_changes_nothing(version):
    r = wmrfmu.Slave("WmrRobot", version, name=f"fail{version}")
    r.initialize()
    r.step(0.0, H)
    before, t_before = r.save(), time_of(r, version)
    y_before = r.get_reals(wmrfmu.ROBOT_OUT)
    r.set_reals(["tau_R", "tau_L"], [1e308, -1e308])
    assert status_of(r.slave.doStep, H, 5 * H) == ERROR
    assert "would not be finite" in r.log.text(), r.log.text()
    assert time_of(r, version) == t_before
    assert r.get_reals(wmrfmu.ROBOT_OUT) == y_before
    r.set_reals(["tau_R", "tau_L"], [0.0, 0.0])
    after = r.save()
    r.restore(before)
    r.set_reals(["tau_R", "tau_L"], [0.0, 0.0])
    assert r.save() == after  # only the inputs differ from before the failed step
    r.step(H, H)
    r.free()


@pytest.mark.parametrize("version", [2, 3])
def test_every_state_get_fmu_state_returns_restores(version):
    """A parameter inside its declared range that the law refuses (ρ = 1, the law needs
    ρ < 1) is only refused when initialization ends; a state saved before restores as it
    was, in a fresh instance, and that one refuses the same at exitInitializationMode."""
    a = wmrfmu.Slave("WmrController", version, name=f"rho-a{version}")
    wmrfmu.enter_init(a.slave, version)
    a.set("ch4_rho", 1.0)
    saved = a.save()
    b = wmrfmu.Slave("WmrController", version, name=f"rho-b{version}")
    b.restore(saved)
    assert b.get_reals(["ch4_rho"]) == [1.0]
    assert status_of(b.slave.exitInitializationMode) == ERROR
    assert "rho" in b.log.text(), b.log.text()
    a.slave.freeInstance()
    b.slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_free_fmu_state_of_null_is_ignored(version):
    c = wmrfmu.Slave("WmrController", version, name=f"nullstate{version}")
    s = c.slave
    if version == 2:
        assert status_of(s.fmi2FreeFMUstate, s.component, None) == 0
    else:
        assert status_of(s.fmi3FreeFMUState, s.component, None) == 0
    s.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_numbers_in_logs_are_in_shortest_round_trip_form(version):
    c = wmrfmu.Slave("WmrController", version, name=f"numbers{version}")
    wmrfmu.enter_init(c.slave, version, start=1e-300)
    assert "initialization mode at t = 1e-300 s" in c.log.text(), c.log.text()
    c.slave.exitInitializationMode()
    assert status_of(c.slave.doStep, 0.1, H) == ERROR
    assert "communication point 0.1 s is not the FMU's time 1e-300 s" in c.log.text(), c.log.text()
    assert max(len(m) for _, _, m in c.log.lines) < 200
    c.free()


NO_PANIC_ON_STDERR = textwrap.dedent("""
    import sys
    import wmrfmu
    version, path = int(sys.argv[1]), sys.argv[2]
    r = wmrfmu.Slave("WmrRobot", version, name="stderr")
    wmrfmu.enter_init(r.slave, version)
    for name in ["mass", "yaw_inertia", "wheel_inertia"]:
        assert wmrfmu.status_of(r.set, name, 1e-300) == 3
    r.set("scenario", path)
    assert wmrfmu.status_of(r.slave.exitInitializationMode) == 3
    print(r.log.text())
    r.slave.freeInstance()
""")


@pytest.mark.parametrize("version", [2, 3])
def test_no_panic_message_reaches_the_hosts_stderr(version, tmp_path):
    path = wmrfmu.circle_with(tmp_path, {"mass_kg = 12.0": "mass_kg = 1e-300",
                                         "yaw_inertia_kg_m2 = 0.6": "yaw_inertia_kg_m2 = 1e-300",
                                         "wheel_inertia_kg_m2 = 0.01": "wheel_inertia_kg_m2 = 1e-300"})
    out = subprocess.run([sys.executable, "-c", NO_PANIC_ON_STDERR, str(version), path],
                         capture_output=True, text=True,
                         env=os.environ | {"PYTHONPATH": os.path.dirname(__file__)})
    assert out.returncode == 0, out.stderr
    assert "panicked" not in out.stderr and "panic" not in out.stdout, (out.stdout, out.stderr)
    assert "outside its declared range" in out.stdout


@pytest.mark.parametrize("version", [2, 3])
def test_dependencies_and_initial_unknowns_are_complete(version):
    md, _ = wmrfmu.unpacked("WmrRobot", version)
    init = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in md.initialUnknowns}
    assert {"scenario", "x0"} <= init["x"], init["x"]
    assert {"scenario", "theta0"} <= init["theta"]
    assert {"wheel_radius", "half_track", "slip_right"} <= init["yaw_rate"]
    outs = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in md.outputs}
    if version == 3:
        assert "time" in outs["yaw_rate"] and "time" not in outs["x"]
    assert outs["x"] == set()
    mdc, _ = wmrfmu.unpacked("WmrController", version)
    outs = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in mdc.outputs}
    assert set(wmrfmu.CTRL_IN) <= outs["tau_R"]
    init = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in mdc.initialUnknowns}
    assert {"law", "C", "ch4_rho", "x"} <= init["tau_R"]
