"""The stubs (py.typed, _wmr.pyi) as a user's type checker sees them: mypy --strict accepts
typed use of the API and rejects a wrong call."""

import subprocess
import sys
from pathlib import Path

import pytest

GOOD = '''
import numpy as np
import pandas as pd
import wmr
import wmr.campaign

result: wmr.SimulationResult = wmr.simulate(None, "ch4", overrides={"duration_s": 1.0})
status: str = result.status
x: np.ndarray = result["x_m"]
frame = result.to_pandas()
doc = wmr.compare("scenarios/circle.toml", ["ch3", "ch4"])
table = wmr.load_scenario("scenarios/circle.toml")
controller = wmr.Controller(table, "ch4")
plant = wmr.Plant(table)
m = plant.measurement()
tau: tuple[float, float] = controller.step(m["t_s"], m)
m = plant.step(tau)
state: bytes = controller.state()
controller.set_state(state)
controller.resume()
try:
    wmr.simulate(law="ch9")
except wmr.ScenarioError as e:
    field: str | None = e.field
df: pd.DataFrame = wmr.campaign.run("campaigns/robustness.toml", samples=1)
summary = wmr.campaign.summary(df)
'''

BAD = '''
import wmr
controller = wmr.Controller(None, "ch4")
torque: str = controller.step(0.0, [0.0] * 8)
wmr.simulate(law=3)
'''


@pytest.fixture(scope="module")
def mypy_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One incremental cache for the module's --strict runs: the second reuses what the first
    learned of pandas and wmr (20 s each from scratch)."""
    return tmp_path_factory.mktemp("mypy-cache")


def mypy(tmp_path: Path, cache: Path, name: str, text: str) -> subprocess.CompletedProcess:
    path = tmp_path / name
    path.write_text(text)
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(cache), str(path)],
        capture_output=True, text=True, cwd=tmp_path,
    )


def test_mypy_accepts_typed_use(tmp_path: Path, mypy_cache: Path) -> None:
    done = mypy(tmp_path, mypy_cache, "good.py", GOOD)
    assert done.returncode == 0, done.stdout + done.stderr


def test_mypy_rejects_a_wrong_call(tmp_path: Path, mypy_cache: Path) -> None:
    done = mypy(tmp_path, mypy_cache, "bad.py", BAD)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "bad.py:4" in done.stdout and "bad.py:5" in done.stdout, done.stdout


def test_mypy_checks_the_package_itself(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", str(tmp_path / ".mypy"),
         "-p", "wmr"],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert done.returncode == 0, done.stdout + done.stderr
