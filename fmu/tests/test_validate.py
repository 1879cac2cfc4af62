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


def _glibc_versions(so_path):
    """The GLIBC_x.y versions the binary's dynamic symbols require (objdump -T)."""
    import re
    import shutil
    import subprocess

    objdump = shutil.which("objdump")
    assert objdump, "objdump (binutils) is needed to read the binary's symbol versions"
    out = subprocess.run([objdump, "-T", str(so_path)], capture_output=True, text=True, check=True)
    return {tuple(int(p) for p in v.split(".")) for v in re.findall(r"GLIBC_([0-9]+(?:\.[0-9]+)+)", out.stdout)}


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", ["WmrController", "WmrRobot"])
def test_the_binary_loads_on_glibc_2_17(model, version, tmp_path):
    """The shipped binary needs no GLIBC symbol version above 2.17 (RHEL/CentOS 7, Ubuntu
    14.04 and newer)."""
    import zipfile

    folder = "binaries/linux64" if version == 2 else "binaries/x86_64-linux"
    so = tmp_path / f"{model}.so"
    so.write_bytes(zipfile.ZipFile(wmrfmu.fmu_path(model, version)).read(f"{folder}/{model}.so"))
    versions = _glibc_versions(so)
    assert versions, "no GLIBC symbol versions found: not a glibc-linked binary?"
    highest = max(versions)
    print(f"{model} FMI {version}: highest GLIBC symbol version {'.'.join(map(str, highest))}")
    assert highest <= (2, 17), f"needs GLIBC_{'.'.join(map(str, highest))}"
