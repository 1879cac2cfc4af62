"""The estimator's CSV against the filterpy re-implementation (estimator_filterpy.py).

Run by scripts/test-estimation in its venv (tests/independent/requirements.txt), with WMR_BIN
the release binary. Each case simulates a short realistic-sensing run and re-filters its
recorded sensor frames and torques; the mutants show that the comparison tells a filter that
handles late poses or the torque input otherwise from the one under test.
"""
import os
import subprocess
from pathlib import Path

import pytest

import estimator_filterpy as ref

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "scenarios" / "realistic-sensing.toml"

# 5 s of the reference: the slip's rise, the start from the first pose, 100 Hz poses 10 ms late.
SHORT = f"""
base = "{REFERENCE}"
name = "NAME"
duration_s = 5.0
[metrics]
steady_from_s = 2.0
steady_to_s = 5.0
initial_to_s = 1.0
"""

# The circle with every sensor off the control grid's beat: encoders at 500 Hz with the
# M-method, a 300 Hz gyro (1000/300 does not divide: jittered stamps), 30 Hz poses 35 ms late
# with 30 % dropouts (several poses in flight, re-filtering over up to 36 instants). Based on
# the circle, which has no [sensors] to merge with: a base's `speed = { method = "pll", … }`
# would be merged key by key with a `window` one and refused.
STRESSED = f"""
base = "{ROOT / 'scenarios' / 'circle.toml'}"
name = "NAME"
duration_s = 5.0
[metrics]
steady_from_s = 2.0
steady_to_s = 5.0
initial_to_s = 1.0
[sensors]
seed = 11
[sensors.encoders]
counts_per_rev = 2048
rate_hz = 500.0
speed = {{ method = "window", window_s = 0.004 }}
[sensors.gyro]
rate_hz = 300.0
noise_density_rad_s_sqrt_hz = 0.01
bias_rad_s = -0.02
bias_walk_rad_s2_sqrt_hz = 3.0e-4
[sensors.pose]
rate_hz = 30.0
latency_s = 0.035
noise_xy_m = 0.003
noise_theta_rad = 0.002
dropout_probability = 0.3
"""


def wmr_bin():
    path = os.environ.get("WMR_BIN")
    if not path or not Path(path).is_file():
        raise RuntimeError("WMR_BIN must name the wmr binary (scripts/test-estimation sets it)")
    return path


def simulate(tmp_path, name, text):
    scenario = tmp_path / f"{name}.toml"
    scenario.write_text(text.replace("NAME", name))
    out = tmp_path / "out"
    done = subprocess.run([wmr_bin(), "simulate", "--scenario", str(scenario), "--law", "ch4",
                           "--out", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return scenario, out / f"{name}-ch4.csv"


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    return simulate(tmp_path_factory.mktemp("short"), "rs-short", SHORT)


def check(report):
    print(f"\n{report['rows_compared']} rows; column: max |Δ|, max |Δ|/|CSV|, held to")
    for k, c in report["columns"].items():
        print(f"  {k:22} {c['max_abs_diff']:.2e} {c['max_rel_diff']:.2e} "
              f"{c['held']} {c['tolerance']:.0e}")
    assert report["rows_compared"] > 4000, report["rows_compared"]
    assert not report["failed"], report["failed"]


def test_the_reference_run_agrees_with_filterpy(short_run):
    check(ref.compare(*short_run))


def test_a_stressed_run_agrees_with_filterpy(tmp_path):
    scenario, csv = simulate(tmp_path, "rs-stressed", STRESSED)
    text = csv.read_text()
    # The run does exercise what it is meant to: dropped, late and jittered readings.
    rows = text.splitlines()[1:]
    assert sum(1 for r in rows if r.split(",")[-4] != "") < 0.8 * 5.0 * 30.0
    check(ref.compare(scenario, csv))


@pytest.mark.parametrize("mutant", ["pose-at-arrival", "no-torque-input"])
def test_a_filter_that_differs_is_told_apart(short_run, mutant):
    report = ref.compare(*short_run, mutant=mutant, fail_fast=True)
    assert report["failed"], f"{mutant}: the comparison did not notice"
