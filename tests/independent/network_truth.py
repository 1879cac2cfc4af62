"""An independent re-computation of what ch3's and ch4's networks stand for, from a `wmr
simulate` CSV of the circle, written from shared/spec/control-laws.md §1–2 and
reference-scenario.md alone (not from the project's Rust code):

    f = −(N(v, γ̇, η̇) + Q γ̈ + G η̈ + M v̇_c),   M ṡ = τ + f − τ_d   (spec §3.2, §3.5)

with the true robot (m = 12 kg, I_G = 0.6 kg·m², a = 0.05 m, r = 0.1 m, b = 0.2 m,
I_w = 0.01 kg·m²), the circle's slip γ̇ = amp (1 − e^(−t)) and τ_d = 0.5 [sin t, cos t] N·m.
v̇_c is the backward difference of the law's command v_c = v − s over the period, as the law
computes it. Prints one JSON object: the largest |f − f_true| of the CSV relative to rms(f),
and the nrmse of f̂ against f and against f − τ_d over the steady window [40, 60] s.

usage: network_truth.py CSV
Standard library only.
"""
import csv
import json
import math
import sys

m, I_G, a, r, b, I_w = 12.0, 0.6, 0.05, 0.10, 0.20, 0.01
I = I_G + m * a * a  # inertia about M
AMP_R, AMP_L, AMP_ETA, RISE_S = 0.4, 0.2, 0.1, 1.0
TAU_D_NM = 0.5
DT_S = 0.001

# M, Q, G, C of the derived model (spec §2).
M = [[m * r * r / 4 + I * r * r / (4 * b * b) + I_w, m * r * r / 4 - I * r * r / (4 * b * b)],
     [m * r * r / 4 - I * r * r / (4 * b * b), m * r * r / 4 + I * r * r / (4 * b * b) + I_w]]
Q = [[m * r / 4 + I * r / (4 * b * b), m * r / 4 - I * r / (4 * b * b)],
     [m * r / 4 - I * r / (4 * b * b), m * r / 4 + I * r / (4 * b * b)]]
G = [m * a * r / (2 * b), -m * a * r / (2 * b)]
C = [-m * r / 2, -m * r / 2]


def mul(A, x):
    return [A[0][0] * x[0] + A[0][1] * x[1], A[1][0] * x[0] + A[1][1] * x[1]]


def slip(t):
    """(γ̇_R, γ̇_L, η̇) and their rates (γ̈_R, γ̈_L, η̈) at t (the right-hand limit at 0)."""
    rise = 1 - math.exp(-t / RISE_S)
    rate = math.exp(-t / RISE_S) / RISE_S
    return (AMP_R * rise, AMP_L * rise, AMP_ETA * rise), (AMP_R * rate, AMP_L * rate, AMP_ETA * rate)


def f_of(t, v, vc_rate):
    (g_r, g_l, eta), (gg_r, gg_l, eta_dd) = slip(t)
    omega = r * (v[0] - v[1]) / (2 * b) + (g_r - g_l) / (2 * b)  # ω = μ + ϑ (1.6–1.7)
    k = m * a * r * r * omega / (2 * b)
    n = [k * v[1], -k * v[0]]  # (m a r² ω / 2b) [0 1; −1 0] v
    n = [n[0] + C[0] * omega * eta, n[1] + C[1] * omega * eta]  # C ω η̇
    k2 = m * a * r * omega / (2 * b)
    n = [n[0] + k2 * g_l, n[1] - k2 * g_r]  # (m a r ω / 2b) [γ̇_L; −γ̇_R]
    q = mul(Q, [gg_r, gg_l])
    mv = mul(M, vc_rate)
    return [-(n[i] + q[i] + G[i] * eta_dd + mv[i]) for i in range(2)]


def main(path):
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    num = lambda row, key: float(row[key]) if row[key] else math.nan
    worst, f2_all = 0.0, 0.0
    err2 = err2_d = f2 = f2_d = 0.0
    for now, nxt in zip(rows, rows[1:]):
        t = num(now, "t_s")
        v = [num(now, "phi_dot_r_rad_s"), num(now, "phi_dot_l_rad_s")]
        vc = [v[0] - num(now, "s1_rad_s"), v[1] - num(now, "s2_rad_s")]
        vn = [num(nxt, "phi_dot_r_rad_s"), num(nxt, "phi_dot_l_rad_s")]
        vcn = [vn[0] - num(nxt, "s1_rad_s"), vn[1] - num(nxt, "s2_rad_s")]
        f = f_of(t, v, [(vcn[i] - vc[i]) / DT_S for i in range(2)])
        recorded = [num(now, "f_true_1"), num(now, "f_true_2")]
        worst = max(worst, max(abs(f[i] - recorded[i]) for i in range(2)))
        f2_all += f[0] ** 2 + f[1] ** 2
        if 40.0 - 1e-9 <= t <= 60.0 + 1e-9:
            f_hat = [num(now, "f_hat_1"), num(now, "f_hat_2")]
            tau_d = [TAU_D_NM * math.sin(t), TAU_D_NM * math.cos(t)]
            f_d = [f[i] - tau_d[i] for i in range(2)]
            err2 += sum((f_hat[i] - f[i]) ** 2 for i in range(2))
            err2_d += sum((f_hat[i] - f_d[i]) ** 2 for i in range(2))
            f2 += f[0] ** 2 + f[1] ** 2
            f2_d += f_d[0] ** 2 + f_d[1] ** 2
    rms_all = math.sqrt(f2_all / (len(rows) - 1))
    print(json.dumps({
        "max_abs_diff_rel": worst / rms_all,
        "ss_net_nrmse": math.sqrt(err2 / f2),
        "ss_net_nrmse_with_disturbance": math.sqrt(err2_d / f2_d),
    }))


if __name__ == "__main__":
    main(sys.argv[1])
