"""fmpy's validation finds no problem in any of the four FMUs."""

import pytest
from fmpy.validation import validate_fmu

import wmrfmu


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", ["WmrController", "WmrRobot"])
def test_fmpy_validate_finds_no_problem(model, version):
    problems = validate_fmu(str(wmrfmu.fmu_path(model, version)))
    assert problems == [], problems


@pytest.mark.parametrize("version", [2, 3])
def test_zip_layout(version):
    import zipfile

    folder = "binaries/linux64" if version == 2 else "binaries/x86_64-linux"
    for model in ["WmrController", "WmrRobot"]:
        names = zipfile.ZipFile(wmrfmu.fmu_path(model, version)).namelist()
        assert sorted(names) == sorted(["modelDescription.xml", f"{folder}/{model}.so",
                                        "documentation/index.html"])


@pytest.mark.parametrize("version", [2, 3])
def test_units_and_display_units_are_declared(version):
    md, _ = wmrfmu.unpacked("WmrController", version)
    units = {u.name: u for u in md.unitDefinitions}
    assert {"rad", "rad/s", "m", "N.m", "s"} <= set(units)
    assert [d.name for d in units["rad"].displayUnits] == ["deg"]
    theta = next(v for v in md.modelVariables if v.name == "theta")
    assert theta.unit == "rad" and theta.displayUnit == "deg"
