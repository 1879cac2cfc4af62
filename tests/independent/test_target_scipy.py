"""The file target's spline against scipy's CubicSpline, an implementation we did not write.

Run by scripts/test-estimation in its venv (tests/independent/requirements.txt pins scipy), with
WMR_BIN the release binary. `wmr target --knots` gives the knots (a sample file's samples; a
waypoint file's waypoints at the times its speed profile gave them), `wmr target --step-s`
the spline between them; scipy rebuilds the spline from the knots with the same end condition
(natural for samples, clamped at rest for waypoints) and must agree to 1e-12 in position,
velocity and acceleration. The mutant (the other end condition) shows the comparison tells
them apart.
"""
import csv
import io
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

ROOT = Path(__file__).resolve().parents[2]
COLUMNS = ["t_s", "x_m", "y_m", "vx_m_s", "vy_m_s", "ax_m_s2", "ay_m_s2"]


def wmr_target(scenario, *args):
    out = subprocess.run([os.environ["WMR_BIN"], "target", "--scenario", str(scenario), *args],
                         check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    assert list(rows[0].keys()) == COLUMNS
    return {c: np.array([float(r[c]) for r in rows]) for c in COLUMNS}


def samples_scenario(tmp_path):
    """A planner's samples at irregular times: 0.4 m/s along x with a lateral swing."""
    t, lines = 0.0, ["t_s,x_m,y_m"]
    for i in range(60):
        lines.append(f"{t!r},{0.4 * t!r},{0.3 * math.sin(0.5 * t)!r}")
        t += 0.2 + 0.1 * (i % 3)
    (tmp_path / "plan.csv").write_text("\n".join(lines) + "\n")
    scenario = tmp_path / "plan.toml"
    scenario.write_text(f"""base = "{ROOT / 'scenarios' / 'circle.toml'}"
name = "plan"
[target]
shape = "file"
path = "plan.csv"
[target.limits]
max_speed_m_s = 1.0
max_acceleration_m_s2 = 1.0
max_curvature_per_m = 1.5
""")
    return scenario


def compare(knots, grid, bc_type):
    """The largest difference, relative to 1 + |value|, between the CLI's spline and scipy's."""
    t = grid["t_s"]
    inside = (t >= knots["t_s"][0]) & (t <= knots["t_s"][-1])
    worst = 0.0
    for axis in ("x", "y"):
        ref = CubicSpline(knots["t_s"], knots[f"{axis}_m"], bc_type=bc_type)
        for order, column in [(0, f"{axis}_m"), (1, f"v{axis}_m_s"), (2, f"a{axis}_m_s2")]:
            want = ref(t[inside], order)
            got = grid[column][inside]
            worst = max(worst, float(np.max(np.abs(got - want) / (1.0 + np.abs(want)))))
    return worst, int(inside.sum())


@pytest.mark.parametrize("case", ["samples", "waypoints"])
def test_the_spline_is_scipys(tmp_path, case):
    if case == "samples":
        scenario, bc, other = samples_scenario(tmp_path), "natural", "clamped"
    else:
        scenario, bc, other = ROOT / "scenarios" / "waypoints.toml", "clamped", "natural"
    knots = wmr_target(scenario, "--knots")
    grid = wmr_target(scenario, "--step-s", "0.0137")
    worst, n = compare(knots, grid, bc)
    assert n > 1000
    assert worst < 1e-12, f"{case}: {worst:.3e} off scipy's {bc} spline"
    assert np.all(np.diff(knots["t_s"]) > 0)
    if case == "samples":
        # At the knots the spline gives the samples back exactly.
        lines = (tmp_path / "plan.csv").read_text().split()[1:]
        written = np.array([[float(v) for v in line.split(",")] for line in lines])
        assert np.array_equal(knots["x_m"], written[:, 1])
        assert np.array_equal(knots["y_m"], written[:, 2])
    # The other end condition is told apart.
    assert compare(knots, grid, other)[0] > 1e-4


def test_the_wheel_demand_is_scipys_integration_of_the_heading(tmp_path):
    """`wmr target --wheels`: exact tracking's wheel speeds and accelerations, re-computed from
    scipy's spline with the heading θ̇ = u₂/C integrated by scipy's adaptive Runge–Kutta
    (solve_ivp, tight tolerances) instead of the CLI's fixed midpoint step, from the same start
    (along the target's first motion on the grid). Geometry as the circle's: r = 0.1 m,
    b = 0.2 m, C = 1 m."""
    from scipy.integrate import solve_ivp

    r, b, c = 0.1, 0.2, 1.0
    scenario = ROOT / "scenarios" / "waypoints.toml"
    knots = wmr_target(scenario, "--knots")
    step = 0.002
    out = subprocess.run([os.environ["WMR_BIN"], "target", "--scenario", str(scenario),
                          "--wheels", "--step-s", str(step)],
                         check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    grid = {k: np.array([float(row[k]) for row in rows]) for k in rows[0]}
    sx = CubicSpline(knots["t_s"], knots["x_m"], bc_type="clamped")
    sy = CubicSpline(knots["t_s"], knots["y_m"], bc_type="clamped")
    t_end = knots["t_s"][-1]

    def vel(t, order=1):
        if t < knots["t_s"][0] or t > t_end:
            return np.zeros(2)
        return np.array([sx(t, order), sy(t, order)])

    def body(theta, w):
        s, co = math.sin(theta), math.cos(theta)
        return np.array([co * w[0] + s * w[1], -s * w[0] + co * w[1]])

    t = grid["t_s"]
    inside = t < t_end - 1.0  # the held end: nothing moves
    first = next(i for i, ti in enumerate(t) if np.linalg.norm(vel(ti)) > 1e-9)
    theta0 = math.atan2(*vel(t[first])[::-1])
    sol = solve_ivp(lambda tt, th: [body(th[0], vel(tt))[1] / c], (t[first], t_end),
                    [theta0], rtol=1e-11, atol=1e-12, dense_output=True, max_step=0.05)
    worst_speed = worst_accel = 0.0
    for i in range(first, len(t)):
        if not inside[i]:
            continue
        theta = float(sol.sol(t[i])[0])
        u, a = body(theta, vel(t[i])), body(theta, vel(t[i], 2))
        v, w = u[0], u[1] / c
        v_dot, w_dot = a[0] + c * w * w, (a[1] - w * v) / c
        want_speed = np.array([v + b * w, v - b * w]) / r
        want_accel = np.array([v_dot + b * w_dot, v_dot - b * w_dot]) / r
        got_speed = np.array([grid["wheel_r_rad_s"][i], grid["wheel_l_rad_s"][i]])
        got_accel = np.array([grid["wheel_r_rad_s2"][i], grid["wheel_l_rad_s2"][i]])
        worst_speed = max(worst_speed, float(np.max(np.abs(got_speed - want_speed))))
        worst_accel = max(worst_accel, float(np.max(np.abs(got_accel - want_accel))))
    # The midpoint step's heading error at 2 ms is O(1e-7) rad; the wheels are within 1e-5.
    assert worst_speed < 1e-5 and worst_accel < 1e-5, (worst_speed, worst_accel)
    # And the demand is not trivially zero: the outer wheel turns faster than cruise 0.6/r.
    assert np.max(np.abs(grid["wheel_r_rad_s"])) > 6.0
