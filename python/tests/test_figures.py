"""wmr.compare and wmr.simulate against the CLI's own output, bit for bit."""

import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

import wmr
from conftest import assert_same, read_csv, scenarios

REPO_SCENARIOS = sorted(p.name for p in Path(__file__).resolve().parents[2].glob("scenarios/*.toml"))


def test_every_shipped_scenario_is_covered(repo: Path) -> None:
    assert [p.name for p in scenarios(repo)] == REPO_SCENARIOS
    assert len(REPO_SCENARIOS) >= 7


@pytest.mark.parametrize("name", REPO_SCENARIOS)
def test_compare_equals_the_cli_json_bit_for_bit(repo: Path, cli, tmp_path: Path, name: str) -> None:
    path = repo / "scenarios" / name
    expected = json.loads(cli("compare", "--json", "--scenario", str(path), "--out", str(tmp_path)))
    got = wmr.compare(path)
    assert_same(got, expected)
    assert sorted(got["laws"]) == sorted(wmr.LAWS)
    # One law through simulate: its figures are the compare document's, and its time series
    # the CSV the CLI wrote, column for column, bit for bit.
    law = "ch4"
    result = wmr.simulate(str(path), law)
    assert_same(result.figures, expected["laws"][law])
    assert result.status == expected["laws"][law]["status"]
    stem = f"{expected['scenario']}-{law}"
    csv = read_csv(tmp_path / f"{stem}.csv")
    assert list(result.columns) == list(csv)
    for column, values in csv.items():
        array = result[column]
        assert array.dtype == np.float64 and array.shape == (len(values),), column
        assert array.tobytes() == struct.pack(f"<{len(values)}d", *values), column
    df = result.to_pandas()
    assert list(df.columns) == list(csv) and len(df) == len(csv["t_s"])


def test_the_default_scenario_is_the_circle_and_a_dict_runs_as_its_file(repo: Path) -> None:
    circle = repo / "scenarios" / "circle.toml"
    from_file = wmr.simulate(circle, "baseline")
    assert_same(wmr.simulate(None, "baseline").figures, from_file.figures)
    table = wmr.load_scenario(circle)
    assert "base" not in table and table["name"] == "circle"
    assert_same(wmr.simulate(table, "baseline").figures, from_file.figures)


def test_load_scenario_resolves_base(repo: Path) -> None:
    wet = wmr.load_scenario(repo / "scenarios" / "wet-patch.toml")
    circle = wmr.load_scenario(repo / "scenarios" / "circle.toml")
    assert "base" not in wet
    assert wet["laws"] == circle["laws"]  # inherited from the base, not restated
    assert wet["name"] != circle["name"]


def test_overrides_change_the_run_as_editing_the_file_does(repo: Path) -> None:
    circle = repo / "scenarios" / "circle.toml"
    table = wmr.load_scenario(circle)
    table["duration_s"] = 5.0
    table["metrics"].update(steady_from_s=2.0, steady_to_s=5.0, initial_to_s=1.0)
    edited = wmr.simulate(table, "ch3")
    over = wmr.simulate(
        circle,
        "ch3",
        overrides={
            "duration_s": 5.0,
            "metrics.steady_from_s": 2.0,
            "metrics.steady_to_s": 5.0,
            "metrics.initial_to_s": 1.0,
        },
    )
    assert_same(over.figures, edited.figures)
    assert len(over["t_s"]) == 5000
    assert over.figures != wmr.simulate(circle, "ch3").figures


def test_a_diverged_run_reports_its_reason(repo: Path) -> None:
    result = wmr.simulate(
        None, "ch4", overrides={"slip.right_m_s": 1e200, "duration_s": 1.0,
                                 "metrics.steady_from_s": 0.5, "metrics.steady_to_s": 1.0,
                                 "metrics.initial_to_s": 0.5}
    )
    assert result.status == "diverged"
    assert result.divergence is not None and "reason" in result.divergence
    assert result["t_s"][-1] < 1.0


def test_the_gil_is_released_during_a_simulation() -> None:
    import threading

    done = threading.Event()

    def work() -> None:
        wmr.simulate(None, "ch4")
        done.set()

    thread = threading.Thread(target=work)
    thread.start()
    spins = 0
    while not done.is_set():
        spins += 1
    thread.join()
    # With the GIL held for the ~1 s native run this thread would not run at all.
    assert spins > 10_000, spins
