//! The CAN subcommands of `wmr`: `bus-load`, `gateway`, `robot`, `replay`.

use std::path::{Path, PathBuf};

use super::gateway::{GatewayConfig, GatewayOptions, run_gateway};
use super::log::replay as replay_log;
use super::protocol::{BusLoad, Plan};
pub use super::robot::RobotOptions;
use super::robot::run_robot;
use crate::config::Scenario;

/// `wmr bus-load [--dbc FILE]`: the worst-case load the DBC's cycle times put on the bus.
pub fn bus_load(dbc: Option<&Path>, limit_percent: f64) -> Result<(), String> {
    let plan = Plan::load(dbc)?;
    let load = BusLoad::of(&plan);
    print!("{load}");
    println!(
        "control rate {} Hz; worst case {:.2} % (limit {limit_percent} %)",
        plan.control_rate_hz, load.worst_percent
    );
    if load.worst_percent > limit_percent {
        return Err(format!(
            "worst-case bus load {:.2} % exceeds {limit_percent} %",
            load.worst_percent
        ));
    }
    Ok(())
}

/// `wmr gateway --iface IFACE --config FILE`.
pub fn gateway(
    iface: &str,
    config: &Path,
    log: Option<PathBuf>,
    duration_s: Option<f64>,
    report: Option<PathBuf>,
    time_scale: u32,
) -> Result<(), String> {
    let (cfg, scenario, plan) = GatewayConfig::load(config)?;
    let opts = GatewayOptions {
        iface: iface.to_string(),
        log,
        duration_s,
        report,
        time_scale,
    };
    let r = run_gateway(&cfg, &scenario, plan, &opts)?;
    println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    Ok(())
}

/// `wmr robot --iface IFACE [--scenario FILE]`.
pub fn robot(scenario: &Scenario, opts: &RobotOptions) -> Result<(), String> {
    println!("{}", run_robot(scenario, &Plan::wmr(), opts)?);
    Ok(())
}

/// `wmr replay LOG --config FILE`.
pub fn replay(log: &Path, config: &Path, time_scale: u32) -> Result<(), String> {
    let r = replay_log(log, config, time_scale)?;
    println!(
        "replay of {}: {} frames in; law torques logged {}, replayed {}, identical {}; \
         max |Δτ| = {:.3e} N·m",
        log.display(),
        r.rx_frames,
        r.logged_run_torques,
        r.replayed_run_torques,
        r.matching,
        r.max_abs_diff_nm
    );
    if let Some((i, a, b)) = r.first_mismatch {
        println!("first mismatch at command {i}: logged {a:?}, replayed {b:?}");
    }
    if r.reproduced() {
        println!("reproduced: yes");
        Ok(())
    } else {
        Err("the log is not reproduced".into())
    }
}
