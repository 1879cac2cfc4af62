//! The wheel filter: each wheel's angle, speed and unmodelled acceleration from its quantized
//! encoder count and the torque the drives were commanded.
//!
//! Per wheel, a linear Kalman filter on [φ, φ̇, a] with the nominal dynamics as known input,
//!
//! φ⁺ = φ + φ̇ dt + (u + a) dt²/2,   φ̇⁺ = φ̇ + (u + a) dt,   a⁺ = a + w,   u = (M̂⁻¹ τ)_wheel,
//!
//! where a lumps what the nominal model misses (the disturbance, the model error, slip loads)
//! and drifts as a random walk of density q_a (white jerk, the discretization of Bar-Shalom,
//! Li & Kirubarajan 2001, §6.2.3). The count measures φ with the quantization's uniform error:
//! z = (count + ½)·q, variance q²/12. Knowing the torque, the filter follows a commanded
//! change at once; only what the model misses is followed at the filter's own bandwidth,
//! ≈ (q_a² / (R·dt))^(1/6): so the speed it gives the laws is smooth without lagging the
//! command.

use nalgebra::{Matrix3, RowVector3, Vector2, Vector3};

/// One wheel's [φ, φ̇, a] and its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wheel {
    x: Vector3<f64>,
    p: Matrix3<f64>,
}

const ANGLE: usize = 0;
const SPEED: usize = 1;

/// Both wheels' filters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WheelFilter {
    wheels: [Wheel; 2],
    /// R: variance of the count's angle [rad²].
    angle_var_rad2: f64,
    /// Half a count \[rad\]: the floor's mean error.
    half_count_rad: f64,
    /// q_a² [rad²/s⁵]·s: the walk's variance per second.
    walk_var: f64,
    /// Prior variances of speed and acceleration at the first reading.
    speed_prior_var: f64,
    acceleration_prior_var: f64,
    started: bool,
}

/// What the wheel filter says of both wheels now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WheelEstimate {
    pub(crate) angle_rad: Vector2<f64>,
    pub(crate) speed_rad_s: Vector2<f64>,
    pub(crate) speed_var: Vector2<f64>,
}

impl WheelFilter {
    /// A filter for counts of `count_rad` each, with walk density `walk_rad_s3_sqrt_hz`.
    pub(crate) fn new(
        count_rad: f64,
        walk_rad_s3_sqrt_hz: f64,
        speed_prior_rad_s: f64,
        acceleration_prior_rad_s2: f64,
    ) -> WheelFilter {
        let wheel = Wheel {
            x: Vector3::zeros(),
            p: Matrix3::zeros(),
        };
        WheelFilter {
            wheels: [wheel; 2],
            angle_var_rad2: count_rad * count_rad / 12.0,
            half_count_rad: 0.5 * count_rad,
            walk_var: walk_rad_s3_sqrt_hz * walk_rad_s3_sqrt_hz,
            speed_prior_var: speed_prior_rad_s * speed_prior_rad_s,
            acceleration_prior_var: acceleration_prior_rad_s2 * acceleration_prior_rad_s2,
            started: false,
        }
    }

    pub(crate) fn started(&self) -> bool {
        self.started
    }

    /// Starts both wheels at the reading `angle_rad` with the drives' speeds `speed_rad_s`.
    pub(crate) fn start(&mut self, angle_rad: &Vector2<f64>, speed_rad_s: &Vector2<f64>) {
        for (i, w) in self.wheels.iter_mut().enumerate() {
            w.x = Vector3::new(angle_rad[i] + self.half_count_rad, speed_rad_s[i], 0.0);
            w.p = Matrix3::from_diagonal(&Vector3::new(
                self.angle_var_rad2,
                self.speed_prior_var,
                self.acceleration_prior_var,
            ));
        }
        self.started = true;
    }

    /// Advances both wheels by `dt_s` with the nominal accelerations `u_rad_s2`.
    pub(crate) fn predict(&mut self, u_rad_s2: &Vector2<f64>, dt_s: f64) {
        let (dt, dt2, dt3) = (dt_s, dt_s * dt_s, dt_s * dt_s * dt_s);
        let f = Matrix3::new(1.0, dt, 0.5 * dt2, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
        let q = self.walk_var
            * Matrix3::new(
                dt2 * dt3 / 20.0,
                dt2 * dt2 / 8.0,
                dt3 / 6.0,
                dt2 * dt2 / 8.0,
                dt3 / 3.0,
                dt2 / 2.0,
                dt3 / 6.0,
                dt2 / 2.0,
                dt,
            );
        let b = Vector3::new(0.5 * dt2, dt, 0.0);
        for (i, w) in self.wheels.iter_mut().enumerate() {
            w.x = f * w.x + b * u_rad_s2[i];
            w.p = f * w.p * f.transpose() + q;
        }
    }

    /// Corrects both wheels by the encoder reading `angle_rad` (count·q).
    pub(crate) fn update(&mut self, angle_rad: &Vector2<f64>) {
        let h = RowVector3::new(1.0, 0.0, 0.0);
        for (i, w) in self.wheels.iter_mut().enumerate() {
            let z = angle_rad[i] + self.half_count_rad;
            let ph = w.p.column(ANGLE).into_owned();
            let s = ph[ANGLE] + self.angle_var_rad2;
            let k = ph / s;
            w.x += k * (z - (h * w.x)[0]);
            w.p -= k * ph.transpose();
            w.p = 0.5 * (w.p + w.p.transpose());
        }
    }

    pub(crate) fn estimate(&self) -> WheelEstimate {
        let [r, l] = &self.wheels;
        WheelEstimate {
            angle_rad: Vector2::new(r.x[ANGLE], l.x[ANGLE]),
            speed_rad_s: Vector2::new(r.x[SPEED], l.x[SPEED]),
            speed_var: Vector2::new(r.p[(SPEED, SPEED)], l.p[(SPEED, SPEED)]),
        }
    }

    pub(crate) fn reset(&mut self) {
        self.started = false;
    }

    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        for w in &mut self.wheels {
            w.x.iter_mut().for_each(&mut *f);
            w.p.iter_mut().for_each(&mut *f);
        }
        let mut started = f64::from(u8::from(self.started));
        f(&mut started);
        self.started = started != 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_a_commanded_acceleration_without_lag_and_smooths_the_count() {
        let q = std::f64::consts::TAU / 4096.0;
        let mut f = WheelFilter::new(q, 1.0, 1.0, 10.0);
        f.start(&Vector2::zeros(), &Vector2::zeros());
        let dt = 1e-3;
        let acc = 2.0; // rad/s², known to the filter as its input
        let mut worst: f64 = 0.0;
        for k in 1..=3000 {
            let t = k as f64 * dt;
            let phi = 0.5 * acc * t * t;
            f.predict(&Vector2::repeat(acc), dt);
            f.update(&Vector2::repeat((phi / q).floor() * q));
            if t > 1.0 {
                worst = worst.max((f.estimate().speed_rad_s[0] - acc * t).abs());
            }
        }
        // Δφ/dt of the count would be off by up to q/dt = 1.5 rad/s.
        assert!(worst < 0.05, "speed error {worst} rad/s");
    }
}
