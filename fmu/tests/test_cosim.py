"""A co-simulation master connecting WmrController and WmrRobot reproduces `wmr simulate`'s
time series of the circle number for number: the tolerance is zero (identical bits)."""

import pytest

import wmrfmu

# CSV columns compared, and where the master's row holds each.
#   master row: t, wheel_angle_R, wheel_angle_L, wheel_speed_R, wheel_speed_L, yaw_rate, x, y,
#               theta, tau_R, tau_L, e1, e2, s1, s2
COLUMNS = {
    "t_s": 0, "x_m": 6, "y_m": 7, "theta_rad": 8, "e1_m": 11, "e2_m": 12,
    "s1_rad_s": 13, "s2_rad_s": 14, "tau_r_nm": 9, "tau_l_nm": 10,
    "tau_r_applied_nm": 9, "tau_l_applied_nm": 10,
    "phi_dot_r_rad_s": 3, "phi_dot_l_rad_s": 4,
}


@pytest.mark.parametrize("version", [2, 3])
def test_cosimulation_reproduces_wmr_simulate_bit_for_bit(version, reference):
    header, ref = reference
    pair = wmrfmu.Pair(version)
    pair.run_until(60.0)
    pair.free()
    assert len(pair.rows) == len(ref) == 60000
    worst = {}
    for name, j in COLUMNS.items():
        i = header.index(name)
        diffs = [abs(a[j] - b[i]) for a, b in zip(pair.rows, ref)]
        worst[name] = max(diffs)
        mismatches = sum(1 for a, b in zip(pair.rows, ref) if a[j] != b[i])
        assert mismatches == 0, f"{name}: {mismatches} rows differ, worst by {worst[name]}"
    print(f"FMI {version}.0 co-simulation vs wmr simulate: max |difference| per column = {worst}")
