"""WmrRobot as model exchange, FMI 2.0 and 3.0, in the same FMU as its co-simulation (one
model identifier, one binary): continuous states x, y, θ, φ_R, φ_L, φ̇_R, φ̇_L, derivatives
from the plant's own right-hand side, time events where the slip patch and the payload
switch, the wheel torques as inputs.

The closed loop: fmpy's CVode (BDF) integrates the robot, the controller runs as
co-simulation, the torque held over each 1 ms period (the same zero-order hold as `wmr
simulate`, whose plant is RK4 at 1 kHz). The two runs then differ only by the integrators'
errors, as the loop amplifies them."""

import math
from ctypes import c_double, c_void_p

import numpy as np
import pytest
from fmpy import simulate_fmu

import wmrfmu
from wmrfmu import ROOT, status_of

RTOL = 1e-10  # CVode's relative tolerance in the closed loop (absolute: RTOL × nominal 1)
STATES = ["x", "y", "theta", "wheel_angle_R", "wheel_angle_L", "wheel_speed_R", "wheel_speed_L"]


def pose_difference(rows, header, ref):
    """The largest distance between the master's and the native run's position of M over the
    run [m], and when."""
    ix, iy = header.index("x_m"), header.index("y_m")
    d = [math.hypot(a[6] - b[ix], a[7] - b[iy]) for a, b in zip(rows, ref, strict=True)]
    k = max(range(len(d)), key=d.__getitem__)
    return d[k], rows[k][0]


def native_difference(header, ref, other):
    ix, iy = header.index("x_m"), header.index("y_m")
    d = [math.hypot(a[ix] - b[ix], a[iy] - b[iy]) for a, b in zip(ref, other, strict=True)]
    k = max(range(len(d)), key=d.__getitem__)
    return d[k], ref[k][0]


@pytest.fixture(scope="module")
def circle_runs():
    return {v: wmrfmu.exchange_loop(v, RTOL, name=f"me{v}") for v in [2, 3]}


def test_cvode_on_the_me_robot_tracks_wmr_simulate_within_1e_5_m_over_60_s(circle_runs, reference):
    header, ref = reference
    it = header.index("tau_r_nm")
    for version, (rows, robot) in circle_runs.items():
        assert len(rows) == len(ref) == 60000
        worst, at = pose_difference(rows, header, ref)
        dtau = max(abs(a[9] - b[it]) for a, b in zip(rows, ref))
        print(f"FMI {version}.0 ME under CVode (rtol {RTOL}) vs wmr simulate: max |Δp| = {worst:.3g} m "
              f"at t = {at:.3f} s, max |Δτ_R| = {dtau:.3g} N·m")
        assert worst < 1e-5, f"FMI {version}.0: {worst} m at t = {at} s"
        assert robot.event_times == []  # the circle has no patch and no payload
    # One core, one solver: FMI 2.0 and 3.0 give the same numbers, bit for bit.
    assert circle_runs[2][0] == circle_runs[3][0]


def test_the_difference_is_cvodes_own_error(circle_runs, reference, tmp_path):
    """Where the difference comes from. Not RK4's error: against RK4 at 10 kHz
    (plant_substeps = 10) the native run moves far less than CVode's tight run differs. Not
    the closed loop amplifying rounding: x(0) moved by 1e-12 m moves the native run by about
    1e-12 m (the laws are smooth since issue 7; ch4's old switching term amplified such a
    difference to 2e-7 m). It is CVode's own global error: at rtol 1e-6 the run is far worse
    than at RTOL (over the first 2 s, where the start's transient makes it largest), and the
    difference scales with rtol to a power near 1."""
    header, ref = reference
    tight, _ = pose_difference(circle_runs[2][0], header, ref)
    loose_rows, _ = wmrfmu.exchange_loop(2, 1e-6, t_end=2.0, name="me-loose")
    loose, at = pose_difference(loose_rows, header, ref[:len(loose_rows)])
    tight_2s, _ = pose_difference(circle_runs[2][0][:len(loose_rows)], header, ref[:len(loose_rows)])
    _, rk4_10k = wmrfmu.reference_csv(
        tmp_path / "rk4-10k", wmrfmu.circle_with(tmp_path, {"plant_substeps = 1": "plant_substeps = 10"},
                                                 name="substeps.toml"))
    rk4, rk4_at = native_difference(header, ref, rk4_10k)
    _, moved = wmrfmu.reference_csv(
        tmp_path / "moved", wmrfmu.circle_with(tmp_path, {"x_m = -4.0": "x_m = -4.000000000001"},
                                               name="moved.toml"))
    sensitivity, s_at = native_difference(header, ref, moved)
    print(f"max |Δp| vs wmr simulate: over 2 s CVode rtol 1e-6 {loose:.3g} m (t = {at:.3f} s), "
          f"rtol {RTOL} {tight_2s:.3g} m; over 60 s rtol {RTOL} {tight:.3g} m; RK4 10 kHz vs 1 kHz {rk4:.3g} m (t = {rk4_at:.3f} s); "
          f"native with x(0) + 1e-12 m {sensitivity:.3g} m (t = {s_at:.3f} s)")
    assert loose > 10 * tight_2s
    assert max(rk4, sensitivity) < tight / 10, (tight, rk4, sensitivity)
    order = math.log(loose / tight_2s) / math.log(1e-6 / RTOL)
    assert 0.6 < order < 1.2, (order, loose, tight_2s)


EVENTS = f"""base = "{ROOT}/scenarios/wet-patch.toml"
name = "events"
description = "wet-patch with a payload at 25.5 s: five switches"

[payload]
time_s = 25.5
mass_factor = 1.5
inertia_factor = 1.0
"""
SWITCHES = [20.0, 21.0, 25.5, 30.0, 31.0]


@pytest.fixture
def events_scenario(tmp_path):
    path = tmp_path / "events.toml"
    path.write_text(EVENTS)
    return str(path)


@pytest.mark.parametrize("version", [2, 3])
def test_time_events_are_announced_where_the_profiles_switch(version, events_scenario):
    """Event update after event update, nextEventTime walks through the patch's four ramp
    ends and the payload's time, then is undefined; the payload's mass shows in the wheel
    accelerations from its event update on, not before."""
    r = wmrfmu.ExchangeRobot(version, RTOL, name=f"ev{version}", params={"scenario": events_scenario})
    f = r.fmu
    seen = []
    while r.next_event is not None:
        t = r.next_event
        seen.append(t)
        f.setTime(t)
        before = r.get(["der(wheel_speed_R)"])[0]
        f.enterEventMode()
        r.update()
        f.enterContinuousTimeMode()
        after = r.get(["der(wheel_speed_R)"])[0]
        if t == 25.5:
            assert after != before, "the payload did not switch the dynamics at its event"
        else:
            assert after == before, f"t = {t}: a slip switch changed the right-hand side"
    assert seen == SWITCHES
    assert r.next_event is None
    r.free()


def test_the_closed_loop_through_the_events_tracks_wmr_simulate(events_scenario, tmp_path):
    """Through the five switches and 9 s beyond the last (40 s)."""
    header, ref = wmrfmu.reference_csv(tmp_path / "ref", events_scenario, name="events")
    rows, robot = wmrfmu.exchange_loop(2, RTOL, t_end=40.0, scenario=events_scenario,
                                       name="me-events")
    ref = ref[:len(rows)]
    assert len(robot.event_times) == len(SWITCHES)
    assert all(abs(a - b) <= wmrfmu.EVENT_TOLERANCE for a, b in zip(robot.event_times, SWITCHES))
    worst, at = pose_difference(rows, header, ref)
    print(f"wet patch + payload, FMI 2.0 ME under CVode vs wmr simulate: max |Δp| = {worst:.3g} m "
          f"at t = {at:.3f} s; events at {robot.event_times}")
    assert worst < 1e-5


@pytest.mark.parametrize("version", [2, 3])
def test_fmpys_own_model_exchange_run_agrees_with_the_rk4_robot(version):
    """fmpy's simulate_fmu drives the ME robot by itself (its CVode at rtol 1e-12, its event
    handling, through the wet patch's time events at 20 and 21 s) with no torque: the same
    trajectory as the co-simulation robot's RK4 at 1 kHz, open loop."""
    path = str(wmrfmu.fmu_path("WmrRobot", version))
    start = {"scenario": "wet-patch.toml"}
    names = ["x", "y", "theta", "wheel_speed_R"]
    me = simulate_fmu(path, fmi_type="ModelExchange", stop_time=22.0, output_interval=0.01,
                      relative_tolerance=1e-12, start_values=start, output=names)
    cs = simulate_fmu(path, fmi_type="CoSimulation", stop_time=22.0, step_size=0.001,
                      output_interval=0.01, start_values=start, output=names)
    t_me, t_cs = me["time"], cs["time"]
    common = np.intersect1d(np.round(t_me, 9), np.round(t_cs, 9))
    assert len(common) > 2000


    def pick(r):  # the last row at each common time (an event repeats its time)
        t = np.round(r["time"], 9)
        return r[[np.flatnonzero(t == c)[-1] for c in common]]

    a, b = pick(me), pick(cs)
    worst = max(float(np.max(np.abs(a[n] - b[n]))) for n in names[:2])
    print(f"FMI {version}.0 simulate_fmu ME vs CS robot, no torque, wet patch, 22 s: max |Δx|,|Δy| = {worst:.3g} m")
    # RK4 at 1 kHz is within 1e-10 m of RK4 at 10 kHz here: what remains is CVode's error
    # (≈ 9e-8 m at rtol 1e-10, without the closed loop's restarts every millisecond).
    assert worst < 1e-8


def _array(values):
    return (c_double * len(values))(*values)


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_calls_follow_the_state_machine_and_refuse_bad_input(version):
    r = wmrfmu.ExchangeRobot(version, RTOL, name=f"sm{version}")
    f = r.fmu
    x = _array([0.0] * 7)
    f.getContinuousStates(x, 7)
    start = list(x)
    # Continuous-Time Mode: states, time and torques may be set; NaN or a wrong count is refused
    # and changes nothing.
    assert status_of(f.setContinuousStates, _array([float("nan")] + start[1:]), 7) == 3
    assert status_of(f.setContinuousStates, _array(start[:6]), 6) == 3
    f.getContinuousStates(x, 7)
    assert list(x) == start
    assert "is not finite" in r.log.text() and "the model has 7" in r.log.text()
    f.setTime(1.0)
    r.set(["tau_R", "tau_L"], [2.0, 1.0])
    dx = _array([0.0] * 7)
    r.get_dx(dx, 7)
    # The derivative variables read the same numbers as GetDerivatives.
    assert r.get([f"der({n})" for n in STATES]) == list(dx)
    assert list(dx)[3:5] == start[5:7]
    # The FMU state, in Continuous-Time Mode, restores time, states and mode.
    saved = wmrfmu.Slave.save(type("S", (), {"version": version, "slave": f})())
    f.setTime(2.0)
    f.setContinuousStates(_array([s + 1.0 for s in start]), 7)
    wmrfmu.Slave.restore(type("S", (), {"version": version, "slave": f})(), saved)
    again = _array([0.0] * 7)
    r.get_dx(again, 7)
    assert list(again) == list(dx)
    # Event Mode: no states set there; no co-simulation step at all.
    f.enterEventMode()
    assert status_of(f.setContinuousStates, x, 7) == 3
    assert "SetContinuousStates is not allowed in event mode" in r.log.text()
    step = f.dll.fmi2DoStep if version == 2 else f.dll.fmi3DoStep
    args = (c_void_p(f.component), c_double(1.0), c_double(0.001), 0) if version == 2 else \
        (c_void_p(f.component), c_double(1.0), c_double(0.001), False, None, None, None, None)
    assert step(*args) == 3
    assert "DoStep is not a function of model exchange" in r.log.text()
    r.update()
    f.enterContinuousTimeMode()
    r.free()


@pytest.mark.parametrize("version", [2, 3])
def test_only_the_robot_has_model_exchange_and_interfaces_do_not_mix(version):
    from fmpy.fmi2 import FMU2Model
    from fmpy.fmi3 import FMU3Model

    md, unzip = wmrfmu.unpacked("WmrController", version)
    assert md.modelExchange is None
    model = FMU2Model if version == 2 else FMU3Model
    c = model(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName=f"ctrl-me{version}")
    with pytest.raises(Exception):
        if version == 2:
            c.instantiate(callbacks=wmrfmu._fmi2_callbacks())
        else:
            c.instantiate(logMessage=lambda *a: None)
    # A co-simulation robot answers no model-exchange call, and its state does not restore
    # into a model-exchange instance.
    cs = wmrfmu.Slave("WmrRobot", version, name=f"cs-robot{version}")
    cs.initialize()
    cs.step(0.0, 0.001)
    set_time = cs.slave.dll.fmi2SetTime if version == 2 else cs.slave.dll.fmi3SetTime
    assert set_time(c_void_p(cs.slave.component), c_double(0.5)) == 3
    assert "SetTime is not a function of co-simulation" in cs.log.text()
    data = cs.save()
    me = wmrfmu.ExchangeRobot(version, RTOL, name=f"me-robot{version}")
    holder = type("S", (), {"version": version, "slave": me.fmu})()
    assert status_of(wmrfmu.Slave.restore, holder, data) == 3
    assert "which a model exchange instance does not have" in me.log.text()
    me.free()
    cs.free()
