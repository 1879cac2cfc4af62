"""Shared fixtures: the repository, the CLI to compare with, and bit-for-bit comparisons.

scripts/test-python sets WMR_REPO and WMR_BIN; a test that lacks them fails (it never skips).
"""

import json
import math
import os
import struct
import subprocess
from pathlib import Path
from typing import Any, List

import pytest


def _env(name: str) -> str:
    value = os.environ.get(name)
    if not value:
        raise RuntimeError(f"{name} is not set: run the tests through scripts/test-python")
    return value


@pytest.fixture(scope="session")
def repo() -> Path:
    return Path(_env("WMR_REPO"))


@pytest.fixture(scope="session")
def cli(repo: Path):
    binary = Path(_env("WMR_BIN"))
    if not binary.is_file():
        raise RuntimeError(f"{binary} does not exist: build the CLI first")

    def run(*args: str, cwd: Any = None) -> str:
        done = subprocess.run(
            [str(binary), *args], cwd=cwd or repo, capture_output=True, text=True
        )
        # 3: a law diverged (outputs are written all the same).
        if done.returncode not in (0, 3):
            raise AssertionError(f"wmr {' '.join(args)} failed: {done.stderr}")
        return done.stdout

    return run


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def assert_same(a: Any, b: Any, at: str = "") -> None:
    """Equal values of the same JSON types; floats bit for bit (NaN and -0.0 included)."""
    if isinstance(a, bool) or isinstance(b, bool):
        assert a is b, f"{at}: {a!r} != {b!r}"
    elif isinstance(a, float) or isinstance(b, float):
        assert isinstance(a, float) and isinstance(b, float), f"{at}: {a!r} vs {b!r}"
        assert bits(a) == bits(b), f"{at}: {a!r} != {b!r}"
    elif isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), f"{at}: keys {sorted(a)} != {sorted(b) if isinstance(b, dict) else b}"
        for k in a:
            assert_same(a[k], b[k], f"{at}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{at}: {a!r} != {b!r}"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{at}[{i}]")
    else:
        assert type(a) is type(b) and a == b, f"{at}: {a!r} != {b!r}"


def read_csv(path: Path) -> "dict[str, List[float]]":
    """The simulator's CSV, parsed by Python's own float() (correctly rounded)."""
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    cols: "dict[str, List[float]]" = {n: [] for n in names}
    for line in lines[1:]:
        for n, cell in zip(names, line.split(",")):
            cols[n].append(float(cell) if cell else math.nan)
    return cols


def scenarios(repo: Path) -> List[Path]:
    found = sorted((repo / "scenarios").glob("*.toml"))
    assert found, "no scenarios/*.toml"
    return found
