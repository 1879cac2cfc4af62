//! The gateway's SocketCAN loop: frames in (receive timestamps), the state machine, frames out;
//! watchdog ticks on absolute deadlines; bus faults, reopening, signals; the candump log and
//! the latency and jitter histograms. Setup, loop and report are separate steps; nothing in the
//! loop allocates.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

use super::config::{ConfigError, Loaded};
use super::core::{Fault, GatewayCore, TxFrames};
use super::report::{FiguresReport, GatewayReport, Histogram, PosesReport, TelemetryCounts};
use super::telemetry::{TelemetryStream, WhenFull};
use crate::can::CanId;
use crate::can::log::{FrameDirection, LogWriter};
use crate::can::profile::DriveProfile;
use crate::can::rt;
use crate::can::socket::{Bus, BusError, Rx, now_us, sleep_until_us};

/// Command-line options of a gateway run.
#[derive(Debug, Clone, Default)]
pub struct GatewayOptions {
    /// The SocketCAN interface (`vcan0`, `can0`).
    pub iface: String,
    /// Write every frame sent and received to this candump log.
    pub log: Option<PathBuf>,
    /// Stop by itself after this long \[s\].
    pub duration_s: Option<f64>,
    /// Write the run's report as JSON here.
    pub report: Option<PathBuf>,
    /// Write the steps the law ran as MCAP telemetry (its Foxglove layout beside it).
    pub telemetry: Option<super::TelemetryRequest>,
    /// Wall-clock slow-down of the bus (1 = real time); see [`GatewayCore::with_time_scale`].
    pub time_scale: u32,
}

/// Why a gateway could not run (or could not write its report).
#[derive(Debug, thiserror::Error)]
pub enum GatewayError {
    /// The config cannot run a gateway.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The interface cannot be opened.
    #[error("cannot open `{iface}`: {source}")]
    Open {
        /// The interface.
        iface: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The report cannot be written.
    #[error("cannot write `{path}`: {source}")]
    Write {
        /// The file at fault.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The telemetry cannot be written.
    #[error(transparent)]
    Telemetry(#[from] crate::record::TelemetryFileError),
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// Counters of the I/O side.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct IoCounts {
    /// Frames the socket refused to send.
    pub tx_errors: u64,
    /// Receive errors.
    pub rx_errors: u64,
    /// Times the socket was opened again after a fault.
    pub reopens: u64,
    /// CAN error frames received.
    pub error_frames: u64,
}

struct Loop {
    bus: Option<Bus>,
    iface: String,
    filters: Vec<CanId>,
    log: Option<LogWriter>,
    out: TxFrames,
    counts: IoCounts,
    latency: Histogram,
    jitter: Histogram,
    /// The run's telemetry, written as it goes (`--telemetry`).
    telemetry: Option<TelemetryStream>,
}

impl Loop {
    fn open(iface: &str, filters: &[CanId]) -> std::io::Result<Bus> {
        Bus::open_filtered(iface, Some(filters))
    }

    /// Sends what the core produced; a frame that cannot go now is dropped, never retried.
    fn flush(&mut self, core: &mut GatewayCore) {
        let mut fault = None;
        for f in self.out.as_slice() {
            let Some(bus) = &self.bus else {
                fault = Some(Fault::LinkDown);
                break;
            };
            // Stamped before the send: a logged frame left no earlier than its time stamp, so a
            // frame stamped after the link went down cannot have been sent.
            let t = now_us();
            match bus.send(f) {
                Ok(()) => {
                    if let Some(l) = &mut self.log {
                        let _ = l.frame(t, f, FrameDirection::Tx);
                    }
                }
                Err(e) => {
                    self.counts.tx_errors += 1;
                    fault = Some(match e.raw_os_error() {
                        Some(libc::ENOBUFS) => Fault::TxQueueFull,
                        _ => Fault::LinkDown,
                    });
                    break;
                }
            }
        }
        self.out.clear();
        if let Some(f) = fault {
            self.fault(core, f);
        }
    }

    /// A fault on sending or receiving: whatever the core produces for it (a status) is
    /// dropped, the bus is not usable now; a link that is down is closed, to be reopened.
    fn fault(&mut self, core: &mut GatewayCore, fault: Fault) {
        core.on_fault(now_us(), fault, &mut self.out);
        self.out.clear();
        if fault == Fault::LinkDown {
            self.bus = None;
        }
    }

    fn on_rx(&mut self, core: &mut GatewayCore, rx: std::io::Result<Rx>) {
        match rx {
            Ok(Rx::Frame(t, f)) => {
                if let Some(l) = &mut self.log {
                    let _ = l.frame(t, &f, FrameDirection::Rx);
                }
                let before = core.steps_run;
                core.on_frame(t, &f, &mut self.out);
                self.flush(core);
                if core.steps_run != before {
                    self.latency.add(now_us().saturating_sub(t));
                }
                if let Some(telemetry) = &mut self.telemetry {
                    telemetry.take(core);
                }
            }
            Ok(Rx::Error(t, e)) => {
                self.counts.error_frames += 1;
                if let Some(l) = &mut self.log {
                    let _ = l.error(t, e.id_bits, &e.data);
                }
                match e.error {
                    BusError::BusOff => {
                        core.on_fault(t, Fault::BusOff, &mut self.out);
                        // Bus-off: no torque goes out (the core makes none while the fault
                        // holds); the status saying why is tried once; the controller restarts
                        // on its own (restart-ms) and the socket is reopened to drop anything
                        // left in it.
                        self.flush(core);
                        self.bus = None;
                    }
                    BusError::Controller => {
                        core.on_fault(t, Fault::Controller, &mut self.out);
                        self.flush(core);
                    }
                    BusError::Restarted | BusError::Other => {}
                }
            }
            Ok(Rx::Deadline) => {}
            Err(_) => {
                self.counts.rx_errors += 1;
                self.fault(core, Fault::LinkDown);
            }
        }
    }

    /// The watchdog tick due at `next_tick` (if it is due); returns the next deadline.
    fn tick(&mut self, core: &mut GatewayCore, next_tick: u64, last_reopen: &mut u64) -> u64 {
        let period = core.period_us();
        let now = now_us();
        if now < next_tick {
            return next_tick;
        }
        self.jitter.add(now - next_tick);
        let mut next = next_tick;
        if now >= next + period {
            core.overruns += 1;
            next = now - (now - next) % period;
        }
        if let Some(l) = &mut self.log {
            let _ = l.tick(now);
        }
        core.on_tick(now, &mut self.out);
        self.flush(core);
        if self.bus.is_none() && now >= *last_reopen + 10 * period {
            *last_reopen = now;
            if let Ok(b) = Self::open(&self.iface, &self.filters) {
                self.bus = Some(b);
                self.counts.reopens += 1;
            }
        }
        next + period
    }

    /// Runs until SIGINT/SIGTERM or `end_us`; then zero torque and a last status.
    fn run(&mut self, core: &mut GatewayCore, end_us: Option<u64>) {
        let mut next_tick = now_us() + core.period_us();
        let mut last_reopen = 0u64;
        while !(STOP.load(Ordering::SeqCst) || end_us.is_some_and(|e| now_us() >= e)) {
            let rx = match &self.bus {
                Some(bus) => bus.recv_until(next_tick),
                None => {
                    sleep_until_us(next_tick);
                    Ok(Rx::Deadline)
                }
            };
            self.on_rx(core, rx);
            next_tick = self.tick(core, next_tick, &mut last_reopen);
        }
        core.on_stop(now_us(), &mut self.out);
        self.flush(core);
        if let Some(l) = &mut self.log {
            let _ = l.flush();
        }
    }
}

/// Everything a run needs, made before the loop starts: the core (with its preallocated
/// records), real-time setup, the bus with its filters, the log. Returns the notes of the
/// real-time setup (what was refused), for the caller to show.
fn setup(
    loaded: &Loaded,
    opts: &GatewayOptions,
) -> Result<(GatewayCore, Loop, Vec<String>), GatewayError> {
    let rate = f64::from(loaded.plan.control_rate_hz);
    let capacity = opts.duration_s.map_or(loaded.scenario.steps() + 1000, |d| {
        (d * rate) as usize / opts.time_scale.max(1) as usize + 1000
    });
    let core = loaded.core(capacity, opts.time_scale)?;
    // The telemetry's writer thread before real-time setup: it must not inherit SCHED_FIFO.
    let telemetry = opts
        .telemetry
        .as_ref()
        .map(|t| TelemetryStream::start(&core, t, WhenFull::Drop))
        .transpose()?;
    // Real-time setup first (mlockall can take a while), then the bus.
    let notes = match loaded.config.rt_priority.unwrap_or(50) {
        0 => vec!["rt_priority = 0: no mlockall, no SCHED_FIFO".to_string()],
        p => rt::setup(p),
    };
    let filters = core.rx_ids();
    let bus = Loop::open(&opts.iface, &filters).map_err(|source| GatewayError::Open {
        iface: opts.iface.clone(),
        source,
    })?;
    let log = match &opts.log {
        Some(p) => {
            Some(
                LogWriter::create(p, &opts.iface).map_err(|source| GatewayError::Write {
                    path: p.clone(),
                    source,
                })?,
            )
        }
        None => None,
    };
    let lp = Loop {
        bus: Some(bus),
        iface: opts.iface.clone(),
        filters,
        log,
        out: TxFrames::default(),
        counts: IoCounts::default(),
        latency: Histogram::default(),
        jitter: Histogram::default(),
        telemetry,
    };
    Ok((core, lp, notes))
}

fn report(
    loaded: &Loaded,
    core: &GatewayCore,
    lp: &Loop,
    telemetry: Option<TelemetryCounts>,
) -> GatewayReport {
    let law = loaded.law_kind();
    GatewayReport {
        profile: core.drives.name(),
        drive_problems: core.drives.problems(),
        steps: core.steps_run,
        zero_torque_frames: core.zero_frames,
        rejected: core.counts,
        overruns: core.overruns,
        refused_inputs: core.refused_inputs,
        stopping: core.stop_counts(),
        encode_errors: core.encode_errors,
        tx_errors: lp.counts.tx_errors,
        rx_errors: lp.counts.rx_errors,
        reopens: lp.counts.reopens,
        error_frames: lp.counts.error_frames,
        latency_rx_to_tx: lp.latency.summary(),
        tick_lateness: lp.jitter.summary(),
        figures: FiguresReport {
            law: law.name(),
            last_t_s: core.records().last().map_or(0.0, |r| r.t_s),
            figures: core.figures(law, &loaded.scenario.metrics),
        },
        poses: core
            .pose_counts()
            .map(|(frames, est)| PosesReport::of(frames, est, core.waiting_steps)),
        target: core.target_counts(),
        target_demand: core.stream_demand(),
        telemetry,
    }
}

/// Runs the gateway until SIGINT/SIGTERM (or `duration_s`); returns its report. `on_ready`
/// gets the real-time notes once the bus is open, before the loop starts.
pub fn run_gateway(
    loaded: &Loaded,
    opts: &GatewayOptions,
    on_ready: impl FnOnce(&[String]),
) -> Result<GatewayReport, GatewayError> {
    // SAFETY: installing a handler that only stores an atomic.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    let (mut core, mut lp, notes) = setup(loaded, opts)?;
    on_ready(&notes);
    let end = opts.duration_s.map(|d| now_us() + (d * 1e6) as u64);
    lp.run(&mut core, end);
    let telemetry = match lp.telemetry.take() {
        Some(t) => {
            let t = t.finish()?;
            Some(TelemetryCounts {
                messages: t.summary.topics.iter().map(|(_, n)| n).sum(),
                dropped: t.dropped,
            })
        }
        None => None,
    };
    let r = report(loaded, &core, &lp, telemetry);
    if let Some(p) = &opts.report {
        let text = serde_json::to_string_pretty(&r).unwrap_or_default();
        std::fs::write(p, text).map_err(|source| GatewayError::Write {
            path: p.clone(),
            source,
        })?;
    }
    Ok(r)
}
