"""The state estimator re-implemented on filterpy (R. Labbe, PyPI `filterpy` 2.0.0), an
implementation of the Kalman filter we did not write, driven by what a `wmr simulate` CSV
records: the sensor frames delivered at each control instant and the torque commanded at
the instant before. Its estimate is compared with the CSV's, row by row.

The model is the one `src/estimation` documents (restated here, not copied):

- Wheel filter, per wheel, a linear Kalman filter (`filterpy.kalman.KalmanFilter`) on
  [φ, φ̇, a] with the nominal acceleration u = (M̂⁻¹ τ)_wheel as known input:
  F = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]], B = [dt²/2, dt, 0]ᵀ, and the process noise of
  white jerk of density q_a (Bar-Shalom, Li & Kirubarajan 2001, §6.2.3):
  Q = q_a² [[dt⁵/20, dt⁴/8, dt³/6], [dt⁴/8, dt³/3, dt²/2], [dt³/6, dt²/2, dt]].
  z = (count + ½)·q with q = 2π/N, R = q²/12. Started at the first encoder reading:
  x = [z, drive's speed, 0], P = diag(q²/12, (1 rad/s)², (10 rad/s²)²).
- Pose filter, an EKF (`filterpy.kalman.ExtendedKalmanFilter`) on
  x = [x_M, y_M, θ, γ̇_R, γ̇_L, η̇, b_g], predicted over dt from the wheels' odometry
  u = Δφ̂/dt (the wheel filter's angle increments) at the mid-period heading
  θ_m = θ + ω dt/2 with Ω = r(u_R + u_L)/2 + (γ̇_R + γ̇_L)/2, ω = (r(u_R − u_L) + γ̇_R − γ̇_L)/(2b):
  x⁺ = x + dt(Ω cos θ_m − η̇ sin θ_m), y⁺ = y + dt(Ω sin θ_m + η̇ cos θ_m), θ⁺ = θ + ω dt.
  Q: the odometry's variance (the mean of the wheel filter's speed variance at both ends of
  the period) through r·∂(x, y, θ)⁺/∂γ̇ (a wheel-speed error enters as r times a slip error
  does), plus random walks of the slip velocities and of the bias.
  Gyro: z = ω(φ̂̇, x) + b_g with R = σ_g²·rate + (r/2b)²(var φ̂̇_R + var φ̂̇_L) + 1e-14.
  Pose: z = (x, y, θ) with the θ residual wrapped to (−π, π], R = diag(σ_xy², σ_xy², σ_θ²) + 1e-14.
  Started at the first pose, at its stamp: x = (pose, 0, 0, 0, 0),
  P = diag(σ_xy², σ_xy², σ_θ², s², s², s², b₀² + 1e-8) (+1e-14 on the pose's three), s the slip
  prior.
- Late poses (the state-history method of ROS robot_localization, Moore & Stouch 2014): every
  instant's inputs and posterior are kept for `history_s`; a pose is applied at the newest
  instant at or before its stamp and the instants since are filtered again from their inputs.

filterpy's update is the Joseph form P = (I − KH)P(I − KH)ᵀ + KRKᵀ, its prediction
P = FPFᵀ + Q with F the full Jacobian: arithmetic in another order than the Rust's
(P − K PHᵀ, a sparse F P Fᵀ). The two agree to rounding, amplified by nothing: both filters
are stable, so a difference of a few ulp at one instant is forgotten, not accumulated.

usage: estimator_filterpy.py SCENARIO CSV
Prints one JSON object: per compared column, the largest absolute and relative difference
and the tolerance it is held to; exits 1 if one is exceeded.
"""
import csv
import json
import math
import sys
import tomllib
from collections import deque
from pathlib import Path

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter, KalmanFilter

# What no scenario key sets (constants of the estimator's model).
SPEED_PRIOR_RAD_S = 1.0
ACCELERATION_PRIOR_RAD_S2 = 10.0
EXACT_VAR = 1e-14  # floor on every declared sensor's variance
BIAS_PRIOR_FLOOR_VAR = 1e-8
ESTIMATOR_DEFAULTS = {
    "slip_walk_m_s2_sqrt_hz": 1e-4,
    "slip_prior_m_s": 0.5,
    "wheel_acceleration_walk_rad_s3_sqrt_hz": 0.3,
    "history_s": 0.1,
}
STAMP_SLACK_S = 1e-9


# ---------------------------------------------------------------- the scenario, base chain
def merge(base, over):
    """A scenario overrides its base table by table (a table naming another `shape` or
    `method` replaces the base's whole); any other value replaces the base's."""
    for key, value in over.items():
        b = base.get(key)
        if (isinstance(b, dict) and isinstance(value, dict)
                and all(k not in value or b.get(k) == value[k] for k in ("shape", "method"))):
            merge(b, value)
        else:
            base[key] = value
    return base


def load_scenario(path):
    path = Path(path)
    table = tomllib.loads(path.read_text())
    base = table.pop("base", None)
    if base is None:
        return table
    return merge(load_scenario(path.parent / base), table)


# ---------------------------------------------------------------- angles
def wrap(a):
    """a wrapped to (−π, π]."""
    w = math.remainder(a, 2.0 * math.pi)
    return w + 2.0 * math.pi if w <= -math.pi else w


# ---------------------------------------------------------------- the wheel filter
class Wheel:
    def __init__(self, q_rad, walk_rad_s3_sqrt_hz):
        self.q = q_rad
        self.r_var = q_rad * q_rad / 12.0
        self.walk_var = walk_rad_s3_sqrt_hz ** 2
        self.kf = None

    def start(self, angle_rad, speed_rad_s):
        kf = KalmanFilter(dim_x=3, dim_z=1, dim_u=1)
        kf.x = np.array([[angle_rad + 0.5 * self.q], [speed_rad_s], [0.0]])
        kf.P = np.diag([self.r_var, SPEED_PRIOR_RAD_S ** 2, ACCELERATION_PRIOR_RAD_S2 ** 2])
        kf.H = np.array([[1.0, 0.0, 0.0]])
        kf.R = np.array([[self.r_var]])
        self.kf = kf

    def predict(self, u_rad_s2, dt):
        F = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        Q = self.walk_var * np.array([
            [dt ** 5 / 20.0, dt ** 4 / 8.0, dt ** 3 / 6.0],
            [dt ** 4 / 8.0, dt ** 3 / 3.0, dt ** 2 / 2.0],
            [dt ** 3 / 6.0, dt ** 2 / 2.0, dt],
        ])
        B = np.array([[dt * dt / 2.0], [dt], [0.0]])
        self.kf.predict(u=np.array([[u_rad_s2]]), B=B, F=F, Q=Q)

    def update(self, angle_rad):
        self.kf.update(np.array([[angle_rad + 0.5 * self.q]]))

    def angle(self):
        return float(self.kf.x[0, 0])

    def speed(self):
        return float(self.kf.x[1, 0])

    def speed_var(self):
        return float(self.kf.P[1, 1])


# ---------------------------------------------------------------- the pose filter
class PoseModel:
    def __init__(self, r, b, slip_walk_var, bias_walk_var):
        self.r, self.b = r, b
        self.slip_walk_var, self.bias_walk_var = slip_walk_var, bias_walk_var
        self.slip_walk_scale = 1.0  # what the pose innovations call for (SlipAdaptation)

    def yaw_rate(self, x, v):
        return (self.r * (v[0] - v[1]) + x[3] - x[4]) / (2.0 * self.b)

    def predict(self, ekf, u, u_var, dt):
        r, b = self.r, self.b
        x = ekf.x[:, 0].copy()
        fwd = r * (u[0] + u[1]) / 2.0 + (x[3] + x[4]) / 2.0
        omega = self.yaw_rate(x, u)
        eta = x[5]
        th_m = x[2] + omega * dt / 2.0
        c, s = math.cos(th_m), math.sin(th_m)
        vx, vy = fwd * c - eta * s, fwd * s + eta * c
        dth_m = dt / (4.0 * b)  # ∂θ_m/∂γ̇_R = −∂θ_m/∂γ̇_L
        F = np.eye(7)
        F[0, 2] = -dt * vy
        F[0, 3] = dt * (c / 2.0 - vy * dth_m)
        F[0, 4] = dt * (c / 2.0 + vy * dth_m)
        F[0, 5] = -dt * s
        F[1, 2] = dt * vx
        F[1, 3] = dt * (s / 2.0 + vx * dth_m)
        F[1, 4] = dt * (s / 2.0 - vx * dth_m)
        F[1, 5] = dt * c
        F[2, 3] = dt / (2.0 * b)
        F[2, 4] = -dt / (2.0 * b)
        g_r = r * F[:3, 3]
        g_l = r * F[:3, 4]
        Q = np.zeros((7, 7))
        Q[:3, :3] = np.outer(g_r, g_r) * u_var[0] + np.outer(g_l, g_l) * u_var[1]
        for i in (3, 4, 5):
            Q[i, i] = self.slip_walk_var * self.slip_walk_scale * dt
        Q[6, 6] = self.bias_walk_var * dt

        def predict_x(u=0):
            ekf.x = ekf.x.copy()
            ekf.x[0, 0] = x[0] + dt * vx
            ekf.x[1, 0] = x[1] + dt * vy
            ekf.x[2, 0] = x[2] + omega * dt

        ekf.predict_x = predict_x
        ekf.F, ekf.Q = F, Q
        ekf.predict()

    def update_gyro(self, ekf, z, z_var, v, v_var):
        r, b = self.r, self.b
        H = np.zeros((1, 7))
        H[0, 3], H[0, 4], H[0, 6] = 1.0 / (2.0 * b), -1.0 / (2.0 * b), 1.0
        R = np.array([[z_var + (r / (2.0 * b)) ** 2 * (v_var[0] + v_var[1])]])
        ekf.update(np.array([[z]]), lambda x: H,
                   lambda x: np.array([[self.yaw_rate(x[:, 0], v) + x[6, 0]]]), R=R)


def update_pose(ekf, z, r_var):
    H = np.hstack([np.eye(3), np.zeros((3, 4))])

    def residual(a, b):
        d = a - b
        d[2, 0] = wrap(d[2, 0])
        return d

    ekf.update(np.array([[z[0]], [z[1]], [z[2]]]), lambda x: H, lambda x: x[:3].copy(),
               R=np.diag(r_var), residual=residual)


# ---------------------------------------------------------------- the estimator
class Estimator:
    """`mutant` deliberately departs from the model (the comparison must then fail): "pose-at-arrival"
    applies a late pose at the instant it arrives instead of its stamp, "no-torque-input" predicts the
    wheels without the nominal M̂⁻¹τ."""

    def __init__(self, scenario, mutant=None):
        self.mutant = mutant
        robot = scenario["robot"]
        unc = scenario["uncertainty"]
        sensors = scenario["sensors"]
        est = dict(ESTIMATOR_DEFAULTS, **scenario.get("estimator", {}))
        dt_control = scenario["control_period_s"]
        # The nominal robot: m̂ = mass_factor·m, Î_G = inertia_factor·I_G; M̂ of (1.23).
        m = robot["mass_kg"] * unc["mass_factor"]
        i_g = robot["yaw_inertia_kg_m2"] * unc["inertia_factor"]
        a, r, b = robot["com_offset_m"], robot["wheel_radius_m"], robot["half_track_m"]
        i_m = i_g + m * a * a
        common, yaw = m * r * r / 4.0, i_m * r * r / (4.0 * b * b)
        M = np.array([[common + yaw + robot["wheel_inertia_kg_m2"], common - yaw],
                      [common - yaw, common + yaw + robot["wheel_inertia_kg_m2"]]])
        self.M_inv = np.linalg.inv(M)
        enc, gyro, pose = sensors["encoders"], sensors["gyro"], sensors["pose"]
        q = 2.0 * math.pi / enc["counts_per_rev"]
        walk = est["wheel_acceleration_walk_rad_s3_sqrt_hz"]
        self.wheels = [Wheel(q, walk), Wheel(q, walk)]
        self.gyro_var = gyro["noise_density_rad_s_sqrt_hz"] ** 2 * gyro["rate_hz"] + EXACT_VAR
        xy, th = pose["noise_xy_m"] ** 2, pose["noise_theta_rad"] ** 2
        self.pose_var = np.array([xy, xy, th]) + EXACT_VAR
        self.slip_prior_var = est["slip_prior_m_s"] ** 2
        self.bias_prior_var = gyro["bias_rad_s"] ** 2 + BIAS_PRIOR_FLOOR_VAR
        self.model = PoseModel(r, b, est["slip_walk_m_s2_sqrt_hz"] ** 2,
                               gyro["bias_walk_rad_s2_sqrt_hz"] ** 2)
        self.history = deque(maxlen=math.ceil(est["history_s"] / dt_control) + 1)
        self.ekf = ExtendedKalmanFilter(dim_x=7, dim_z=3)
        self.started_at = None
        self.last = None  # (t, angles, speed variances) of the wheels at the last instant
        # The slip walk's innovation-based scaling: an exponential average of the pose NIS
        # (time constant 0.3 s, from the previous pose's stamp) sets the factor (NIS̄/3)³,
        # within [1, 1e6], on the walk's variance.
        self.mean_nis = 3.0
        self.last_stamp = 0.0

    def refilter(self, entry, prev):
        """entry's posterior from prev's: predict over the period, then its readings."""
        ekf, m = self.ekf, self.model
        ekf.x, ekf.P = prev["x"].copy(), prev["P"].copy()
        dt = entry["t"] - prev["t"]
        if dt > 0.0:
            m.predict(ekf, entry["odo"], entry["odo_var"], dt)
        if entry["gyro"] is not None:
            m.update_gyro(ekf, entry["gyro"], self.gyro_var, entry["speed"], entry["speed_var"])
        if entry["pose"] is not None:
            update_pose(ekf, entry["pose"], self.pose_var)
        entry["x"], entry["P"] = ekf.x.copy(), ekf.P.copy()

    def step(self, t, tau_prev, enc, gyro, pose):
        # The wheels.
        dt = None if self.last is None else t - self.last[0]
        u = self.M_inv @ np.asarray(tau_prev)
        if self.mutant == "no-torque-input":
            u = 0.0 * u
        for i, w in enumerate(self.wheels):
            if w.kf is None:
                if enc is not None:
                    w.start(enc[0][i], enc[1][i])
                continue
            if dt is not None and dt > 0.0:
                w.predict(u[i], dt)
            if enc is not None:
                w.update(enc[0][i])
        angle = [w.angle() for w in self.wheels]
        speed = [w.speed() for w in self.wheels]
        speed_var = [w.speed_var() for w in self.wheels]
        if dt is not None and dt > 0.0:
            odo = [(angle[i] - self.last[1][i]) / dt for i in range(2)]
            odo_var = [(speed_var[i] + self.last[2][i]) * 0.5 for i in range(2)]
        else:
            odo, odo_var = speed, speed_var
        self.last = (t, angle, speed_var)
        entry = {"t": t, "odo": odo, "odo_var": odo_var, "speed": speed,
                 "speed_var": speed_var, "gyro": gyro, "pose": None,
                 "x": np.zeros((7, 1)), "P": np.zeros((7, 7))}
        if self.started_at is not None:
            self.refilter(entry, self.history[-1])
        self.history.append(entry)
        if pose is not None:
            stamp = t if self.mutant == "pose-at-arrival" else pose[0]
            self.take_pose(t, stamp, pose[1:])
        return speed, speed_var

    def take_pose(self, now, stamp, z):
        if stamp > now + STAMP_SLACK_S:
            raise AssertionError(f"a pose from the future at {now}")
        hist = self.history
        idx = next((k for k in range(len(hist) - 1, -1, -1)
                    if hist[k]["t"] <= stamp + STAMP_SLACK_S), None)
        if idx is None or (self.started_at is not None
                           and hist[idx]["t"] < self.started_at - STAMP_SLACK_S):
            return  # too old: dropped
        e = hist[idx]
        if self.started_at is None:
            e["x"] = np.array([[z[0]], [z[1]], [z[2]], [0.0], [0.0], [0.0], [0.0]])
            e["P"] = np.diag(np.concatenate([self.pose_var, [self.slip_prior_var] * 3,
                                             [self.bias_prior_var]]))
            self.started_at = e["t"]
        else:
            e["pose"] = z
            self.ekf.x, self.ekf.P = e["x"].copy(), e["P"].copy()
            update_pose(self.ekf, z, self.pose_var)
            e["x"], e["P"] = self.ekf.x.copy(), self.ekf.P.copy()
            y, S = self.ekf.y, self.ekf.S
            nis = float((y.T @ np.linalg.solve(S, y))[0, 0])
            a = 1.0 - math.exp(-max(stamp - self.last_stamp, 0.0) / 0.3)
            self.mean_nis += a * (nis - self.mean_nis)
            self.model.slip_walk_scale = min(max((self.mean_nis / 3.0) ** 3, 1.0), 1e6)
        self.last_stamp = stamp
        for k in range(idx + 1, len(hist)):
            self.refilter(hist[k], hist[k - 1])

    def estimate(self):
        e = self.history[-1]
        return e["x"][:, 0], e["P"]


# ---------------------------------------------------------------- the comparison
# Column, how it is held (absolute in its unit, or relative to |CSV value|), tolerance.
TOLERANCES = [
    ("est_x_m", "abs", 1e-9), ("est_y_m", "abs", 1e-9), ("est_theta_rad", "abs", 1e-9),
    ("est_phi_dot_r_rad_s", "abs", 1e-9), ("est_phi_dot_l_rad_s", "abs", 1e-9),
    ("est_slip_r_m_s", "abs", 1e-9), ("est_slip_l_m_s", "abs", 1e-9),
    ("est_slip_lateral_m_s", "abs", 1e-9), ("est_gyro_bias_rad_s", "abs", 1e-9),
    ("std_x_m", "rel", 1e-9), ("std_y_m", "rel", 1e-9), ("std_theta_rad", "rel", 1e-9),
    ("std_slip_r_m_s", "rel", 1e-9), ("std_slip_l_m_s", "rel", 1e-9),
    ("std_slip_lateral_m_s", "rel", 1e-9), ("std_gyro_bias_rad_s", "rel", 1e-9),
    ("std_phi_dot_r_rad_s", "rel", 1e-9), ("std_phi_dot_l_rad_s", "rel", 1e-9),
    ("nees", "rel", 1e-9),
]


def cell(row, key):
    v = row[key]
    return None if v == "" else float(v)


def compare(scenario_path, csv_path, mutant=None, fail_fast=False):
    """The CSV's estimate against ours, per column: the report `main` prints."""
    scenario = load_scenario(scenario_path)
    est = Estimator(scenario, mutant)
    worst = {k: [0.0, 0.0] for k, _, _ in TOLERANCES}
    rows_compared = 0
    tau_prev = [0.0, 0.0]
    with open(csv_path, newline="") as f:
        for row in csv.DictReader(f):
            t = float(row["t_s"])
            enc = None
            if row["enc_t_s"] != "":
                enc = ([cell(row, "enc_angle_r_rad"), cell(row, "enc_angle_l_rad")],
                       [cell(row, "enc_speed_r_rad_s"), cell(row, "enc_speed_l_rad_s")])
            gyro = cell(row, "gyro_rad_s")
            pose = None
            if row["pose_measured_at_s"] != "":
                pose = [cell(row, k) for k in
                        ("pose_measured_at_s", "pose_x_m", "pose_y_m", "pose_theta_rad")]
            speed, speed_var = est.step(t, tau_prev, enc, gyro, pose)
            tau_prev = [float(row["tau_r_nm"]), float(row["tau_l_nm"])]
            ready = row["est_x_m"] != ""
            if ready != (est.started_at is not None):
                raise AssertionError(f"t = {t}: the CSV's estimator ready = {ready}, ours not")
            if not ready:
                continue
            x, P = est.estimate()
            sd = [math.sqrt(max(P[i, i], 0.0)) for i in range(7)]
            truth = np.array([cell(row, k) for k in (
                "x_m", "y_m", "theta_rad", "slip_r_m_s", "slip_l_m_s", "slip_lateral_m_s",
                "gyro_bias_rad_s")])
            err = truth - x
            err[2] = wrap(err[2])
            nees = float(err @ np.linalg.solve(P, err))
            ours = {
                "est_x_m": x[0], "est_y_m": x[1], "est_theta_rad": x[2],
                "est_phi_dot_r_rad_s": speed[0], "est_phi_dot_l_rad_s": speed[1],
                "est_slip_r_m_s": x[3], "est_slip_l_m_s": x[4], "est_slip_lateral_m_s": x[5],
                "est_gyro_bias_rad_s": x[6],
                "std_x_m": sd[0], "std_y_m": sd[1], "std_theta_rad": sd[2],
                "std_slip_r_m_s": sd[3], "std_slip_l_m_s": sd[4], "std_slip_lateral_m_s": sd[5],
                "std_gyro_bias_rad_s": sd[6],
                "std_phi_dot_r_rad_s": math.sqrt(speed_var[0]),
                "std_phi_dot_l_rad_s": math.sqrt(speed_var[1]),
                "nees": nees,
            }
            for k, _, _ in TOLERANCES:
                theirs = cell(row, k)
                d = abs(ours[k] - theirs)
                worst[k][0] = max(worst[k][0], d)
                worst[k][1] = max(worst[k][1], d / abs(theirs) if theirs != 0.0 else d)
            rows_compared += 1
            if fail_fast and any((worst[k][0] if how == "abs" else worst[k][1]) > tol
                                 for k, how, tol in TOLERANCES):
                break
    report = {"rows_compared": rows_compared, "columns": {}}
    failed = []
    for k, how, tol in TOLERANCES:
        a, rel = (float(v) for v in worst[k])
        ok = bool((a if how == "abs" else rel) <= tol)
        report["columns"][k] = {"max_abs_diff": a, "max_rel_diff": rel, "held": how,
                                "tolerance": tol, "ok": ok}
        if not ok:
            failed.append(k)
    report["failed"] = failed
    return report


def main(scenario_path, csv_path):
    report = compare(scenario_path, csv_path)
    print(json.dumps(report, indent=1))
    return 0 if report["rows_compared"] > 0 and not report["failed"] else 1


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
