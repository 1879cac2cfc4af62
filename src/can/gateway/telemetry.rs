//! A gateway run as telemetry: the steps the law ran, on the simulator's topics (pose, target,
//! errors, torques, wheels, learning, estimator: `record::telemetry`), and one `/gateway` message
//! per drive cycle: the gateway's state, whether the law stepped, the drives' health and the
//! run's counters. The live gateway and `wmr replay` write the same file.

use std::io::{Seek, Write};
use std::path::PathBuf;
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use super::core::{CycleStatus, GatewayCore};
use super::state::GatewayState;
use crate::record::{Sample, SampleChannels, TelemetryFileError, TelemetryRate, TelemetrySummary};
use crate::telemetry::{
    Channel, Fields, Layout, Plot, TelemetryError, TelemetryWriter, numbers_schema,
};

const GATEWAY: &str = "/gateway";
const DRIVES: &str = "/drives";

/// The `/drives` message's fields besides `t_s`: per drive, right then left (a field its
/// profile does not report is left out).
const DRIVE_FIELDS: [[&str; 5]; 2] = [
    [
        "right_state",
        "right_error",
        "right_bus_voltage_v",
        "right_bus_current_a",
        "right_torque_estimate_nm",
    ],
    [
        "left_state",
        "left_error",
        "left_bus_voltage_v",
        "left_bus_current_a",
        "left_torque_estimate_nm",
    ],
];

/// The `/gateway` message's fields, in order.
const FIELDS: [&str; 13] = [
    "t_s",
    "state",
    "law_ran",
    "ready",
    "stale_bits",
    "invalid_bits",
    "fault_bits",
    "rejected",
    "stops",
    "law_restarts",
    "estops",
    "commander_timeouts",
    "target_timeouts",
];

/// Where to write a run's telemetry, and how often: law steps and drive cycles at `rate` (at
/// the control rate, all: a 60 s run at 1 kHz is about 200 MB of JSON), and every cycle at
/// which the gateway's state changed.
#[derive(Debug, Clone, PartialEq)]
pub struct TelemetryRequest {
    /// The MCAP file.
    pub path: PathBuf,
    /// How often a step is written.
    pub rate: TelemetryRate,
}

/// The Foxglove layout of a gateway's telemetry: the run's, and the gateway's and drives'
/// states.
fn gateway_layout(estimated: bool) -> Layout {
    let mut layout = crate::record::layout(estimated);
    layout.plots.push(Plot {
        title: "gateway: state (1 run, 2 stale, 5 stopped, 7 e-stop, 9 no target), law ran, ready"
            .into(),
        paths: ["state", "law_ran", "ready"]
            .iter()
            .map(|f| format!("{GATEWAY}.{f}"))
            .collect(),
    });
    layout.plots.push(Plot {
        title: "drives: state (CiA 402 4 operation enabled, ODrive 8 closed loop)".into(),
        paths: ["right_state", "left_state"]
            .iter()
            .map(|f| format!("{DRIVES}.{f}"))
            .collect(),
    });
    layout
}

/// Writes `core`'s recorded steps and cycles as `request` says, a Foxglove layout beside it
/// (what the core recorded, up to its capacity; a run streams its telemetry instead,
/// [`TelemetryStream`]).
pub fn write_gateway_telemetry(
    core: &GatewayCore,
    request: &TelemetryRequest,
) -> Result<(TelemetrySummary, PathBuf), TelemetryFileError> {
    let records = core.records();
    let estimated = records.iter().any(|s| s.estimate.is_some());
    let every = request.rate.every(core.plan.control_period_s());
    crate::record::write_file(&request.path, &gateway_layout(estimated), |w| {
        let mut channels = GatewayChannels::declare(w, estimated, every)?;
        for s in records {
            channels.samples.push(w, s)?;
        }
        for c in core.cycles() {
            channels.cycle(w, c)?;
        }
        channels.finish(w)
    })
}

/// The gateway's channels in a telemetry file: its law steps on the simulator's topics, its
/// drive cycles on `/gateway` and `/drives` (every `every`-th, and every one at which the
/// gateway's state changed).
struct GatewayChannels {
    samples: SampleChannels,
    gateway: Channel,
    drives: Channel,
    every: usize,
    /// Cycles seen so far, and the state the last one left.
    cycles: usize,
    last_state: Option<GatewayState>,
}

impl GatewayChannels {
    fn declare<W: Write + Seek>(
        w: &mut TelemetryWriter<W>,
        estimated: bool,
        every: usize,
    ) -> Result<GatewayChannels, TelemetryError> {
        let samples = SampleChannels::declare(w, estimated, every)?;
        let schema = numbers_schema("wmr.gateway", FIELDS);
        let gateway = w.channel(GATEWAY, "wmr.gateway", &schema)?;
        let fields = std::iter::once("t_s").chain(DRIVE_FIELDS.iter().flatten().copied());
        let schema = numbers_schema("wmr.drives", fields);
        let drives = w.channel(DRIVES, "wmr.drives", &schema)?;
        Ok(GatewayChannels {
            samples,
            gateway,
            drives,
            every: every.max(1),
            cycles: 0,
            last_state: None,
        })
    }

    /// The topics, in the order their channels were declared.
    fn finish<W: Write + Seek>(
        self,
        w: &mut TelemetryWriter<W>,
    ) -> Result<Vec<&'static str>, TelemetryError> {
        let mut names = self.samples.finish(w)?;
        names.extend([GATEWAY, DRIVES]);
        Ok(names)
    }

    /// The next drive cycle: written when due or when the gateway's state changed.
    fn cycle<W: Write + Seek>(
        &mut self,
        w: &mut TelemetryWriter<W>,
        c: &CycleStatus,
    ) -> Result<(), TelemetryError> {
        let due =
            self.cycles.is_multiple_of(self.every) || self.last_state.is_some_and(|s| s != c.state);
        self.cycles += 1;
        self.last_state = Some(c.state);
        if due {
            write_cycle(w, self.gateway, self.drives, c)?;
        }
        Ok(())
    }
}

fn write_cycle<W: Write + Seek>(
    w: &mut TelemetryWriter<W>,
    gateway: Channel,
    drives: Channel,
    c: &CycleStatus,
) -> Result<(), TelemetryError> {
    let t_ns = crate::record::ns(c.t_s);
    w.write(gateway, t_ns, |out| {
        let mut f = Fields::begin(out);
        let flag = |b: bool| Some(f64::from(u8::from(b)));
        f.number("t_s", Some(c.t_s))
            .number("state", Some(f64::from(c.state as u8)))
            .number("law_ran", flag(c.law_ran))
            .number("ready", flag(c.health.ready))
            .number("stale_bits", Some(f64::from(c.health.stale)))
            .number("invalid_bits", Some(f64::from(c.health.invalid)))
            .number("fault_bits", Some(f64::from(c.health.fault)))
            .number("rejected", Some(f64::from(c.rejected)))
            .number("stops", Some(f64::from(c.stops.stops)))
            .number("law_restarts", Some(f64::from(c.stops.law_restarts)))
            .number("estops", Some(f64::from(c.stops.estops)))
            .number(
                "commander_timeouts",
                Some(f64::from(c.stops.commander_timeouts)),
            )
            .number("target_timeouts", Some(f64::from(c.stops.target_timeouts)));
        f.end();
    })?;
    w.write(drives, t_ns, |out| {
        let mut f = Fields::begin(out);
        f.number("t_s", Some(c.t_s));
        for (d, [state, error, volts, amps, torque]) in c.drives.iter().zip(DRIVE_FIELDS) {
            f.number(state, Some(d.state))
                .number(error, Some(d.error))
                .number(volts, Some(d.bus_voltage_v))
                .number(amps, Some(d.bus_current_a))
                .number(torque, Some(d.torque_estimate_nm));
        }
        f.end();
    })
}

/// How many records the queue between the control loop and the writer holds (about 4 s of
/// steps and cycles at 1 kHz).
const QUEUE: usize = 8192;

/// What the control loop hands the writer.
// By value into the queue's preallocated slot: boxing the larger variant would allocate per
// record in the control loop.
#[allow(clippy::large_enum_variant)]
enum Record {
    Step(Sample),
    Cycle(CycleStatus),
}

type Written = Result<(TelemetrySummary, PathBuf), TelemetryFileError>;

/// A gateway's telemetry written while it runs, so that a run of any length is kept whole
/// (not only the steps the core's records hold) and what was written survives the process. A
/// thread of its own writes the file; the control loop hands it each step and cycle through a
/// bounded queue, without allocating, waiting or touching a file: what does not fit (the disk
/// slower than the loop) is dropped and counted.
pub struct TelemetryStream {
    queue: Option<SyncSender<Record>>,
    when_full: WhenFull,
    writer: Option<JoinHandle<Written>>,
    steps_seen: u64,
    cycles_seen: u64,
    dropped: u64,
    path: PathBuf,
}

/// What a stream does with a record when the writer's queue is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WhenFull {
    /// Drops and counts it: the control loop never waits (a live gateway).
    Drop,
    /// Waits for room: every record is written (a replay, which has no clock to keep).
    Wait,
}

/// Whether a count the stream follows moved on from `seen` to `now`: then `seen` is `now`, and
/// those before the latest (the one still there to take) are counted in `dropped`.
fn caught_up(seen: &mut u64, now: u64, dropped: &mut u64) -> bool {
    if now == *seen {
        return false;
    }
    *dropped += now.saturating_sub(*seen + 1);
    *seen = now;
    true
}

/// A finished telemetry stream: what the file holds, its layout's path, and the records the
/// writer could not keep up with.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamedTelemetry {
    /// The messages per topic in the file.
    pub summary: TelemetrySummary,
    /// The Foxglove layout written beside it.
    pub layout: PathBuf,
    /// Steps and cycles the loop could not hand the writer (its queue full).
    pub dropped: u64,
}

impl TelemetryStream {
    /// Creates the file (an error here, before the run: a path that cannot be written) and
    /// starts its writer for `core`'s run. Call before real-time setup: the writer thread then
    /// runs at normal priority.
    pub fn start(
        core: &GatewayCore,
        request: &TelemetryRequest,
        when_full: WhenFull,
    ) -> Result<TelemetryStream, TelemetryFileError> {
        Self::start_with_queue(core, request, when_full, QUEUE)
    }

    /// As [`TelemetryStream::start`], with room for `queue_records` records between the loop
    /// and the writer (at least one).
    pub fn start_with_queue(
        core: &GatewayCore,
        request: &TelemetryRequest,
        when_full: WhenFull,
        queue_records: usize,
    ) -> Result<TelemetryStream, TelemetryFileError> {
        let estimated = core.estimating();
        let every = request.rate.every(core.plan.control_period_s());
        let layout = gateway_layout(estimated);
        let (tx, rx) = sync_channel::<Record>(queue_records.max(1));
        let mut file = crate::record::TelemetryFile::create(&request.path)?;
        let mut channels = file.write(|w| GatewayChannels::declare(w, estimated, every))?;
        let writer = std::thread::Builder::new()
            .name("wmr-telemetry".into())
            .spawn(move || {
                for record in rx {
                    file.write(|w| match &record {
                        Record::Step(s) => channels.samples.push(w, s),
                        Record::Cycle(c) => channels.cycle(w, c),
                    })?;
                }
                let names = file.write(|w| channels.finish(w))?;
                file.finish(names, &layout)
            })
            .map_err(|source| TelemetryFileError::Io {
                path: request.path.clone(),
                source,
            })?;
        Ok(TelemetryStream {
            queue: Some(tx),
            when_full,
            writer: Some(writer),
            steps_seen: core.steps_run,
            cycles_seen: core.cycles_run(),
            dropped: 0,
            path: request.path.clone(),
        })
    }

    /// Hands the writer what `core` did since the last call (call after each of its events:
    /// an event runs at most one step and one cycle).
    pub fn take(&mut self, core: &GatewayCore) {
        if caught_up(&mut self.steps_seen, core.steps_run, &mut self.dropped)
            && let Some(s) = core.latest_step()
        {
            self.send(Record::Step(*s));
        }
        if caught_up(&mut self.cycles_seen, core.cycles_run(), &mut self.dropped)
            && let Some(c) = core.latest_cycle()
        {
            self.send(Record::Cycle(*c));
        }
    }

    fn send(&mut self, record: Record) {
        let Some(queue) = &self.queue else {
            self.dropped += 1;
            return;
        };
        let sent = match self.when_full {
            WhenFull::Drop => queue.try_send(record),
            WhenFull::Wait => queue
                .send(record)
                .map_err(|e| TrySendError::Disconnected(e.0)),
        };
        match sent {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => self.dropped += 1,
            // The writer stopped (its error comes with `finish`).
            Err(TrySendError::Disconnected(_)) => {
                self.dropped += 1;
                self.queue = None;
            }
        }
    }

    /// Closes the queue, lets the writer write what is left and finish the file.
    pub fn finish(mut self) -> Result<StreamedTelemetry, TelemetryFileError> {
        self.queue = None;
        let written = self
            .writer
            .take()
            .map(|w| w.join())
            .ok_or(TelemetryFileError::WriterStopped {
                path: self.path.clone(),
            })?
            .map_err(|_| TelemetryFileError::WriterStopped {
                path: self.path.clone(),
            })?;
        let (summary, layout) = written?;
        Ok(StreamedTelemetry {
            summary,
            layout,
            dropped: self.dropped,
        })
    }
}
