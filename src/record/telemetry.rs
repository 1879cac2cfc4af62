//! A run as telemetry: every column of the time series (`record::columns`) on the channel of its
//! topic, one message per control instant, and the poses (true, target, estimate) and the
//! robot's frame as Foxglove's 3-D panel draws them; with the layout that shows them.

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use super::columns::{self, Column, Topic};
use super::sample::Sample;
use crate::telemetry::{
    Channel, FRAME_TRANSFORM, Fields, Layout, POSE_IN_FRAME, Plot, Pose2d, TelemetryError,
    TelemetryWriter, frame_transform, numbers_schema, pose_in_frame,
};

/// The world frame the poses are in, and the robot's frame (M, turned by θ).
const WORLD: &str = "world";
const ROBOT: &str = "robot";

const ROBOT_POSE: &str = "/robot/pose";
const TARGET_POSE: &str = "/target/pose";
const ESTIMATE_POSE: &str = "/estimator/pose";
const TF: &str = "/tf";

/// How often telemetry keeps a control instant: a rate \[Hz\], positive (whatever the rate,
/// the gateway also keeps every change of its state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TelemetryRate {
    rate_hz: f64,
}

/// A telemetry rate that is not a positive number.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("telemetry rate {0} Hz: a positive rate")]
pub struct BadTelemetryRate(pub f64);

impl TelemetryRate {
    /// `rate_hz` \[Hz\], if positive (infinite: every control instant).
    pub fn hz(rate_hz: f64) -> Result<TelemetryRate, BadTelemetryRate> {
        if rate_hz > 0.0 && !rate_hz.is_nan() {
            Ok(TelemetryRate { rate_hz })
        } else {
            Err(BadTelemetryRate(rate_hz))
        }
    }

    /// Which control instants it keeps with a control period `control_period_s`: every one at
    /// or above the control rate, else every n-th, n the nearest whole number (≥ 1).
    pub fn every(self, control_period_s: f64) -> usize {
        let n = (1.0 / (self.rate_hz * control_period_s)).round();
        if n.is_finite() {
            n.max(1.0) as usize
        } else {
            1
        }
    }
}

/// What a telemetry file holds: messages per topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TelemetrySummary {
    /// Each topic's name and how many messages it holds.
    pub topics: Vec<(&'static str, u64)>,
}

/// The topics of the series that have columns, with them.
fn topics(estimated: bool) -> Vec<(Topic, Vec<&'static Column>)> {
    let all: Vec<&'static Column> = columns::with(estimated).collect();
    Topic::ALL
        .iter()
        .map(|&t| {
            (
                t,
                all.iter()
                    .copied()
                    .filter(|c| c.topic == t)
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, cs)| !cs.is_empty())
        .collect()
}

/// A run's time as a message's log time [ns]: rounded to the nanosecond; a time before 0
/// (none in a run) as 0.
pub(crate) fn ns(t_s: f64) -> u64 {
    (t_s * 1e9).round().max(0.0) as u64
}

/// Writes a run's samples (a simulation's, or the steps a CAN gateway ran) as MCAP to `out`: the
/// instants whose index is a multiple of `every` (1: all; a 60 s run at 1 kHz is about 200 MB
/// of JSON at every instant).
pub fn write_telemetry<W: Write + Seek>(
    samples: &[Sample],
    out: W,
    every: usize,
) -> Result<TelemetrySummary, TelemetryError> {
    let mut w = TelemetryWriter::new(out)?;
    let names = write_samples(&mut w, samples, every)?;
    summary(names, w)
}

/// Finishes `w`, whose channels were declared in the order of `names`.
pub(crate) fn summary<W: Write + Seek>(
    names: Vec<&'static str>,
    w: TelemetryWriter<W>,
) -> Result<TelemetrySummary, TelemetryError> {
    let counts = w.finish()?;
    Ok(TelemetrySummary {
        topics: names.into_iter().zip(counts.into_values()).collect(),
    })
}

/// Declares the channels of `samples`' topics on `w` and writes every `every`-th instant;
/// the topics, in the order their channels were declared.
pub(crate) fn write_samples<W: Write + Seek>(
    w: &mut TelemetryWriter<W>,
    samples: &[Sample],
    every: usize,
) -> Result<Vec<&'static str>, TelemetryError> {
    let estimated = samples.iter().any(|s| s.estimate.is_some());
    let mut channels = SampleChannels::declare(w, estimated, every)?;
    for s in samples {
        channels.push(w, s)?;
    }
    channels.finish(w)
}

/// The channels of a run's samples in a telemetry file, written an instant at a time as the run
/// goes: every `every`-th instant. The target's heading is the direction it moves in, toward
/// the next instant: an instant is written when the next one arrives, the last at `finish`.
pub(crate) struct SampleChannels {
    /// The time series' topics, each with its columns.
    series: Vec<(Channel, Vec<&'static Column>)>,
    robot: Channel,
    target: Channel,
    estimate: Option<Channel>,
    tf: Channel,
    /// The topics, in the order their channels were declared.
    names: Vec<&'static str>,
    every: usize,
    /// Instants pushed so far.
    pushed: usize,
    /// The kept instant waiting for the next (for the target's heading).
    pending: Option<Sample>,
    /// The target's latest heading (kept while it stands still).
    heading_d_rad: f64,
}

impl SampleChannels {
    /// Declares the channels on `w`: the estimator's and the sensors' too when `estimated`.
    pub(crate) fn declare<W: Write + Seek>(
        w: &mut TelemetryWriter<W>,
        estimated: bool,
        every: usize,
    ) -> Result<SampleChannels, TelemetryError> {
        let mut series = Vec::new();
        let mut names = Vec::new();
        for (topic, cols) in topics(estimated) {
            let fields =
                std::iter::once("t_s").chain(cols.iter().map(|c| c.name).filter(|&n| n != "t_s"));
            let schema = numbers_schema(&schema_name(topic), fields);
            series.push((w.channel(topic.name(), &schema_name(topic), &schema)?, cols));
            names.push(topic.name());
        }
        let mut pose = |topic| w.channel(topic, POSE_IN_FRAME.0, POSE_IN_FRAME.1);
        let robot = pose(ROBOT_POSE)?;
        let target = pose(TARGET_POSE)?;
        let estimate = if estimated {
            Some(pose(ESTIMATE_POSE)?)
        } else {
            None
        };
        let tf = w.channel(TF, FRAME_TRANSFORM.0, FRAME_TRANSFORM.1)?;
        names.extend([ROBOT_POSE, TARGET_POSE]);
        names.extend(estimate.map(|_| ESTIMATE_POSE));
        names.push(TF);
        Ok(SampleChannels {
            series,
            robot,
            target,
            estimate,
            tf,
            names,
            every: every.max(1),
            pushed: 0,
            pending: None,
            heading_d_rad: 0.0,
        })
    }

    /// The run's next instant.
    pub(crate) fn push<W: Write + Seek>(
        &mut self,
        w: &mut TelemetryWriter<W>,
        s: &Sample,
    ) -> Result<(), TelemetryError> {
        if let Some(kept) = self.pending.take() {
            self.write(w, &kept, Some(s))?;
        }
        if self.pushed.is_multiple_of(self.every) {
            self.pending = Some(*s);
        }
        self.pushed += 1;
        Ok(())
    }

    /// Writes the last kept instant; the topics, in the order their channels were declared.
    pub(crate) fn finish<W: Write + Seek>(
        mut self,
        w: &mut TelemetryWriter<W>,
    ) -> Result<Vec<&'static str>, TelemetryError> {
        if let Some(kept) = self.pending.take() {
            self.write(w, &kept, None)?;
        }
        Ok(self.names)
    }

    /// The messages of instant `s`, `next` the one after it (none at the end).
    fn write<W: Write + Seek>(
        &mut self,
        w: &mut TelemetryWriter<W>,
        s: &Sample,
        next: Option<&Sample>,
    ) -> Result<(), TelemetryError> {
        let t = ns(s.t_s);
        for (channel, cols) in &self.series {
            w.write(*channel, t, |out| {
                let mut f = Fields::begin(out);
                f.number("t_s", Some(s.t_s));
                for c in cols.iter().filter(|c| c.name != "t_s") {
                    f.number(c.name, (c.read)(s).value());
                }
                f.end();
            })?;
        }
        let m = Pose2d {
            x_m: s.pose.x_m,
            y_m: s.pose.y_m,
            heading_rad: s.pose.theta_rad,
        };
        w.write(self.robot, t, |out| pose_in_frame(out, t, WORLD, m))?;
        w.write(self.tf, t, |out| frame_transform(out, t, WORLD, ROBOT, m))?;
        if let Some(next) = next {
            let d = next.target_m - s.target_m;
            if d.norm() > 0.0 {
                self.heading_d_rad = d[1].atan2(d[0]);
            }
        }
        let d = Pose2d {
            x_m: s.target_m[0],
            y_m: s.target_m[1],
            heading_rad: self.heading_d_rad,
        };
        w.write(self.target, t, |out| pose_in_frame(out, t, WORLD, d))?;
        if let (Some(channel), Some(e)) = (self.estimate, &s.estimate) {
            let p = Pose2d {
                x_m: e.pose.x_m,
                y_m: e.pose.y_m,
                heading_rad: e.pose.theta_rad,
            };
            w.write(channel, t, |out| pose_in_frame(out, t, WORLD, p))?;
        }
        Ok(())
    }
}

fn schema_name(topic: Topic) -> String {
    format!("wmr{}", topic.name().replace('/', "."))
}

/// The Foxglove layout for the telemetry of `samples`: the poses in the 3-D panel, following
/// the robot; plots of the errors, the torques, the wheel speeds and (with an estimator) its
/// pose error.
pub fn telemetry_layout(samples: &[Sample]) -> Layout {
    layout(samples.iter().any(|s| s.estimate.is_some()))
}

/// The Foxglove layout of a run's telemetry, with the estimator's plot when `estimated`.
pub(crate) fn layout(estimated: bool) -> Layout {
    let path = |topic: Topic, field: &str| format!("{}.{field}", topic.name());
    let mut plots = vec![
        Plot {
            title: "tracking error e [m]".into(),
            paths: vec![path(Topic::Tracking, "e1_m"), path(Topic::Tracking, "e2_m")],
        },
        Plot {
            title: "torque [N·m]".into(),
            paths: vec![
                path(Topic::Torque, "tau_r_nm"),
                path(Topic::Torque, "tau_l_nm"),
            ],
        },
        Plot {
            title: "wheel speed [rad/s]".into(),
            paths: vec![
                path(Topic::Wheels, "phi_dot_r_rad_s"),
                path(Topic::Wheels, "phi_dot_l_rad_s"),
            ],
        },
    ];
    if estimated {
        plots.push(Plot {
            title: "slip: estimate and truth [m/s]".into(),
            paths: [
                "est_slip_r_m_s",
                "slip_r_m_s",
                "est_slip_lateral_m_s",
                "slip_lateral_m_s",
            ]
            .iter()
            .map(|f| path(Topic::Estimator, f))
            .collect(),
        });
    }
    let mut scene_topics = vec![
        TF.to_string(),
        ROBOT_POSE.to_string(),
        TARGET_POSE.to_string(),
    ];
    if estimated {
        scene_topics.push(ESTIMATE_POSE.to_string());
    }
    Layout {
        scene_topics,
        follow_frame: ROBOT.into(),
        plots,
    }
}

/// Writing a telemetry file or its layout failed.
#[derive(Debug, thiserror::Error)]
pub enum TelemetryFileError {
    /// The file could not be written.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The telemetry could not be encoded.
    #[error("cannot write `{path}`: {source}")]
    Telemetry {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: TelemetryError,
    },
    /// The thread writing a streamed telemetry file stopped without finishing it.
    #[error("cannot write `{path}`: its writer thread stopped")]
    WriterStopped {
        /// The file it was writing.
        path: PathBuf,
    },
}

/// The telemetry of `samples` written to `mcap`, its Foxglove layout beside it
/// (`<stem>.layout.json`): what the file holds and the layout's path.
pub fn write_telemetry_file(
    samples: &[Sample],
    mcap: &Path,
    every: usize,
) -> Result<(TelemetrySummary, PathBuf), TelemetryFileError> {
    write_file(mcap, &telemetry_layout(samples), |w| {
        write_samples(w, samples, every)
    })
}

/// An MCAP file at `mcap` whose channels and messages `write` declares and writes (returning
/// the topics in the order it declared them), and `layout` beside it.
pub(crate) fn write_file(
    mcap: &Path,
    layout: &Layout,
    write: impl FnOnce(
        &mut TelemetryWriter<BufWriter<File>>,
    ) -> Result<Vec<&'static str>, TelemetryError>,
) -> Result<(TelemetrySummary, PathBuf), TelemetryFileError> {
    let mut file = TelemetryFile::create(mcap)?;
    let names = file.write(write)?;
    file.finish(names, layout)
}

/// A telemetry file being written, its path named in every error.
pub(crate) struct TelemetryFile {
    path: PathBuf,
    w: TelemetryWriter<BufWriter<File>>,
}

impl TelemetryFile {
    pub(crate) fn create(path: &Path) -> Result<TelemetryFile, TelemetryFileError> {
        let file = File::create(path).map_err(|source| TelemetryFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let w = TelemetryWriter::new(BufWriter::new(file)).map_err(|source| {
            TelemetryFileError::Telemetry {
                path: path.to_path_buf(),
                source,
            }
        })?;
        Ok(TelemetryFile {
            path: path.to_path_buf(),
            w,
        })
    }

    /// `f` on the file's writer: channels declared, messages written.
    pub(crate) fn write<T>(
        &mut self,
        f: impl FnOnce(&mut TelemetryWriter<BufWriter<File>>) -> Result<T, TelemetryError>,
    ) -> Result<T, TelemetryFileError> {
        f(&mut self.w).map_err(|source| TelemetryFileError::Telemetry {
            path: self.path.clone(),
            source,
        })
    }

    /// Finishes the file, whose channels were declared in the order of `names`, and writes
    /// `layout` beside it (`<stem>.layout.json`): what the file holds and the layout's path.
    pub(crate) fn finish(
        self,
        names: Vec<&'static str>,
        layout: &Layout,
    ) -> Result<(TelemetrySummary, PathBuf), TelemetryFileError> {
        let summary = summary(names, self.w).map_err(|source| TelemetryFileError::Telemetry {
            path: self.path.clone(),
            source,
        })?;
        let layout_path = self.path.with_extension("layout.json");
        // A JSON value always serializes.
        let json = serde_json::to_string_pretty(&layout.to_json()).unwrap_or_default();
        std::fs::write(&layout_path, json).map_err(|source| TelemetryFileError::Io {
            path: layout_path.clone(),
            source,
        })?;
        Ok((summary, layout_path))
    }
}

#[cfg(test)]
mod rate_tests {
    use super::*;

    #[test]
    fn a_rate_keeps_every_nth_control_instant() {
        let every = |hz: f64, dt_s: f64| TelemetryRate::hz(hz).unwrap().every(dt_s);
        assert_eq!(every(100.0, 1e-3), 10);
        assert_eq!(every(1000.0, 1e-3), 1);
        assert_eq!(every(5000.0, 1e-3), 1, "above the control rate: all");
        assert_eq!(every(300.0, 1e-3), 3, "the nearest whole number");
        assert_eq!(every(f64::INFINITY, 1e-3), 1);
        for bad in [0.0, -1.0, f64::NAN, f64::NEG_INFINITY] {
            assert!(TelemetryRate::hz(bad).is_err(), "{bad}");
        }
    }
}
