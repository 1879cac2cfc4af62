"""The FMU binary (the crate fmu/, a cdylib of the core) exports exactly the functions the FMI
2.0 and 3.0 headers declare, as nm reads its dynamic symbols: the #[no_mangle] functions live in
the core's src/fmi/, and a cdylib exports those of the crates it links; a core linked without
them, or a symbol of its own leaking out, fails here."""

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import pytest

import wmrfmu


def _header_functions():
    """Every function the headers declare: each has a `<name>TYPE` in the function types."""
    c_code = Path(fmpy.__file__).parent / "c-code"
    names = set()
    for header in ["fmi2FunctionTypes.h", "fmi3FunctionTypes.h"]:
        text = (c_code / header).read_text()
        names |= {m[: -len("TYPE")] for m in re.findall(r"\bfmi[23]\w+TYPE\b", text)}
    return names


def _defined_dynamic_symbols(so_path):
    nm = shutil.which("nm")
    assert nm, "nm (binutils) is needed to read the binary's dynamic symbols"
    out = subprocess.run([nm, "-D", "--defined-only", str(so_path)], capture_output=True, text=True,
                         check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def test_the_headers_declare_the_functions_of_both_versions():
    names = _header_functions()
    fmi2 = {n for n in names if n.startswith("fmi2")}
    # FMI 2.0: 44 functions (co-simulation and model exchange); 3.0 has more than 2.0.
    assert len(fmi2) == 44, sorted(fmi2)
    assert len(names - fmi2) > len(fmi2)
    assert {"fmi2DoStep", "fmi3DoStep", "fmi3InstantiateModelExchange"} <= names


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", ["WmrController", "WmrRobot"])
def test_the_shipped_binary_exports_every_header_function_and_nothing_else(model, version, tmp_path):
    folder = "binaries/linux64" if version == 2 else "binaries/x86_64-linux"
    so = tmp_path / f"{model}.so"
    so.write_bytes(zipfile.ZipFile(wmrfmu.fmu_path(model, version)).read(f"{folder}/{model}.so"))
    exported = _defined_dynamic_symbols(so)
    expected = _header_functions()
    assert exported == expected, (f"missing {sorted(expected - exported)}, "
                                  f"extra {sorted(exported - expected)}")


def test_the_host_build_next_to_wmr_exports_the_same():
    """`cargo build --release -p wmr-fmu`'s library, the one `wmr fmu` packages by default."""
    host = Path(os.environ["WMR_BIN"]).parent / "libwmr_fmu.so"
    assert host.is_file(), f"{host}: build it first (cargo build --release -p wmr-fmu)"
    assert _defined_dynamic_symbols(host) == _header_functions()
