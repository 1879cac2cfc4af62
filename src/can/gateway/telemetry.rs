//! A gateway run as telemetry: the steps the law ran, on the simulator's topics (pose, target,
//! errors, torques, wheels, learning, estimator: `record::telemetry`), and one `/gateway` message
//! per drive cycle: the gateway's state, whether the law stepped, the drives' health and the
//! run's counters. The live gateway and `wmr replay` write the same file.

use std::io::{Seek, Write};
use std::path::PathBuf;

use super::core::{CycleStatus, GatewayCore};
use crate::record::{
    Sample, TelemetryFileError, TelemetryRate, TelemetrySummary, telemetry_layout,
};
use crate::telemetry::{Fields, Plot, TelemetryError, TelemetryWriter, numbers_schema};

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

/// Writes `core`'s recorded steps and cycles as `request` says, a Foxglove layout beside it.
pub fn write_gateway_telemetry(
    core: &GatewayCore,
    request: &TelemetryRequest,
) -> Result<(TelemetrySummary, PathBuf), TelemetryFileError> {
    let records = core.records();
    let mut layout = telemetry_layout(records);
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
    let every = request.rate.every(core.plan.control_period_s());
    crate::record::write_file(&request.path, &layout, |w| {
        write_all(w, records, core.cycles(), every)
    })
}

fn write_all<W: Write + Seek>(
    w: &mut TelemetryWriter<W>,
    records: &[Sample],
    cycles: &[CycleStatus],
    every: usize,
) -> Result<Vec<&'static str>, TelemetryError> {
    let mut names = crate::record::write_samples(w, records, every)?;
    let schema = numbers_schema("wmr.gateway", FIELDS);
    let channel = w.channel(GATEWAY, "wmr.gateway", &schema)?;
    names.push(GATEWAY);
    let fields = std::iter::once("t_s").chain(DRIVE_FIELDS.iter().flatten().copied());
    let schema = numbers_schema("wmr.drives", fields);
    let drives = w.channel(DRIVES, "wmr.drives", &schema)?;
    names.push(DRIVES);
    let kept = cycles.iter().enumerate().filter(|&(i, c)| {
        i % every == 0 || i.checked_sub(1).is_some_and(|p| cycles[p].state != c.state)
    });
    for (_, c) in kept {
        let t_ns = (c.t_s * 1e9).round().max(0.0) as u64;
        w.write(channel, t_ns, |out| {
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
        })?;
    }
    Ok(names)
}
