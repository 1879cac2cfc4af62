"""Self-contained FMUs: the shipped scenarios in resources/, a relative `scenario` name
resolved against the resource location the importer passes, a scenario baked in with
`wmr fmu --scenario F`, and `law` as an Enumeration."""

import csv
import subprocess
import zipfile

import pytest

import wmrfmu
from wmrfmu import status_of

SHIPPED = ["circle.toml", "wet-patch.toml", "payload.toml", "saturated.toml"]


def native(tmp_path, scenario, rows=3000):
    subprocess.run([str(wmrfmu.WMR), "simulate", "--scenario", str(scenario), "--out", str(tmp_path)],
                   cwd=wmrfmu.ROOT, check=True, stdout=subprocess.DEVNULL)
    (csv_path,) = tmp_path.glob("*.csv")
    with open(csv_path) as f:
        reader = csv.reader(f)
        header = next(reader)
        return header, [[float(v) for v in row] for _, row in zip(range(rows), reader)]


def assert_reproduces(pair, header, ref):
    tau, x = header.index("tau_r_nm"), header.index("x_m")
    assert [r[9] for r in pair.rows] == [row[tau] for row in ref]
    assert [r[6] for r in pair.rows] == [row[x] for row in ref]


@pytest.mark.parametrize("version", [2, 3])
def test_every_fmu_ships_the_scenarios_in_resources(version):
    for model in ["WmrController", "WmrRobot"]:
        z = zipfile.ZipFile(wmrfmu.fmu_path(model, version))
        for name in SHIPPED:
            assert z.read(f"resources/{name}") == (wmrfmu.ROOT / "scenarios" / name).read_bytes()


@pytest.mark.parametrize("version", [2, 3])
def test_a_relative_scenario_name_is_looked_up_in_the_resources(version, tmp_path):
    header, ref = native(tmp_path, wmrfmu.ROOT / "scenarios" / "wet-patch.toml")
    pair = wmrfmu.Pair(version, name=f"rel{version}", ctrl_params={"scenario": "wet-patch.toml"},
                       robot_params={"scenario": "wet-patch.toml"})
    pair.run_until(3.0)
    pair.free()
    assert_reproduces(pair, header, ref)
    c = wmrfmu.Slave("WmrController", version, name=f"missing{version}")
    assert status_of(c.set, "scenario", "no-such.toml") == 3
    assert "no-such.toml" in c.log.text() and "resources" in c.log.text(), c.log.text()
    c.slave.freeInstance()


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    out = tmp_path_factory.mktemp("baked")
    lib = zipfile.ZipFile(wmrfmu.fmu_path("WmrRobot", 2)).read("binaries/linux64/WmrRobot.so")
    (out / "lib.so").write_bytes(lib)
    subprocess.run([str(wmrfmu.WMR), "fmu", "--library", str(out / "lib.so"), "--out", str(out),
                    "--scenario", str(wmrfmu.ROOT / "scenarios" / "saturated.toml")],
                   check=True, stdout=subprocess.DEVNULL)
    return out


@pytest.mark.parametrize("version", [2, 3])
def test_a_baked_scenario_is_the_fmus_default(version, baked, tmp_path):
    header, ref = native(tmp_path, wmrfmu.ROOT / "scenarios" / "saturated.toml")
    md, _ = wmrfmu.unpacked("WmrController", version, baked)
    starts = {v.name: v.start for v in md.modelVariables}
    assert starts["scenario"] == "default.toml"
    assert float(starts["torque_limit"]) == 20.0  # the saturated scenario's, not the circle's 0
    names = zipfile.ZipFile(baked / f"WmrRobot-fmi{version}.fmu").namelist()
    assert "resources/default.toml" in names
    pair = wmrfmu.Pair(version, name=f"baked{version}", fmu_dir=baked)  # no parameter set
    pair.run_until(3.0)
    assert_reproduces(pair, header, ref)
    pair.ctrl.slave.reset()  # back to the baked default, not the circle
    wmrfmu.enter_init(pair.ctrl.slave, version)
    assert pair.ctrl.get_reals(["torque_limit"]) == [20.0]
    pair.ctrl.slave.exitInitializationMode()
    pair.free()


@pytest.mark.parametrize("version", [2, 3])
def test_law_is_an_enumeration(version):
    md, _ = wmrfmu.unpacked("WmrController", version)
    law = next(v for v in md.modelVariables if v.name == "law")
    assert law.type == "Enumeration" and law.declaredType.name == "Law"
    items = [(i.name, int(i.value)) for i in law.declaredType.items]
    assert items == [("scenario_default", -1), ("baseline", 0), ("ch2", 1), ("ch3", 2),
                     ("ch3-bl", 3), ("ch4", 4)]
    c = wmrfmu.Slave("WmrController", version, name=f"enum{version}")
    wmrfmu.enter_init(c.slave, version)
    c.set("law", 2)
    get = c.slave.getInteger if version == 2 else c.slave.getInt64
    assert get([c.vr["law"]]) == [2]
    if version == 3:
        assert status_of(c.slave.setInt32, [c.vr["law"]], [1]) == 3  # not an Int32
        assert status_of(c.slave.setInt64, [c.vr["law"]], [1 << 40]) == 3
        assert get([c.vr["law"]]) == [2]
    c.slave.exitInitializationMode()
    c.free()
