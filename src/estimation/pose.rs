//! The pose filter: an extended Kalman filter on the pose of M, the three slip velocities and
//! the gyro's bias,
//!
//! x = [x_M, y_M, θ, γ̇_R, γ̇_L, η̇, b_g],
//!
//! predicted from wheel odometry through the slip kinematics (1.6)–(1.8), corrected by the gyro
//! (z = ω + b_g, ω = (r(φ̇_R − φ̇_L) + γ̇_R − γ̇_L)/(2b)) and by the localization's pose. The slip
//! velocities and the bias drift as random walks. In (1.8) the gyro sees the yaw part of the
//! slip against the encoders, and the pose sees its integral and the rest (the forward and
//! lateral parts), so all three slip velocities are observable while the robot moves.
//!
//! Prediction over dt with the wheels' speed u (rad/s) over it, at the mid-period heading:
//!
//! Ω = r(u_R + u_L)/2 + (γ̇_R + γ̇_L)/2,   ω = (r(u_R − u_L) + γ̇_R − γ̇_L)/(2b),   θ_m = θ + ω dt/2,
//! x⁺ = x + dt(Ω cos θ_m − η̇ sin θ_m),   y⁺ = y + dt(Ω sin θ_m + η̇ cos θ_m),   θ⁺ = θ + ω dt.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use crate::model::Pose;
use crate::sensors::wrap_angle;

/// Size of the state.
pub(crate) const N: usize = 7;
pub(crate) type State = SVector<f64, N>;
pub(crate) type Covariance = SMatrix<f64, N, N>;

/// Where each quantity sits in the state.
pub(crate) mod ix {
    pub(crate) const X: usize = 0;
    pub(crate) const Y: usize = 1;
    pub(crate) const THETA: usize = 2;
    pub(crate) const SLIP_R: usize = 3;
    pub(crate) const SLIP_L: usize = 4;
    pub(crate) const SLIP_LATERAL: usize = 5;
    pub(crate) const BIAS: usize = 6;
}

/// What the filter's model knows of the robot and of how its unknowns drift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PoseModel {
    /// r \[m\].
    pub(crate) wheel_radius_m: f64,
    /// b \[m\].
    pub(crate) half_track_m: f64,
    /// Variance rate of each slip velocity's walk [(m/s)²/s], as configured.
    pub(crate) slip_walk_var: f64,
    /// The factor on it that the innovations call for now (≥ 1, see `SlipAdaptation`).
    pub(crate) slip_walk_scale: f64,
    /// Variance rate of the bias walk [(rad/s)²/s].
    pub(crate) bias_walk_var: f64,
}

impl PoseModel {
    /// The yaw rate the model gives for wheel speeds `v` [rad/s] and the state's slip.
    pub(crate) fn yaw_rate(&self, x: &State, v: &Vector2<f64>) -> f64 {
        let (r, b) = (self.wheel_radius_m, self.half_track_m);
        (r * (v[0] - v[1]) + x[ix::SLIP_R] - x[ix::SLIP_L]) / (2.0 * b)
    }

    /// The world-frame velocity of M [m/s] for wheel speeds `v` [rad/s].
    pub(crate) fn velocity(&self, x: &State, v: &Vector2<f64>) -> Vector2<f64> {
        let forward = self.forward_speed(x, v);
        let (s, c) = x[ix::THETA].sin_cos();
        let lateral = x[ix::SLIP_LATERAL];
        Vector2::new(forward * c - lateral * s, forward * s + lateral * c)
    }

    fn forward_speed(&self, x: &State, v: &Vector2<f64>) -> f64 {
        let r = self.wheel_radius_m;
        r * (v[0] + v[1]) / 2.0 + (x[ix::SLIP_R] + x[ix::SLIP_L]) / 2.0
    }

    /// Advances the state and its covariance by `dt_s` with wheel speeds `u` [rad/s] of
    /// variance `u_var` over the period.
    pub(crate) fn predict(
        &self,
        x: &mut State,
        p: &mut Covariance,
        u: &Vector2<f64>,
        u_var: &Vector2<f64>,
        dt_s: f64,
    ) {
        let (r, b) = (self.wheel_radius_m, self.half_track_m);
        let forward = self.forward_speed(x, u);
        let omega = self.yaw_rate(x, u);
        let lateral = x[ix::SLIP_LATERAL];
        let theta_m = x[ix::THETA] + 0.5 * omega * dt_s;
        let (s, c) = theta_m.sin_cos();
        let (vx, vy) = (forward * c - lateral * s, forward * s + lateral * c);

        // D = F − I: nonzero only in the rows of x, y and θ.
        let turn = dt_s / (4.0 * b); // ∂θ_m/∂γ̇_R
        let mut d = SMatrix::<f64, 3, N>::zeros();
        d[(0, ix::THETA)] = -dt_s * vy;
        d[(0, ix::SLIP_R)] = dt_s * (0.5 * c - vy * turn);
        d[(0, ix::SLIP_L)] = dt_s * (0.5 * c + vy * turn);
        d[(0, ix::SLIP_LATERAL)] = -dt_s * s;
        d[(1, ix::THETA)] = dt_s * vx;
        d[(1, ix::SLIP_R)] = dt_s * (0.5 * s + vx * turn);
        d[(1, ix::SLIP_L)] = dt_s * (0.5 * s - vx * turn);
        d[(1, ix::SLIP_LATERAL)] = dt_s * c;
        d[(2, ix::SLIP_R)] = dt_s / (2.0 * b);
        d[(2, ix::SLIP_L)] = -dt_s / (2.0 * b);

        x[ix::X] += dt_s * vx;
        x[ix::Y] += dt_s * vy;
        x[ix::THETA] += omega * dt_s;

        // F P Fᵀ = (P + D P) + (P + D P) Dᵀ, with D P and its transpose on three rows/columns.
        let dp = d * *p;
        let mut fp = *p;
        let mut rows = fp.fixed_rows_mut::<3>(0);
        rows += dp;
        let fpd = fp * d.transpose();
        let mut columns = fp.fixed_columns_mut::<3>(0);
        columns += fpd;
        *p = fp;

        // Wheel-speed noise enters where the longitudinal slip does, times r.
        let g_r = d.column(ix::SLIP_R) * r;
        let g_l = d.column(ix::SLIP_L) * r;
        let q_pose: Matrix3<f64> =
            g_r * g_r.transpose() * u_var[0] + g_l * g_l.transpose() * u_var[1];
        let mut block = p.fixed_view_mut::<3, 3>(0, 0);
        block += q_pose;
        for i in [ix::SLIP_R, ix::SLIP_L, ix::SLIP_LATERAL] {
            p[(i, i)] += self.slip_walk_var * self.slip_walk_scale * dt_s;
        }
        p[(ix::BIAS, ix::BIAS)] += self.bias_walk_var * dt_s;
    }

    /// Corrects by a gyro reading `z` [rad/s] of variance `z_var`, taken with the wheels at
    /// speeds `v` [rad/s] of variance `v_var`. Returns the normalized innovation squared.
    pub(crate) fn update_gyro(
        &self,
        x: &mut State,
        p: &mut Covariance,
        z: f64,
        z_var: f64,
        v: &Vector2<f64>,
        v_var: &Vector2<f64>,
    ) -> f64 {
        let (r, b) = (self.wheel_radius_m, self.half_track_m);
        let mut h = SVector::<f64, N>::zeros();
        h[ix::SLIP_R] = 1.0 / (2.0 * b);
        h[ix::SLIP_L] = -1.0 / (2.0 * b);
        h[ix::BIAS] = 1.0;
        let speed_var = (r / (2.0 * b)).powi(2) * (v_var[0] + v_var[1]);
        let innovation = z - (self.yaw_rate(x, v) + x[ix::BIAS]);
        let ph = *p * h;
        let s = h.dot(&ph) + z_var + speed_var;
        let k = ph / s;
        *x += k * innovation;
        *p -= k * ph.transpose();
        innovation * innovation / s
    }
}

/// Corrects by a localization pose `z` with variances `r_var` (x, y, θ). θ's innovation is
/// wrapped to (−π, π], so a localizer's wrapped heading corrects the filter's continuous one.
/// Returns the normalized innovation squared.
pub(crate) fn update_pose(
    x: &mut State,
    p: &mut Covariance,
    z: &Pose,
    r_var: &Vector3<f64>,
) -> f64 {
    let innovation = Vector3::new(
        z.x_m - x[ix::X],
        z.y_m - x[ix::Y],
        wrap_angle(z.theta_rad - x[ix::THETA]),
    );
    let ph = p.fixed_columns::<3>(0).into_owned(); // P Hᵀ, H = [I₃ 0]
    let s = ph.fixed_rows::<3>(0).into_owned() + Matrix3::from_diagonal(r_var);
    let Some(chol) = s.cholesky() else {
        return f64::NAN;
    };
    let s_inv = chol.inverse();
    let k = ph * s_inv;
    *x += k * innovation;
    *p -= k * ph.transpose();
    symmetrize(p);
    innovation.dot(&(s_inv * innovation))
}

/// (P + Pᵀ)/2: rounding in the updates leaves P slightly asymmetric.
pub(crate) fn symmetrize(p: &mut Covariance) {
    for i in 0..N {
        for j in 0..i {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

/// The normalized estimation error squared (x − x̂)ᵀ P⁻¹ (x − x̂) of `estimate` with covariance
/// `p` against `truth` (Bar-Shalom, Li & Kirubarajan 2001, §5.4); θ's error wrapped. NaN if P
/// is not positive definite.
pub(crate) fn nees(estimate: &State, p: &Covariance, truth: &State) -> f64 {
    let mut e = truth - estimate;
    e[ix::THETA] = wrap_angle(e[ix::THETA]);
    match p.cholesky() {
        Some(chol) => e.dot(&chol.solve(&e)),
        None => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> PoseModel {
        PoseModel {
            wheel_radius_m: 0.1,
            half_track_m: 0.2,
            slip_walk_var: 0.0,
            slip_walk_scale: 1.0,
            bias_walk_var: 0.0,
        }
    }

    #[test]
    fn the_sparse_prediction_equals_the_full_jacobian_product() {
        let m = model();
        let mut x = State::from([1.0, 2.0, 0.7, 0.3, 0.1, 0.05, 0.01]);
        let mut p = Covariance::from_fn(|i, j| {
            if i == j {
                1.0 + i as f64
            } else {
                0.1 / (1.0 + (i + j) as f64)
            }
        });
        let (u, dt) = (Vector2::new(6.0, 5.0), 1e-2);
        // The Jacobian by central differences of the state update.
        let step = |x0: &State| {
            let mut x1 = *x0;
            let mut p1 = Covariance::zeros();
            m.predict(&mut x1, &mut p1, &u, &Vector2::zeros(), dt);
            x1
        };
        let f = Covariance::from_fn(|i, j| {
            let h = 1e-6;
            let (mut a, mut b) = (x, x);
            a[j] += h;
            b[j] -= h;
            (step(&a)[i] - step(&b)[i]) / (2.0 * h)
        });
        let expected = f * p * f.transpose();
        m.predict(&mut x, &mut p, &u, &Vector2::zeros(), dt);
        assert!((p - expected).amax() < 1e-8, "{}", (p - expected).amax());
    }
}
