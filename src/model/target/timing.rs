//! The timing of a waypoint list: a speed profile along its polyline that starts and ends at
//! rest, accelerates and brakes at the declared rate, cruises at the declared speed, and slows
//! where the path bends so that the centripetal acceleration v²κ stays within what the limits
//! leave beside the declared rate.

/// Times \[s\] at which the target passes `points`, from 0, for a cruise speed `cruise_m_s`,
/// a tangential acceleration `accel_m_s2` and a lateral budget `lateral_m_s2`.
///
/// Speeds at the waypoints: v_0 = v_n = 0, v_i ≤ min(cruise, √(lateral/κ_i)) with κ_i the
/// curvature of the circle through the waypoint and its neighbours; then a forward pass
/// (v_{i+1} ≤ √(v_i² + 2aΔs_i)) and a backward one (v_i ≤ √(v_{i+1}² + 2aΔs_i)); each segment
/// takes Δt_i = 2Δs_i/(v_i + v_{i+1}) (constant acceleration along it). Needs ≥ 3 points with
/// no two consecutive ones equal.
pub(super) fn waypoint_times(
    points: &[[f64; 2]],
    cruise_m_s: f64,
    accel_m_s2: f64,
    lateral_m_s2: f64,
) -> Vec<f64> {
    let n = points.len() - 1;
    let ds: Vec<f64> = points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .collect();
    let mut v = vec![cruise_m_s; n + 1];
    v[0] = 0.0;
    v[n] = 0.0;
    for i in 1..n {
        let kappa = menger_curvature(points[i - 1], points[i], points[i + 1]);
        if kappa > 0.0 {
            v[i] = v[i].min((lateral_m_s2 / kappa).sqrt());
        }
    }
    for i in 0..n {
        v[i + 1] = v[i + 1].min((v[i] * v[i] + 2.0 * accel_m_s2 * ds[i]).sqrt());
    }
    for i in (0..n).rev() {
        v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * accel_m_s2 * ds[i]).sqrt());
    }
    let mut t = Vec::with_capacity(n + 1);
    t.push(0.0);
    for i in 0..n {
        t.push(t[i] + 2.0 * ds[i] / (v[i] + v[i + 1]));
    }
    t
}

/// 1/R of the circle through three points: 4·area/(|ab|·|bc|·|ca|); 0 on a line.
fn menger_curvature(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let d = |p: [f64; 2], q: [f64; 2]| (q[0] - p[0]).hypot(q[1] - p[1]);
    let denom = d(a, b) * d(b, c) * d(c, a);
    if denom > 0.0 {
        2.0 * cross.abs() / denom
    } else {
        0.0
    }
}
