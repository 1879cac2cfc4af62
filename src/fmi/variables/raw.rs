//! The raw sensor readings as FMU variables: the robot's outputs and the controller's inputs
//! of the same names, in one layout, so the two sides cannot disagree.
//!
//! Each kind of reading (the encoders with the drives' speed estimates, the gyro, the
//! localization pose) is the latest one taken, with the time stamp it was taken at (the pose:
//! the instant it was *measured*, before its latency). An FMU variable always holds a value,
//! so "no reading of this kind yet" (a pose before the first one has arrived) is a stamp
//! before the instance's start time: the robot shows start − [`NO_READING_BEFORE_S`], and the
//! controller takes any stamp before its start time as no reading. Between two samples the
//! values and stamps stay; the controller's [`FrameAssembler`](crate::sensors::FrameAssembler)
//! takes a reading as new when its stamp is later than the last one of its kind, which gives
//! back the frames the robot's sensors delivered.

use nalgebra::Vector2;

use crate::model::{Measurement, Pose};
use crate::sensors::{EncoderSample, GyroSample, LatestSamples, PoseSample};

/// The index of the right encoder's angle \[rad\].
pub const ENCODER_ANGLE_R: usize = 0;
/// The index of the left encoder's angle \[rad\].
pub const ENCODER_ANGLE_L: usize = 1;
/// The index of the right encoder's speed [rad/s].
pub const ENCODER_SPEED_R: usize = 2;
/// The index of the left encoder's speed [rad/s].
pub const ENCODER_SPEED_L: usize = 3;
/// The index of the encoders' stamp \[s\].
pub const ENCODER_T: usize = 4;
/// The index of the gyro's yaw rate [rad/s].
pub const GYRO_YAW_RATE: usize = 5;
/// The index of the gyro's stamp \[s\].
pub const GYRO_T: usize = 6;
/// The index of the pose's x \[m\].
pub const POSE_X: usize = 7;
/// The index of the pose's y \[m\].
pub const POSE_Y: usize = 8;
/// The index of the pose's θ \[rad\].
pub const POSE_THETA: usize = 9;
/// The index of the pose's stamp (when measured) \[s\].
pub const POSE_T: usize = 10;
/// How many there are.
pub const COUNT: usize = 11;

/// The variables' names, in layout order (both models' tables use them).
pub const NAMES: [&str; COUNT] = [
    "encoder_angle_R",
    "encoder_angle_L",
    "encoder_speed_R",
    "encoder_speed_L",
    "encoder_t",
    "gyro_yaw_rate",
    "gyro_t",
    "pose_x",
    "pose_y",
    "pose_theta",
    "pose_t",
];

/// The time stamps' positions.
pub const STAMPS: [usize; 3] = [ENCODER_T, GYRO_T, POSE_T];

/// Before the first reading of a kind, the robot stamps it this long before its start time \[s\].
pub const NO_READING_BEFORE_S: f64 = 1.0;

/// A stamp within this of the controller's time is not in the future (the two clocks are
/// the same sums, so in a co-simulation they agree to the bit) \[s\].
pub const STAMP_TOLERANCE_S: f64 = 1e-9;

/// The values of `latest` in layout order; a kind not yet read shows zeros stamped
/// `start_s − NO_READING_BEFORE_S`.
pub fn to_values(latest: &LatestSamples, start_s: f64) -> [f64; COUNT] {
    let none_s = start_s - NO_READING_BEFORE_S;
    let mut v = [0.0; COUNT];
    v[ENCODER_T] = none_s;
    v[GYRO_T] = none_s;
    v[POSE_T] = none_s;
    if let Some(e) = &latest.encoders {
        v[ENCODER_ANGLE_R] = e.angle_rad[0];
        v[ENCODER_ANGLE_L] = e.angle_rad[1];
        v[ENCODER_SPEED_R] = e.speed_rad_s[0];
        v[ENCODER_SPEED_L] = e.speed_rad_s[1];
        v[ENCODER_T] = e.t_s;
    }
    if let Some(g) = &latest.gyro {
        v[GYRO_YAW_RATE] = g.yaw_rate_rad_s;
        v[GYRO_T] = g.t_s;
    }
    if let Some(p) = &latest.pose {
        v[POSE_X] = p.pose.x_m;
        v[POSE_Y] = p.pose.y_m;
        v[POSE_THETA] = p.pose.theta_rad;
        v[POSE_T] = p.measured_at_s;
    }
    v
}

/// The latest readings `v` (layout order, at least [`COUNT`] values) stand for, for an
/// instance started at `start_s`: a kind stamped before it has no reading yet.
pub fn from_values(v: &[f64], start_s: f64) -> LatestSamples {
    let read = |stamp_s: f64| stamp_s >= start_s - STAMP_TOLERANCE_S;
    LatestSamples {
        encoders: read(v[ENCODER_T]).then(|| EncoderSample {
            t_s: v[ENCODER_T],
            angle_rad: Vector2::new(v[ENCODER_ANGLE_R], v[ENCODER_ANGLE_L]),
            speed_rad_s: Vector2::new(v[ENCODER_SPEED_R], v[ENCODER_SPEED_L]),
        }),
        gyro: read(v[GYRO_T]).then(|| GyroSample {
            t_s: v[GYRO_T],
            yaw_rate_rad_s: v[GYRO_YAW_RATE],
        }),
        pose: read(v[POSE_T]).then(|| PoseSample {
            measured_at_s: v[POSE_T],
            pose: Pose {
                x_m: v[POSE_X],
                y_m: v[POSE_Y],
                theta_rad: v[POSE_THETA],
            },
        }),
    }
}

/// The values a robot without sensor models shows for the plant reading `m`: every reading
/// exact, taken now (what [`Sensors::exact`](crate::sensors::Sensors::exact) delivers).
pub fn exact_values(m: &Measurement) -> [f64; COUNT] {
    let mut exact = crate::sensors::Sensors::exact();
    let mut latest = LatestSamples::default();
    latest.update(&exact.sample(m));
    to_values(&latest, m.t_s)
}

/// The number of [`latest_words`] (presence flag and values of each kind).
pub const LATEST_WORDS: usize = 6 + 3 + 5;

/// `latest` as numbers for an FMU state: each kind as a presence flag (0, 1) and its values.
pub fn latest_words(latest: &LatestSamples) -> [f64; LATEST_WORDS] {
    let flag = |b: bool| f64::from(u8::from(b));
    let e = latest.encoders.unwrap_or(EncoderSample {
        t_s: 0.0,
        angle_rad: Vector2::zeros(),
        speed_rad_s: Vector2::zeros(),
    });
    let g = latest.gyro.unwrap_or(GyroSample {
        t_s: 0.0,
        yaw_rate_rad_s: 0.0,
    });
    let p = latest.pose.unwrap_or(PoseSample {
        measured_at_s: 0.0,
        pose: Pose::default(),
    });
    [
        flag(latest.encoders.is_some()),
        e.t_s,
        e.angle_rad[0],
        e.angle_rad[1],
        e.speed_rad_s[0],
        e.speed_rad_s[1],
        flag(latest.gyro.is_some()),
        g.t_s,
        g.yaw_rate_rad_s,
        flag(latest.pose.is_some()),
        p.measured_at_s,
        p.pose.x_m,
        p.pose.y_m,
        p.pose.theta_rad,
    ]
}

/// What [`latest_words`] wrote; None if a flag is neither 0 nor 1.
pub fn latest_from_words(w: &[f64; LATEST_WORDS]) -> Option<LatestSamples> {
    let present = |flag: f64| match flag {
        0.0 => Some(false),
        1.0 => Some(true),
        _ => None,
    };
    Some(LatestSamples {
        encoders: present(w[0])?.then(|| EncoderSample {
            t_s: w[1],
            angle_rad: Vector2::new(w[2], w[3]),
            speed_rad_s: Vector2::new(w[4], w[5]),
        }),
        gyro: present(w[6])?.then(|| GyroSample {
            t_s: w[7],
            yaw_rate_rad_s: w[8],
        }),
        pose: present(w[9])?.then(|| PoseSample {
            measured_at_s: w[10],
            pose: Pose {
                x_m: w[11],
                y_m: w[12],
                theta_rad: w[13],
            },
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn some_latest() -> LatestSamples {
        LatestSamples {
            encoders: Some(EncoderSample {
                t_s: 0.25,
                angle_rad: Vector2::new(1.5, -2.5),
                speed_rad_s: Vector2::new(3.0, 4.0),
            }),
            gyro: None,
            pose: Some(PoseSample {
                measured_at_s: 0.24,
                pose: Pose {
                    x_m: -4.0,
                    y_m: 0.5,
                    theta_rad: 3.0,
                },
            }),
        }
    }

    #[test]
    fn values_and_words_give_back_the_same_readings() {
        let latest = some_latest();
        let v = to_values(&latest, 0.0);
        assert_eq!(v[GYRO_T], -NO_READING_BEFORE_S);
        assert_eq!(from_values(&v, 0.0), latest);
        assert_eq!(latest_from_words(&latest_words(&latest)), Some(latest));
        let mut bad = latest_words(&latest);
        bad[6] = 0.5;
        assert_eq!(latest_from_words(&bad), None);
    }

    #[test]
    fn a_stamp_before_the_start_is_no_reading_yet() {
        let v = to_values(&some_latest(), 0.0);
        // An instance started at 0.245 s has not read the pose measured at 0.24 s.
        let later = from_values(&v, 0.245);
        assert!(later.pose.is_none() && later.encoders.is_some());
    }
}
