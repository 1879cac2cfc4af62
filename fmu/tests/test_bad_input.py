"""Bad input never crashes the importer: NaN/inf inputs and parameters, wrong tokens,
calls out of order, unknown value references and illegal step sizes give error statuses
and a log line, and the instance (and the host) carry on."""

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

import wmrfmu

H = wmrfmu.H


def status_of(call, *args):
    try:
        call(*args)
    except FMICallException as e:
        return e.status
    return 0


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_inputs_and_parameters_are_rejected_and_logged(version, bad):
    c = wmrfmu.Slave("WmrController", version, name=f"nan{version}")
    slave = c.slave
    set_real = slave.setReal if version == 2 else slave.setFloat64
    # A parameter, before initialization.
    if version == 2:
        slave.setupExperiment(startTime=0.0)
    assert status_of(set_real, [c.vr["C"]], [bad]) == 3
    assert "`C`" in c.log.text() and "not finite" in c.log.text()
    if version == 2:
        slave.enterInitializationMode()
    else:
        slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    before = c.get_reals(["tau_R", "tau_L"])
    assert status_of(set_real, [c.vr["x"]], [bad]) == 3
    assert "`x`" in c.log.text()
    # The previous value stands; the instance keeps working.
    assert c.get_reals(["x"]) == [-4.0]
    assert c.get_reals(["tau_R", "tau_L"]) == before
    c.step(0.0, H)
    c.free()


@pytest.mark.parametrize("version", [2, 3])
def test_wrong_guid_or_token_makes_instantiate_return_null(version):
    md, unzip = wmrfmu.unpacked("WmrController", version)
    cls = FMU2Slave if version == 2 else FMU3Slave
    slave = cls(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzip,
                modelIdentifier=md.coSimulation.modelIdentifier, instanceName="wrong")
    with pytest.raises(Exception, match="[Ff]ailed to instantiate"):
        slave.instantiate()
    # The robot's token does not open the controller's model either: the token picks the model.
    md_r, _ = wmrfmu.unpacked("WmrRobot", version)
    other = cls(guid=md_r.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName="robot-through-controller-binary")
    other.instantiate()  # same binary: the robot's token instantiates the robot
    other.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_calls_out_of_order_and_unknown_value_references_are_errors(version):
    c = wmrfmu.Slave("WmrController", version, name=f"order{version}")
    s = c.slave
    get_real = s.getReal if version == 2 else s.getFloat64
    # doStep before initialization, outputs before initialization.
    assert status_of(s.doStep, 0.0, H) == 3
    assert "not allowed in the instantiated state" in c.log.text()
    assert status_of(get_real, [c.vr["tau_R"]]) == 3
    assert status_of(s.exitInitializationMode) == 3
    c.initialize()
    assert status_of(get_real, [4242]) == 3
    assert "unknown value reference 4242" in c.log.text()
    # An output is not settable; a parameter is not settable in step mode.
    set_real = s.setReal if version == 2 else s.setFloat64
    assert status_of(set_real, [c.vr["tau_R"]], [1.0]) == 3
    assert status_of(set_real, [c.vr["C"]], [2.0]) == 3
    # A Real read through the Integer API.
    get_int = s.getInteger if version == 2 else s.getInt32
    assert status_of(get_int, [c.vr["C"]]) == 3
    # A bad law code.
    c2 = wmrfmu.Slave("WmrController", version, name=f"law{version}")
    set_int = c2.slave.setInteger if version == 2 else c2.slave.setInt32
    assert status_of(set_int, [c2.vr["law"]], [7]) == 3
    assert "`law`" in c2.log.text()
    # Still alive.
    c.step(0.0, H)
    c.free()
    c2.slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_a_step_that_is_not_a_whole_number_of_periods_is_an_error_and_changes_nothing(version):
    c = wmrfmu.Slave("WmrController", version, name=f"step{version}")
    r = wmrfmu.Slave("WmrRobot", version, name=f"stepr{version}")
    c.initialize()
    r.initialize()
    before = r.save()
    for slave, log in [(c.slave, c.log), (r.slave, r.log)]:
        assert status_of(slave.doStep, 0.0, 1.5 * H) == 3
        assert "not a whole number of internal steps" in log.text()
        assert status_of(slave.doStep, 0.0, -H) == 3
        assert status_of(slave.doStep, 0.5, H) == 3  # not the FMU's time
    assert r.save() == before
    # Several periods in one step are fine: 10 ms = 10 control periods.
    r.set_reals(["tau_R", "tau_L"], [5.0, 5.0])
    c.step(0.0, 10 * H)
    r.step(0.0, 10 * H)
    assert r.get_reals(["y"])[0] > 0.0  # it moved over the 10 internal steps
    c.free()
    r.free()


@pytest.mark.parametrize("version", [2, 3])
def test_a_bad_scenario_file_is_an_error_naming_the_field(version, tmp_path):
    bad = tmp_path / "bad.toml"
    text = (wmrfmu.ROOT / "scenarios" / "circle.toml").read_text().replace("rho = 0.5", "rho = 1.5")
    bad.write_text(text)
    c = wmrfmu.Slave("WmrController", version, name=f"scen{version}")
    set_string = c.slave.setString
    assert status_of(set_string, [c.vr["scenario"]], [str(bad)]) == 3
    assert "laws.ch4.rho" in c.log.text()
    assert status_of(set_string, [c.vr["scenario"]], ["relative.toml"]) == 3
    c.slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", ["WmrController", "WmrRobot"])
def test_one_step_of_n_periods_is_n_steps_of_one_with_the_inputs_held(version, model):
    a = wmrfmu.Slave(model, version, name=f"one{model}{version}")
    b = wmrfmu.Slave(model, version, name=f"many{model}{version}")
    a.initialize()
    b.initialize()
    if model == "WmrRobot":
        for s in (a, b):
            s.set_reals(["tau_R", "tau_L"], [3.0, 2.0])
    a.step(0.0, 25 * H)
    t = 0.0
    for _ in range(25):
        b.step(t, H)
        t += H
    assert a.save() == b.save()  # the same state, bit for bit
    a.free()
    b.free()


@pytest.mark.parametrize("version", [2, 3])
def test_terminate_then_step_is_an_error_and_reset_starts_over(version):
    c = wmrfmu.Slave("WmrController", version, name=f"reset{version}")
    c.initialize(params={"C": 1.2})
    first = c.get_reals(["tau_R"])
    c.step(0.0, H)
    c.slave.terminate()
    assert status_of(c.slave.doStep, H, H) == 3
    assert "not allowed in the terminated state" in c.log.text()
    c.slave.reset()
    wmrfmu.enter_init(c.slave, version)
    assert c.get_reals(["C"]) == [1.0]  # back to the built-in circle
    c.set("C", 1.2)
    c.slave.exitInitializationMode()
    assert c.get_reals(["tau_R"]) == first
    c.free()


@pytest.mark.parametrize("version", [2, 3])
def test_a_non_physical_parameter_is_refused_naming_it(version):
    r = wmrfmu.Slave("WmrRobot", version, name=f"phys{version}")
    s = r.slave
    wmrfmu.enter_init(s, version)
    assert status_of(r.set, "mass", -1.0) == 3
    assert "`mass` = -1.0 is outside its declared range [0.001, 100000.0]" in r.log.text(), r.log.text()
    s.exitInitializationMode()  # the old value stands
    r.step(0.0, H)
    r.free()
