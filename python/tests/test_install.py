"""The wheel is what is tested: installed in a venv, imported from outside the source tree."""

import os
import sys
from pathlib import Path

import wmr
import wmr._wmr


def test_wmr_is_the_installed_wheel(repo: Path) -> None:
    where = Path(wmr.__file__).resolve()
    assert "site-packages" in where.parts, where
    assert repo.resolve() not in where.parents or "site-packages" in where.parts
    assert not str(where).startswith(str((repo / "python").resolve()))
    native = Path(wmr._wmr.__file__)
    assert native.name.endswith(".abi3.so"), native.name
    assert (where.parent / "py.typed").is_file()
    assert (where.parent / "_wmr.pyi").is_file()
    assert Path(sys.prefix).resolve() in where.parents
    assert os.getcwd() != str(repo)


def test_the_public_names_have_docstrings() -> None:
    for name in wmr.__all__:
        obj = getattr(wmr, name)
        if callable(obj):
            assert obj.__doc__, name
    for name in ("step", "resume", "state", "set_state"):
        assert getattr(wmr.Controller, name).__doc__, name
    assert wmr.Plant.step.__doc__
    assert wmr.campaign.run.__doc__ and wmr.campaign.summary.__doc__


def test_the_extension_exports_its_init_alone() -> None:
    """The extension links the core with `fmi-models` (python/Cargo.toml): the FMU's models
    without their `#[no_mangle]` FMI functions, which a cdylib linking them would export (119
    symbols before the workspace split). nm reads its dynamic symbols."""
    import shutil
    import subprocess

    nm = shutil.which("nm")
    assert nm, "nm (binutils) is needed to read the extension's dynamic symbols"
    out = subprocess.run([nm, "-D", "--defined-only", wmr._wmr.__file__], capture_output=True,
                         text=True, check=True).stdout
    assert [line.split()[-1] for line in out.splitlines() if line.strip()] == ["PyInit__wmr"], out
