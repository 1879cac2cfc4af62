//! A cubic spline in time through knots (t_i, y_i), one per axis: C² inside [t_0, t_n], with
//! natural ends (y'' = 0) or ends at rest (y' = 0, the "clamped" condition). Its evaluation
//! finds the segment by binary search and allocates nothing.

/// The boundary condition at both ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Ends {
    /// y''(t_0) = y''(t_n) = 0 (scipy's `bc_type="natural"`).
    Natural,
    /// y'(t_0) = y'(t_n) = 0 (scipy's `bc_type="clamped"`): the motion starts and ends at rest.
    AtRest,
}

/// One axis of a spline: y(t) = y_i + c1 b + c2 b² + c3 b³ with b = t − t_i on [t_i, t_{i+1}]
/// (the local form reproduces y_i exactly at each knot).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Axis {
    /// Per segment i: [y_i, c1, c2, c3]; one more entry for the last knot ([y_n, 0, 0, 0]).
    coeffs: Vec<[f64; 4]>,
}

/// Value, first and second derivative of one axis at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct AxisState {
    pub value: f64,
    pub rate: f64,
    pub accel: f64,
}

impl Axis {
    /// The spline through (`t[i]`, `y[i]`); `t` strictly increasing, at least two knots.
    pub(super) fn new(t: &[f64], y: &[f64], ends: Ends) -> Axis {
        let m = second_derivatives(t, y, ends);
        let n = t.len() - 1;
        let mut coeffs = Vec::with_capacity(n + 1);
        for i in 0..n {
            let h = t[i + 1] - t[i];
            let slope = (y[i + 1] - y[i]) / h;
            coeffs.push([
                y[i],
                slope - h * (2.0 * m[i] + m[i + 1]) / 6.0,
                0.5 * m[i],
                (m[i + 1] - m[i]) / (6.0 * h),
            ]);
        }
        coeffs.push([y[n], 0.0, 0.0, 0.0]);
        Axis { coeffs }
    }

    /// The value and derivatives at offset `b` into segment `i`.
    pub(super) fn eval(&self, i: usize, b: f64) -> AxisState {
        let [c0, c1, c2, c3] = self.coeffs[i];
        AxisState {
            value: c0 + b * (c1 + b * (c2 + b * c3)),
            rate: c1 + b * (2.0 * c2 + 3.0 * b * c3),
            accel: 2.0 * c2 + 6.0 * b * c3,
        }
    }

    /// The knot value y_i.
    pub(super) fn knot(&self, i: usize) -> f64 {
        self.coeffs[i][0]
    }
}

/// The second derivatives M_i at the knots: the tridiagonal system
/// h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6(δ_i − δ_{i−1}), δ_i = (y_{i+1} − y_i)/h_i,
/// closed by the end condition, solved by the Thomas algorithm (diagonally dominant: stable
/// without pivoting).
fn second_derivatives(t: &[f64], y: &[f64], ends: Ends) -> Vec<f64> {
    let n = t.len() - 1;
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    // Rows 0..=n: sub[i] M_{i−1} + diag[i] M_i + sup[i] M_{i+1} = rhs[i].
    let mut sub = vec![0.0; n + 1];
    let mut diag = vec![1.0; n + 1];
    let mut sup = vec![0.0; n + 1];
    let mut rhs = vec![0.0; n + 1];
    for i in 1..n {
        sub[i] = h[i - 1];
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        sup[i] = h[i];
        rhs[i] = 6.0 * (delta[i] - delta[i - 1]);
    }
    if ends == Ends::AtRest {
        // y'(t_0) = 0: 2h_0 M_0 + h_0 M_1 = 6 δ_0; y'(t_n) = 0: h M_{n−1} + 2h M_n = −6 δ_{n−1}.
        diag[0] = 2.0 * h[0];
        sup[0] = h[0];
        rhs[0] = 6.0 * delta[0];
        sub[n] = h[n - 1];
        diag[n] = 2.0 * h[n - 1];
        rhs[n] = -6.0 * delta[n - 1];
    }
    // Forward elimination, then back substitution.
    for i in 1..=n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut m = vec![0.0; n + 1];
    m[n] = rhs[n] / diag[n];
    for i in (0..n).rev() {
        m[i] = (rhs[i] - sup[i] * m[i + 1]) / diag[i];
    }
    m
}

/// Where `t_s` falls among the knots `t`: `Some((i, b))` with t_i ≤ t_s < t_{i+1} (or t_s = t_n,
/// the last segment at its end), `None` outside [t_0, t_n].
pub(super) fn locate(t: &[f64], t_s: f64) -> Option<(usize, f64)> {
    let n = t.len() - 1;
    if !(t_s >= t[0] && t_s <= t[n]) {
        return None;
    }
    // The first knot after t_s, minus one: t_i ≤ t_s < t_{i+1}.
    let i = t
        .partition_point(|&k| k <= t_s)
        .saturating_sub(1)
        .min(n - 1);
    Some((i, t_s - t[i]))
}
