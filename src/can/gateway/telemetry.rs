//! A gateway run as telemetry: the steps the law ran, on the simulator's topics (pose, target,
//! errors, torques, wheels, learning, estimator: `sim::telemetry`), and one `/gateway` message
//! per drive cycle: the gateway's state, whether the law stepped, the drives' health and the
//! run's counters. The live gateway and `wmr replay` write the same file.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use super::core::{CycleStatus, GatewayCore};
use crate::sim::{Sample, TelemetryFileError, TelemetrySummary, telemetry_layout};
use crate::telemetry::{Fields, Plot, TelemetryError, TelemetryWriter, numbers_schema};

const GATEWAY: &str = "/gateway";

/// The `/gateway` message's fields, in order.
const FIELDS: [&str; 12] = [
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
];

/// Writes `core`'s recorded steps and cycles to `mcap`, a Foxglove layout beside it.
pub fn write_gateway_telemetry(
    core: &GatewayCore,
    mcap: &Path,
) -> Result<(TelemetrySummary, PathBuf), TelemetryFileError> {
    let records = core.records();
    let mut layout = telemetry_layout(records);
    layout.plots.push(Plot {
        title: "gateway: state (1 run, 2 stale, 5 stopped, 7 e-stop), law ran, ready".into(),
        paths: ["state", "law_ran", "ready"]
            .iter()
            .map(|f| format!("{GATEWAY}.{f}"))
            .collect(),
    });
    crate::sim::write_file(mcap, &layout, |w| write_all(w, records, core.cycles()))
}

fn write_all<W: Write + Seek>(
    w: &mut TelemetryWriter<W>,
    records: &[Sample],
    cycles: &[CycleStatus],
) -> Result<Vec<&'static str>, TelemetryError> {
    let mut names = crate::sim::write_samples(w, records, 1)?;
    let schema = numbers_schema("wmr.gateway", FIELDS);
    let channel = w.channel(GATEWAY, "wmr.gateway", &schema)?;
    names.push(GATEWAY);
    for c in cycles {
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
                );
            f.end();
        })?;
    }
    Ok(names)
}
