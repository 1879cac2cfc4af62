//! What a gateway run reports: counters, the rx → tx latency and tick lateness histograms, and
//! the figures of merit of the steps it ran, as one typed, serializable value.

use serde::Serialize;

use super::sensing::PoseFrameCounts;
use super::stops::StopCounts;
use super::target::TargetFrameCounts;
use crate::can::supervision::RejectCounts;
use crate::estimation::PoseCounters;
use crate::model::StreamDemand;
use crate::record::Figures;

/// What a streamed telemetry file got.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct TelemetryCounts {
    /// Messages in the file, all topics.
    pub messages: u64,
    /// Steps and cycles the control loop could not hand the writer (its queue full).
    pub dropped: u64,
}

/// A fixed histogram in µs (0..=99 999 µs; larger values go to the last bin); `add` does not
/// allocate.
pub struct Histogram {
    bins: Box<[u32; 100_000]>,
    n: u64,
    max: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            bins: Box::new([0; 100_000]),
            n: 0,
            max: 0,
        }
    }
}

/// Quantiles of a histogram \[µs\].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Quantiles {
    /// How many values.
    pub n: u64,
    /// The median \[µs\].
    pub p50_us: u64,
    /// The 99th percentile \[µs\].
    pub p99_us: u64,
    /// The 99.9th percentile \[µs\].
    pub p999_us: u64,
    /// The largest \[µs\].
    pub max_us: u64,
}

impl Histogram {
    /// Counts one value `us` \[µs\] (beyond 0.1 s in the last bin).
    pub fn add(&mut self, us: u64) {
        if let Some(b) = self.bins.get_mut((us as usize).min(99_999)) {
            *b = b.saturating_add(1);
        }
        self.n += 1;
        self.max = self.max.max(us);
    }

    /// The `q` quantile \[µs\] (the bin's lower edge; the largest value beyond the bins).
    pub fn quantile(&self, q: f64) -> u64 {
        let target = ((self.n as f64) * q).ceil().max(1.0) as u64;
        let mut acc = 0u64;
        for (i, &c) in self.bins.iter().enumerate() {
            acc += u64::from(c);
            if acc >= target {
                return i as u64;
            }
        }
        self.max
    }

    /// The median, 99th and 99.9th percentiles and the maximum.
    pub fn summary(&self) -> Quantiles {
        Quantiles {
            n: self.n,
            p50_us: self.quantile(0.5),
            p99_us: self.quantile(0.99),
            p999_us: self.quantile(0.999),
            max_us: self.max,
        }
    }
}

/// The law's figures over the steps the gateway ran.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FiguresReport {
    /// The law's name.
    pub law: &'static str,
    /// The last step's time \[s\].
    pub last_t_s: f64,
    /// The figures of merit over the steps recorded.
    pub figures: Figures,
}

/// What became of the poses, with the estimator: their frames' pairing (pose and age) and the
/// estimator's verdict on each pose it was given.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PosesReport {
    /// The pose frames' pairing with their ages.
    pub frames: PoseFrameCounts,
    /// Applied at their measurement instant.
    pub applied: u64,
    /// Stamped before the estimator's history reaches (or before it started): dropped.
    pub too_old: u64,
    /// Stamped after the instant they were taken at: dropped.
    pub from_the_future: u64,
    /// Control steps at which the estimator waited for its first pose (zero torque).
    pub waiting_steps: u64,
}

impl PosesReport {
    /// The report of the frames' pairing, the estimator's counters and its waiting steps.
    pub fn of(frames: PoseFrameCounts, estimator: PoseCounters, waiting_steps: u64) -> Self {
        PosesReport {
            frames,
            applied: estimator.applied,
            too_old: estimator.too_old,
            from_the_future: estimator.from_the_future,
            waiting_steps,
        }
    }
}

/// A gateway run's report.
#[derive(Debug, Clone, Serialize)]
pub struct GatewayReport {
    /// The drive profile.
    pub profile: &'static str,
    /// What keeps a drive from running, when something does at the end (a failed start-up
    /// step of a CiA 402 drive).
    pub drive_problems: Vec<String>,
    /// Control steps the law ran.
    pub steps: u64,
    /// Frames that held the drives' torque (zero or safe stop).
    pub zero_torque_frames: u64,
    /// Rejected input frames, by cause.
    pub rejected: RejectCounts,
    /// Control periods the law's step overran.
    pub overruns: u32,
    /// Control steps refused because an input was not finite.
    pub refused_inputs: u32,
    /// Stops of the drives after the law first ran, e-stops, commander timeouts, drive
    /// faults, and how often the law restarted from its initial state.
    pub stopping: StopCounts,
    /// Frames the gateway could not encode (a NaN reaching a codec); none is sent.
    pub encode_errors: u32,
    /// Frames the socket refused to send.
    pub tx_errors: u64,
    /// Receive errors.
    pub rx_errors: u64,
    /// Times the socket was opened again.
    pub reopens: u64,
    /// CAN error frames received.
    pub error_frames: u64,
    /// From a drive's frame received to the torque frame sent.
    pub latency_rx_to_tx: Quantiles,
    /// How late the control tick woke.
    pub tick_lateness: Quantiles,
    /// The law's figures of merit.
    pub figures: FiguresReport,
    /// With the estimator only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poses: Option<PosesReport>,
    /// With a streamed target only: what became of the planner's frames.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetFrameCounts>,
    /// With a streamed target and the scenario's `[wheel_limits]`: the steps whose target
    /// asked more of a wheel than they allow (not re-timed: the planner's to keep).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_demand: Option<StreamDemand>,
    /// With `--telemetry`: the messages its file holds and the records dropped on the way to
    /// it (the writer slower than the loop).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub telemetry: Option<TelemetryCounts>,
}
