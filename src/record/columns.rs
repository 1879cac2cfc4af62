//! The time series of a run, declared once: each column's name (its unit in the name), the
//! topic it is grouped under in the telemetry, and how it is read from a [`Sample`]. The CSV
//! and the MCAP telemetry are both written from this table, so they cannot disagree.

use super::sample::Sample;

/// One cell of the time series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Cell {
    /// A number, printed as it is (NaN as `NaN`).
    Value(f64),
    /// No value at this instant (an empty CSV cell, a field left out of a message).
    Blank,
}

impl Cell {
    /// A number that is blank where it is NaN (a quantity that does not exist for this law or
    /// instant).
    fn or_blank(v: f64) -> Cell {
        if v.is_nan() {
            Cell::Blank
        } else {
            Cell::Value(v)
        }
    }

    fn opt(v: Option<f64>) -> Cell {
        v.map_or(Cell::Blank, Cell::Value)
    }

    fn flag(b: bool) -> Cell {
        Cell::Value(f64::from(u8::from(b)))
    }

    /// The value, if there is one.
    pub(crate) fn value(self) -> Option<f64> {
        match self {
            Cell::Value(v) => Some(v),
            Cell::Blank => None,
        }
    }
}

/// What a column is about: its telemetry topic (`/tracking`, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Topic {
    /// The true pose of M (also drawn as a pose).
    Robot,
    /// The target D and the law's errors.
    Tracking,
    /// The law's command and what the actuators deliver.
    Torque,
    /// The wheels' speeds.
    Wheels,
    /// The network and the adapted gains.
    Learning,
    /// The estimator beside the truth.
    Estimator,
    /// The sensor readings that arrived at the instant.
    Sensors,
}

impl Topic {
    pub(crate) const ALL: [Topic; 7] = [
        Topic::Robot,
        Topic::Tracking,
        Topic::Torque,
        Topic::Wheels,
        Topic::Learning,
        Topic::Estimator,
        Topic::Sensors,
    ];

    /// The channel's topic name.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Topic::Robot => "/robot",
            Topic::Tracking => "/tracking",
            Topic::Torque => "/torque",
            Topic::Wheels => "/wheels",
            Topic::Learning => "/learning",
            Topic::Estimator => "/estimator",
            Topic::Sensors => "/sensors",
        }
    }
}

/// One column of the time series.
pub(crate) struct Column {
    /// The CSV header's name, unit included (`e1_m`).
    pub(crate) name: &'static str,
    pub(crate) topic: Topic,
    pub(crate) read: fn(&Sample) -> Cell,
}

const fn col(name: &'static str, topic: Topic, read: fn(&Sample) -> Cell) -> Column {
    Column { name, topic, read }
}

use Cell as C;
use Topic as T;

/// The columns every run has (the time `t_s` first).
pub(crate) const BASE: &[Column] = &[
    col("t_s", T::Robot, |s| C::Value(s.t_s)),
    col("x_m", T::Robot, |s| C::Value(s.pose.x_m)),
    col("y_m", T::Robot, |s| C::Value(s.pose.y_m)),
    col("theta_rad", T::Robot, |s| C::Value(s.pose.theta_rad)),
    col("x_d_m", T::Tracking, |s| C::Value(s.target_m[0])),
    col("y_d_m", T::Tracking, |s| C::Value(s.target_m[1])),
    col("e1_m", T::Tracking, |s| C::Value(s.e_m[0])),
    col("e2_m", T::Tracking, |s| C::Value(s.e_m[1])),
    col("s1_rad_s", T::Tracking, |s| C::Value(s.s_rad_s[0])),
    col("s2_rad_s", T::Tracking, |s| C::Value(s.s_rad_s[1])),
    col("tau_r_nm", T::Torque, |s| C::Value(s.torque_nm[0])),
    col("tau_l_nm", T::Torque, |s| C::Value(s.torque_nm[1])),
    col("tau_r_applied_nm", T::Torque, |s| {
        C::Value(s.applied_torque_nm[0])
    }),
    col("tau_l_applied_nm", T::Torque, |s| {
        C::Value(s.applied_torque_nm[1])
    }),
    col("phi_dot_r_rad_s", T::Wheels, |s| {
        C::Value(s.wheel_speed_rad_s[0])
    }),
    col("phi_dot_l_rad_s", T::Wheels, |s| {
        C::Value(s.wheel_speed_rad_s[1])
    }),
    col("f_hat_1", T::Learning, |s| C::or_blank(s.f_hat[0])),
    col("f_hat_2", T::Learning, |s| C::or_blank(s.f_hat[1])),
    col("f_true_1", T::Learning, |s| C::or_blank(s.f_true[0])),
    col("f_true_2", T::Learning, |s| C::or_blank(s.f_true[1])),
    col("f_tau_d_1", T::Learning, |s| {
        C::or_blank(s.f_disturbance[0])
    }),
    col("f_tau_d_2", T::Learning, |s| {
        C::or_blank(s.f_disturbance[1])
    }),
    col("gamma_hat_m_s", T::Learning, |s| {
        C::opt(s.adaptation.gamma_hat_m_s)
    }),
    col("upsilon_hat_nm", T::Learning, |s| {
        C::opt(s.adaptation.upsilon_hat_nm)
    }),
    col("saturated", T::Torque, |s| C::flag(s.saturated)),
    col("at_bound", T::Learning, |s| C::flag(s.adaptation.at_bound)),
];

/// An estimator column: blank before the estimator started (and where NaN).
macro_rules! est {
    ($name:literal, |$e:ident| $v:expr) => {
        col($name, T::Estimator, |s| {
            s.estimate.as_ref().map_or(C::Blank, |$e| C::or_blank($v))
        })
    };
}

/// The estimator's columns, after the base ones, in runs with an estimator.
pub(crate) const ESTIMATE: &[Column] = &[
    est!("est_x_m", |e| e.pose.x_m),
    est!("est_y_m", |e| e.pose.y_m),
    est!("est_theta_rad", |e| e.pose.theta_rad),
    est!("est_phi_dot_r_rad_s", |e| e.wheel_speed_rad_s[0]),
    est!("est_phi_dot_l_rad_s", |e| e.wheel_speed_rad_s[1]),
    est!("est_slip_r_m_s", |e| e.slip_m_s[0]),
    est!("est_slip_l_m_s", |e| e.slip_m_s[1]),
    est!("est_slip_lateral_m_s", |e| e.slip_m_s[2]),
    est!("slip_r_m_s", |e| e.true_slip_m_s[0]),
    est!("slip_l_m_s", |e| e.true_slip_m_s[1]),
    est!("slip_lateral_m_s", |e| e.true_slip_m_s[2]),
    est!("est_gyro_bias_rad_s", |e| e.gyro_bias_rad_s),
    est!("gyro_bias_rad_s", |e| e.true_gyro_bias_rad_s),
    est!("std_x_m", |e| e.std.pose[0]),
    est!("std_y_m", |e| e.std.pose[1]),
    est!("std_theta_rad", |e| e.std.pose[2]),
    est!("std_slip_r_m_s", |e| e.std.slip_m_s[0]),
    est!("std_slip_l_m_s", |e| e.std.slip_m_s[1]),
    est!("std_slip_lateral_m_s", |e| e.std.slip_m_s[2]),
    est!("std_gyro_bias_rad_s", |e| e.std.gyro_bias_rad_s),
    est!("std_phi_dot_r_rad_s", |e| e.std.wheel_speed_rad_s[0]),
    est!("std_phi_dot_l_rad_s", |e| e.std.wheel_speed_rad_s[1]),
    est!("nees", |e| e.nees),
];

/// A sensor column: blank where that kind of reading did not arrive at the instant.
macro_rules! frame {
    ($name:literal, $kind:ident, |$r:ident| $v:expr) => {
        col($name, T::Sensors, |s| {
            s.frame
                .as_ref()
                .and_then(|f| f.$kind.as_ref())
                .map_or(C::Blank, |$r| C::Value($v))
        })
    };
}

/// The sensor frame's columns, after the estimator's: the estimator's input, with the command
/// of the previous row (held over the period since).
pub(crate) const FRAME: &[Column] = &[
    frame!("enc_t_s", encoders, |e| e.t_s),
    frame!("enc_angle_r_rad", encoders, |e| e.angle_rad[0]),
    frame!("enc_angle_l_rad", encoders, |e| e.angle_rad[1]),
    frame!("enc_speed_r_rad_s", encoders, |e| e.speed_rad_s[0]),
    frame!("enc_speed_l_rad_s", encoders, |e| e.speed_rad_s[1]),
    frame!("gyro_t_s", gyro, |g| g.t_s),
    frame!("gyro_rad_s", gyro, |g| g.yaw_rate_rad_s),
    frame!("pose_measured_at_s", pose, |p| p.measured_at_s),
    frame!("pose_x_m", pose, |p| p.pose.x_m),
    frame!("pose_y_m", pose, |p| p.pose.y_m),
    frame!("pose_theta_rad", pose, |p| p.pose.theta_rad),
];

/// The columns of `samples`: the base ones, and the estimator's and the sensors' when an
/// estimator ran.
pub(crate) fn of(samples: &[Sample]) -> impl Iterator<Item = &'static Column> + Clone {
    with(samples.iter().any(|s| s.estimate.is_some()))
}

/// The base columns, and the estimator's and the sensors' when `estimated`.
pub(crate) fn with(estimated: bool) -> impl Iterator<Item = &'static Column> + Clone {
    let extra: &[&[Column]] = if estimated { &[ESTIMATE, FRAME] } else { &[] };
    BASE.iter().chain(extra.iter().flat_map(|c| c.iter()))
}
