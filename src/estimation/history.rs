//! The filter's recent past, for poses that arrive late: every control instant's inputs
//! (odometry, the gyro reading, the poses applied there) and the posterior after them. A pose
//! stamped t_m is applied at the instant it was measured and the instants since are filtered
//! again from their stored inputs: the state-history method of ROS `robot_localization`
//! (Moore & Stouch 2014, `smooth_lagged_data`), exact for a linear filter and for the EKF up
//! to its relinearization.

use nalgebra::{Vector2, Vector3};

use super::pose::{Covariance, State};
use crate::model::Pose;

/// What one control instant brought and what the filter made of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    pub(crate) t_s: f64,
    /// The wheels' speed over the period that ends here [rad/s] and its variance.
    pub(crate) odometry_rad_s: Vector2<f64>,
    pub(crate) odometry_var: Vector2<f64>,
    /// The wheels' speed at this instant [rad/s] and its variance (the gyro's model).
    pub(crate) speed_rad_s: Vector2<f64>,
    pub(crate) speed_var: Vector2<f64>,
    /// The gyro reading taken here and its variance, if one was.
    pub(crate) gyro: Option<(f64, f64)>,
    /// The pose measured here (applied here, however late it arrived) and its variances.
    pub(crate) pose: Option<(Pose, Vector3<f64>)>,
    /// The posterior after everything above (meaningful once the filter has started).
    pub(crate) x: State,
    pub(crate) p: Covariance,
}

impl Entry {
    pub(crate) fn empty() -> Entry {
        Entry {
            t_s: 0.0,
            odometry_rad_s: Vector2::new(0.0, 0.0),
            odometry_var: Vector2::new(0.0, 0.0),
            speed_rad_s: Vector2::new(0.0, 0.0),
            speed_var: Vector2::new(0.0, 0.0),
            gyro: None,
            pose: None,
            x: State::zeros(),
            p: Covariance::zeros(),
        }
    }
}

/// A ring of the last `capacity` entries (never grown after construction).
#[derive(Debug, PartialEq)]
pub(crate) struct History {
    entries: Vec<Entry>,
    /// Entries pushed since the start (the newest is `count − 1`).
    count: usize,
}

impl Clone for History {
    fn clone(&self) -> History {
        History {
            entries: self.entries.clone(),
            count: self.count,
        }
    }

    /// Copies into the ring this one already has: no allocation when both have the same
    /// capacity (two copies of one estimator), which a face that keeps a pending copy of
    /// the estimator relies on.
    fn clone_from(&mut self, source: &History) {
        self.entries.clone_from(&source.entries);
        self.count = source.count;
    }
}

impl History {
    pub(crate) fn new(capacity: usize) -> History {
        History {
            entries: vec![Entry::empty(); capacity.max(1)],
            count: 0,
        }
    }

    pub(crate) fn push(&mut self, entry: Entry) {
        let slot = self.count % self.entries.len();
        self.entries[slot] = entry;
        self.count += 1;
    }

    /// Entries held (at most the capacity).
    pub(crate) fn len(&self) -> usize {
        self.count.min(self.entries.len())
    }

    /// The `age`-th newest entry (0: the newest); `age < len()`.
    pub(crate) fn back(&self, age: usize) -> &Entry {
        &self.entries[(self.count - 1 - age) % self.entries.len()]
    }

    pub(crate) fn back_mut(&mut self, age: usize) -> &mut Entry {
        let n = self.entries.len();
        &mut self.entries[(self.count - 1 - age) % n]
    }

    /// The age of the newest entry at or before `t_s`, if the history reaches back that far.
    pub(crate) fn age_of(&self, t_s: f64) -> Option<usize> {
        (0..self.len()).find(|&age| self.back(age).t_s <= t_s + 1e-9)
    }

    pub(crate) fn clear(&mut self) {
        self.count = 0;
    }

    pub(crate) fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        let mut count = self.count as f64;
        f(&mut count);
        self.count = count as usize;
        for e in &mut self.entries {
            f(&mut e.t_s);
            e.odometry_rad_s.iter_mut().for_each(&mut *f);
            e.odometry_var.iter_mut().for_each(&mut *f);
            e.speed_rad_s.iter_mut().for_each(&mut *f);
            e.speed_var.iter_mut().for_each(&mut *f);
            visit_option(&mut e.gyro, f, |g, f| {
                f(&mut g.0);
                f(&mut g.1);
            });
            visit_option(&mut e.pose, f, |(pose, var), f| {
                f(&mut pose.x_m);
                f(&mut pose.y_m);
                f(&mut pose.theta_rad);
                var.iter_mut().for_each(f);
            });
            e.x.iter_mut().for_each(&mut *f);
            e.p.iter_mut().for_each(&mut *f);
        }
    }
}

/// Visits an optional value as a presence flag (0 or 1) and its numbers (zeros when absent).
fn visit_option<T: Copy + Default>(
    value: &mut Option<T>,
    f: &mut dyn FnMut(&mut f64),
    inner: impl Fn(&mut T, &mut dyn FnMut(&mut f64)),
) {
    let mut flag = f64::from(u8::from(value.is_some()));
    let mut v = value.unwrap_or_default();
    f(&mut flag);
    inner(&mut v, f);
    *value = (flag != 0.0).then_some(v);
}
