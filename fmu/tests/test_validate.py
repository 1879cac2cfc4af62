"""fmpy's validation finds no problem in any of the four FMUs."""

from pathlib import Path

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
    icons = ["model.png"] if version == 2 else ["terminalsAndIcons/icon.png",
                                                "terminalsAndIcons/terminalsAndIcons.xml"]
    for model in ["WmrController", "WmrRobot"]:
        names = zipfile.ZipFile(wmrfmu.fmu_path(model, version)).namelist()
        expected = ["modelDescription.xml", f"{folder}/{model}.so", "documentation/index.html",
                    "documentation/licenses/LICENSE.txt", *icons]
        assert sorted(n for n in names if not n.startswith("resources/")) == sorted(expected)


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


def test_wmr_fmu_says_which_glibc_its_binary_needs(tmp_path):
    """`wmr fmu` names the glibc its library needs, as objdump reads it: 2.17 or older for the
    zigbuild binary the FMUs ship, newer for the host's own build (the README's quick command)."""
    import os
    import re
    import subprocess
    import zipfile

    shipped = tmp_path / "shipped.so"
    shipped.write_bytes(zipfile.ZipFile(wmrfmu.fmu_path("WmrRobot", 2)).read("binaries/linux64/WmrRobot.so"))
    host = Path(os.environ["WMR_BIN"]).parent / "libwmr_fmu.so"
    assert host.is_file(), f"{host}: build the library first"
    said = {}
    for name, lib in [("shipped", shipped), ("host", host)]:
        out = subprocess.run([os.environ["WMR_BIN"], "fmu", "--library", str(lib),
                              "--out", str(tmp_path / name)], capture_output=True, text=True, check=True).stdout
        major, minor = re.search(r"loads on glibc (\d+)\.(\d+) and newer", out).groups()
        said[name] = (int(major), int(minor))
        assert said[name] == max(v[:2] for v in _glibc_versions(lib)), (name, out)
        assert ("for glibc 2.17" in out) == (said[name] > (2, 17)), out
    assert said["shipped"] <= (2, 17) < said["host"]


@pytest.mark.parametrize("version", [2, 3])
def test_metadata_and_a_reproducible_generation_date(version, tmp_path):
    """Author, copyright, license and generationDateAndTime from SOURCE_DATE_EPOCH: two
    packagings with the same epoch give the same bytes; the date is that epoch in UTC."""
    import datetime
    import subprocess
    import zipfile

    lib = zipfile.ZipFile(wmrfmu.fmu_path("WmrRobot", 2)).read("binaries/linux64/WmrRobot.so")
    (tmp_path / "lib.so").write_bytes(lib)
    outs = []
    for run in ["a", "b"]:
        subprocess.run([str(wmrfmu.WMR), "fmu", "--library", str(tmp_path / "lib.so"),
                        "--out", str(tmp_path / run)], check=True, stdout=subprocess.DEVNULL,
                       env={"SOURCE_DATE_EPOCH": "1797351243", "PATH": "/usr/bin:/bin"})
        outs.append((tmp_path / run / f"WmrRobot-fmi{version}.fmu").read_bytes())
    assert outs[0] == outs[1]
    from fmpy import read_model_description
    md = read_model_description(str(tmp_path / "a" / f"WmrRobot-fmi{version}.fmu"))
    expected = datetime.datetime.fromtimestamp(1797351243, datetime.timezone.utc)
    assert md.generationDateAndTime == expected.strftime("%Y-%m-%dT%H:%M:%SZ")
    assert md.license == "MIT OR Apache-2.0" and md.author and "Copyright" in md.copyright


@pytest.mark.parametrize("version", [2, 3])
def test_the_icon_is_a_valid_png(version):
    import struct
    import zipfile
    import zlib

    name = "model.png" if version == 2 else "terminalsAndIcons/icon.png"
    data = zipfile.ZipFile(wmrfmu.fmu_path("WmrController", version)).read(name)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks = 8, {}
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + body) == crc, kind
        chunks[kind] = body
        pos += 12 + n
    w, h, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert (w, h, depth, colour) == (128, 128, 8, 6)
    raw = zlib.decompress(chunks[b"IDAT"])
    assert len(raw) == h * (1 + 4 * w)


@pytest.mark.parametrize("model", ["WmrController", "WmrRobot"])
def test_terminals_and_icons_validate_against_the_fmi3_schema(model):
    import os
    import zipfile

    import fmpy
    from lxml import etree

    xsd = os.path.join(os.path.dirname(fmpy.__file__), "schema", "fmi3", "fmi3TerminalsAndIcons.xsd")
    schema = etree.XMLSchema(etree.parse(xsd))
    xml = zipfile.ZipFile(wmrfmu.fmu_path(model, 3)).read("terminalsAndIcons/terminalsAndIcons.xml")
    doc = etree.fromstring(xml)
    assert schema.validate(doc), schema.error_log
    md, _ = wmrfmu.unpacked(model, 3)
    names = {v.name for v in md.modelVariables}
    terminals = {t.get("name"): [m.get("variableName") for m in t] for t in doc.iter("Terminal")}
    assert {"wheels", "pose"} <= set(terminals)
    assert all(m in names for members in terminals.values() for m in members)
    if model == "WmrController":
        assert terminals["errors"] == ["e1", "e2", "s1", "s2"]


def test_fmi3_declares_its_fixed_internal_step():
    for model, step in [("WmrController", 0.001), ("WmrRobot", 0.001)]:
        md, _ = wmrfmu.unpacked(model, 3)
        assert float(md.coSimulation.fixedInternalStepSize) == step
        assert md.coSimulation.canHandleVariableCommunicationStepSize
        assert not md.coSimulation.hasEventMode
