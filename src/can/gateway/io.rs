//! The gateway's SocketCAN loop: frames in (receive timestamps), the state machine, frames out;
//! watchdog ticks on absolute deadlines; bus faults, reopening, signals; the candump log and
//! the latency and jitter histograms. Nothing in the loop allocates.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Deserialize;

use super::core::{Fault, GatewayCore, TxFrames};
use crate::can::log::{Direction, LogWriter};
use crate::can::protocol::Plan;
use crate::can::rt;
use crate::can::socket::{Bus, CAN_ERR_BUSOFF, CAN_ERR_CRTL, Rx, now_us, sleep_until_us};
use crate::config::Scenario;
use crate::laws::{AnyLaw, LawKind};

/// The gateway's config file (TOML); paths are relative to the file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GatewayConfig {
    /// The scenario whose target, nominal robot and gains the law uses.
    pub scenario: PathBuf,
    /// Law (default: the scenario's).
    pub law: Option<LawKind>,
    /// Another DBC than the built-in `can-dbc/wmr.dbc`.
    pub dbc: Option<PathBuf>,
    /// SCHED_FIFO priority (default 50; 0 = neither SCHED_FIFO nor mlockall).
    pub rt_priority: Option<i32>,
}

impl GatewayConfig {
    pub fn load(path: &Path) -> Result<(GatewayConfig, Scenario, Plan), String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
        let mut c: GatewayConfig =
            toml::from_str(&text).map_err(|e| format!("`{}`: {e}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        c.scenario = dir.join(&c.scenario);
        let scenario = Scenario::load(&c.scenario).map_err(|e| e.to_string())?;
        let plan = Plan::load(c.dbc.as_ref().map(|p| dir.join(p)).as_deref())?;
        Ok((c, scenario, plan))
    }

    /// The state machine this config describes, with room for `capacity` step records.
    pub fn core(
        &self,
        scenario: &Scenario,
        plan: Plan,
        capacity: usize,
        time_scale: u32,
    ) -> Result<GatewayCore, String> {
        let law_kind = self.law.unwrap_or(scenario.default_law);
        let dt_s = plan.control_period_s();
        let law = AnyLaw::new(law_kind, &scenario.laws, &scenario.nominal_robot(), dt_s)
            .map_err(|e| e.to_string())?;
        GatewayCore::with_time_scale(plan, law, scenario.target, capacity, time_scale)
            .map_err(|e| e.to_string())
    }
}

/// Command-line options of a gateway run.
#[derive(Debug, Clone, Default)]
pub struct GatewayOptions {
    pub iface: String,
    pub log: Option<PathBuf>,
    /// Stop by itself after this long [s].
    pub duration_s: Option<f64>,
    /// Write the run's figures and counters as JSON here.
    pub report: Option<PathBuf>,
    /// Wall-clock slow-down of the bus (1 = real time); see [`GatewayCore::with_time_scale`].
    pub time_scale: u32,
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// A fixed histogram in µs (0..=99 999 µs; larger values go to the last bin).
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

impl Histogram {
    pub fn add(&mut self, us: u64) {
        self.bins[(us as usize).min(99_999)] += 1;
        self.n += 1;
        self.max = self.max.max(us);
    }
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
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "n": self.n, "p50_us": self.quantile(0.5), "p99_us": self.quantile(0.99),
            "p999_us": self.quantile(0.999), "max_us": self.max,
        })
    }
}

struct Loop {
    bus: Option<Bus>,
    iface: String,
    log: Option<LogWriter>,
    out: TxFrames,
    tx_errors: u64,
    reopens: u64,
    error_frames: u64,
}

impl Loop {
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
                        let _ = l.frame(t, f, Direction::Tx);
                    }
                }
                Err(e) => {
                    self.tx_errors += 1;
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
}

/// Runs the gateway until SIGINT/SIGTERM (or `duration_s`); returns its report.
pub fn run_gateway(
    config: &GatewayConfig,
    scenario: &Scenario,
    plan: Plan,
    opts: &GatewayOptions,
) -> Result<serde_json::Value, String> {
    // SAFETY: installing a handler that only stores an atomic.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    let capacity = opts
        .duration_s
        .map(|d| {
            (d * f64::from(plan.control_rate_hz)) as usize / opts.time_scale.max(1) as usize + 1000
        })
        .unwrap_or(scenario.steps() + 1000);
    let mut core = config.core(scenario, plan, capacity, opts.time_scale)?;
    let period = core.period_us();
    let mut latency = Histogram::default();
    let mut jitter = Histogram::default();
    // Real-time setup first (mlockall can take a while), then the bus.
    match config.rt_priority.unwrap_or(50) {
        0 => eprintln!("wmr gateway: rt_priority = 0: no mlockall, no SCHED_FIFO"),
        p => rt::setup(p)
            .iter()
            .for_each(|n| eprintln!("wmr gateway: {n}")),
    }
    let mut lp = Loop {
        bus: Some(
            Bus::open(&opts.iface).map_err(|e| format!("cannot open `{}`: {e}", opts.iface))?,
        ),
        iface: opts.iface.clone(),
        log: match &opts.log {
            Some(p) => Some(
                LogWriter::create(p, &opts.iface)
                    .map_err(|e| format!("cannot write `{}`: {e}", p.display()))?,
            ),
            None => None,
        },
        out: TxFrames::default(),
        tx_errors: 0,
        reopens: 0,
        error_frames: 0,
    };
    eprintln!("wmr gateway: ready on {}", opts.iface);
    let start = now_us();
    let end = opts.duration_s.map(|d| start + (d * 1e6) as u64);
    let mut next_tick = start + period;
    let mut last_reopen_try = 0u64;
    loop {
        if STOP.load(Ordering::SeqCst) || end.is_some_and(|e| now_us() >= e) {
            break;
        }
        let rx = match &lp.bus {
            Some(bus) => bus.recv_until(next_tick),
            None => {
                sleep_until_us(next_tick);
                Ok(Rx::Deadline)
            }
        };
        match rx {
            Ok(Rx::Frame(t, f)) => {
                if let Some(l) = &mut lp.log {
                    let _ = l.frame(t, &f, Direction::Rx);
                }
                let before = core.steps_run;
                core.on_frame(t, &f, &mut lp.out);
                lp.flush(&mut core);
                if core.steps_run != before {
                    latency.add(now_us().saturating_sub(t));
                }
            }
            Ok(Rx::Error(t, bits, data)) => {
                lp.error_frames += 1;
                if let Some(l) = &mut lp.log {
                    let _ = l.write(t, 0x2000_0000 | bits, &data, Direction::Rx);
                }
                if bits & CAN_ERR_BUSOFF != 0 {
                    core.on_fault(t, Fault::BusOff, &mut lp.out);
                    // Bus-off: no torque goes out (the core makes none while the fault holds);
                    // the status saying why is tried once; the controller restarts on its own
                    // (restart-ms) and the socket is reopened to drop anything left in it.
                    lp.flush(&mut core);
                    lp.bus = None;
                } else if bits & CAN_ERR_CRTL != 0 {
                    core.on_fault(t, Fault::Controller, &mut lp.out);
                    lp.flush(&mut core);
                }
            }
            Ok(Rx::Deadline) => {}
            Err(e) => {
                eprintln!("wmr gateway: receive: {e}");
                lp.fault(&mut core, Fault::LinkDown);
            }
        }
        let now = now_us();
        if now >= next_tick {
            jitter.add(now - next_tick);
            if now >= next_tick + period {
                core.overruns += 1;
                next_tick = now - (now - next_tick) % period;
            }
            core.on_tick(now, &mut lp.out);
            lp.flush(&mut core);
            next_tick += period;
            if lp.bus.is_none() && now >= last_reopen_try + 10 * period {
                last_reopen_try = now;
                if let Ok(b) = Bus::open(&lp.iface) {
                    lp.bus = Some(b);
                    lp.reopens += 1;
                }
            }
        }
    }
    // Stop: zero torque, then a last status.
    core.on_stop(now_us(), &mut lp.out);
    lp.flush(&mut core);
    if let Some(l) = &mut lp.log {
        let _ = l.flush();
    }
    let law = config.law.unwrap_or(scenario.default_law);
    let last_t_s = core.records().last().map_or(0.0, |r| r.t_s);
    let report = serde_json::json!({
        "steps": core.steps_run,
        "zero_torque_frames": core.zero_frames,
        "rejected": {
            "total": core.sup.counts.total(), "crc": core.sup.counts.crc,
            "length": core.sup.counts.length, "repeated": core.sup.counts.repeated,
            "skipped": core.sup.counts.skipped, "range": core.sup.counts.range,
        },
        "overruns": core.overruns,
        "refused_inputs": core.refused_inputs,
        "tx_errors": lp.tx_errors,
        "reopens": lp.reopens,
        "error_frames": lp.error_frames,
        "latency_rx_to_tx": latency.summary(),
        "tick_lateness": jitter.summary(),
        "figures": {
            "law": law.name(),
            "last_t_s": last_t_s,
            "figures": core.figures(law, &scenario.metrics),
        },
    });
    if let Some(p) = &opts.report {
        std::fs::write(p, serde_json::to_string_pretty(&report).unwrap_or_default())
            .map_err(|e| format!("cannot write `{}`: {e}", p.display()))?;
    }
    Ok(report)
}
