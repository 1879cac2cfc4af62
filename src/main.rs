//! `wmr`: the command line of the slip-compensating controller.

use std::collections::BTreeMap;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod cli;

use clap::{Parser, Subcommand};

use wmr::can::drives::ProfileKind;
use wmr::can::gateway::{GatewayConfig, GatewayOptions, TelemetryRequest, run_gateway};
use wmr::can::profile::Wheels;
use wmr::can::protocol::{BusLoad, Plan};
use wmr::can::robot::{RobotOptions, run_robot};
use wmr::config::Scenario;
use wmr::laws::LawKind;
use wmr::sim::{
    DIVERGED_EXIT_CODE, LawReport, Run, RunEnd, claim_rows, claims_markdown, claims_text,
    compare_figure, estimator_table, figures_table, learning_table, run_figure, run_with_ablation,
    settling_table, simulate, write_csv,
};

#[derive(Parser)]
#[command(
    name = "wmr",
    version,
    about = "Slip-compensating motion control for differential-drive robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one law on a scenario: print its figures of merit, write a CSV and an SVG figure.
    Simulate {
        /// Scenario file (TOML); the built-in circle when absent.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Law: baseline, ch2, ch3, ch3-bl or ch4 (default: the scenario's `default_law`).
        #[arg(long)]
        law: Option<LawKind>,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Also write the run as MCAP telemetry (`<name>-<law>.mcap`) with a Foxglove layout
        /// beside it (`<name>-<law>.layout.json`).
        #[arg(long)]
        telemetry: bool,
        /// The telemetry's rate [Hz]: every control instant at or above the control rate.
        #[arg(long, default_value_t = 100.0)]
        telemetry_rate_hz: f64,
    },
    /// Run several laws on one scenario, print one table, draw them on shared axes.
    Compare {
        /// Scenario file (TOML); the built-in circle when absent.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Comma-separated laws.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "baseline,ch2,ch3,ch3-bl,ch4"
        )]
        laws: Vec<LawKind>,
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print one JSON object on stdout instead of the table.
        #[arg(long)]
        json: bool,
        /// Set a field of the scenario file by its dotted name to a TOML value
        /// (`actuator.torque_limit_nm=10`); repeatable; needs --scenario.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The dissertation's six claims on one scenario: each condition's ratio, its bound, and
    /// whether it holds (every law run once, as `compare` runs it).
    Claims {
        /// Scenario file (TOML); the built-in circle when absent.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Print the table in markdown (as the README shows it) instead of text.
        #[arg(long)]
        markdown: bool,
    },
    /// Print the scenario's target as CSV (t_s, x_m, y_m, vx_m_s, vy_m_s, ax_m_s2, ay_m_s2), every
    /// `step_s` over the run, or at the knots of a file target's spline.
    Target {
        /// Scenario file (TOML); the built-in circle when absent.
        #[arg(long)]
        scenario: Option<PathBuf>,
        #[arg(long, default_value_t = 0.1)]
        step_s: f64,
        /// At the knots of a file target (its samples, or its waypoints at their times).
        #[arg(long)]
        knots: bool,
        /// Also the wheels of exact tracking on the nominal robot (wheel_r_rad_s,
        /// wheel_l_rad_s, wheel_r_rad_s2, wheel_l_rad_s2), every `step_s`.
        #[arg(long, conflicts_with = "knots")]
        wheels: bool,
    },
    /// Monte Carlo over a distribution of scenarios (TOML): every law on every sample, JSON
    /// lines, a summary of the claims and the laws, an SVG.
    Campaign(cli::campaign::Args),
    /// Package the FMUs: WmrController and WmrRobot, FMI 2.0 and 3.0, from the one library.
    Fmu {
        /// Output folder.
        #[arg(long, default_value = "target/fmu")]
        out: PathBuf,
        /// The shared library to package (default: libwmr_fmu.so next to this binary, which
        /// `cargo build --release -p wmr-fmu` writes).
        #[arg(long)]
        library: Option<PathBuf>,
        /// Bake this scenario file into the FMUs: their default configuration and start values.
        #[arg(long)]
        scenario: Option<PathBuf>,
    },
    /// CAN: the worst-case bus load the DBC's cycle times give (fails above the limit).
    BusLoad {
        /// DBC file (default: the built-in can-dbc/wmr.dbc).
        #[arg(long)]
        dbc: Option<PathBuf>,
        /// A gateway config: the load with its drive profile's frames.
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long, default_value_t = 50.0)]
        limit_percent: f64,
    },
    /// CAN: run a law on the bus (SocketCAN) until SIGINT/SIGTERM.
    Gateway {
        #[arg(long)]
        iface: String,
        /// Gateway config (TOML: scenario, law, dbc, rt_priority).
        #[arg(long)]
        config: PathBuf,
        /// candump log of every frame in and out.
        #[arg(long)]
        log: Option<PathBuf>,
        /// Stop after this many seconds.
        #[arg(long)]
        duration_s: Option<f64>,
        /// Write the run's report (figures, counters, latency) as JSON.
        #[arg(long)]
        report: Option<PathBuf>,
        #[command(flatten)]
        telemetry: GatewayTelemetry,
        #[command(flatten)]
        bus_time: BusTime,
    },
    /// CAN: the simulated robot (both motor drivers, IMU, localization) on the bus.
    Robot {
        #[arg(long)]
        iface: String,
        /// A gateway config: the robot's drives are the ones it describes (profile, wheels,
        /// DBC); the `wmr` drives when absent.
        #[arg(long)]
        config: Option<PathBuf>,
        /// The drives' protocol (default: the config's): wmr, odrive, cia402.
        #[arg(long)]
        profile: Option<ProfileKind>,
        /// Scenario file (TOML); the built-in circle when absent.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Inject a fault: KIND@START_MS+COUNT (drop-enc, bad-crc, stale-counter, silence,
        /// bad-length, out-of-range); repeatable.
        #[arg(long)]
        fault: Vec<String>,
        #[arg(long)]
        duration_s: Option<f64>,
        #[arg(long)]
        log: Option<PathBuf>,
        /// CSV of the true trajectory.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Step when the command arrives, not on the clock (closed loop independent of speed).
        #[arg(long)]
        lockstep: bool,
        /// Also play the planner: stream the scenario's target on the bus (`WMR_Target`,
        /// `WMR_TargetMotion`), for a gateway whose config says `target = "bus"`.
        #[arg(long)]
        planner: bool,
        #[command(flatten)]
        bus_time: BusTime,
    },
    /// CAN: feed a gateway's candump log through the law; check it reproduces the torques.
    Replay {
        log: PathBuf,
        #[arg(long)]
        config: PathBuf,
        #[command(flatten)]
        telemetry: GatewayTelemetry,
        #[command(flatten)]
        bus_time: BusTime,
    },
}

/// A gateway run's telemetry (`wmr gateway`, `wmr replay`).
#[derive(clap::Args)]
struct GatewayTelemetry {
    /// Write the steps the law ran (pose, target, errors, torques, estimator) and the
    /// gateway's state per drive cycle as MCAP telemetry, its Foxglove layout beside it
    /// (`<stem>.layout.json`).
    #[arg(long)]
    telemetry: Option<PathBuf>,
    /// The telemetry's rate [Hz]: every step at or above the control rate; every change of
    /// the gateway's state whatever the rate.
    #[arg(long, default_value_t = 100.0)]
    telemetry_rate_hz: f64,
}

impl GatewayTelemetry {
    fn request(&self) -> Result<Option<TelemetryRequest>, String> {
        let Some(path) = &self.telemetry else {
            return Ok(None);
        };
        Ok(Some(TelemetryRequest {
            path: path.clone(),
            rate: telemetry_rate(self.telemetry_rate_hz)?,
        }))
    }
}

/// The bus's time scale, shared by the CAN commands.
#[derive(clap::Args)]
struct BusTime {
    /// Wall-clock slow-down of the bus: 1 = real time; larger for emulators too slow
    /// for the control rate (timeouts and periods stretch, the law's dt does not).
    #[arg(long, default_value_t = 1)]
    time_scale: u32,
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::Diverged) => ExitCode::from(DIVERGED_EXIT_CODE),
        Err(message) => {
            eprintln!("wmr: {message}");
            ExitCode::FAILURE
        }
    }
}

/// How a command that ran ended: `Diverged` when a law it ran diverged (exit code
/// [`DIVERGED_EXIT_CODE`], after its outputs are written).
enum Outcome {
    Done,
    Diverged,
}

impl Outcome {
    fn of(reports: &[LawReport]) -> Outcome {
        if reports.iter().any(|r| r.status == RunEnd::Diverged) {
            Outcome::Diverged
        } else {
            Outcome::Done
        }
    }
}

/// The learning table after a blank line, when some law completed.
fn print_learning(reports: &[LawReport]) {
    for table in [
        learning_table(reports),
        settling_table(reports),
        estimator_table(reports),
    ] {
        if !table.is_empty() {
            print!("\n{table}");
        }
    }
}

/// What the target asks of the wheels against `[wheel_limits]`, and the re-timing it took.
fn print_wheels(sc: &Scenario) {
    let Some(limits) = sc.wheel_limits else {
        return;
    };
    let asked = |d: &wmr::model::WheelDemand| {
        format!(
            "{:.3} rad/s (t = {:.2} s), {:.3} rad/s² (t = {:.2} s)",
            d.max_speed_rad_s, d.speed_at_s, d.max_accel_rad_s2, d.accel_at_s
        )
    };
    let limits = format!(
        "limits {} rad/s, {} rad/s²",
        limits.max_speed_rad_s, limits.max_accel_rad_s2
    );
    match &sc.retimed {
        Some(r) => println!(
            "wheels: the target file asks {} of a wheel, beyond the {limits}: re-timed ×{:.4} \
             (time scale {} → {:.6}), now {}",
            asked(&r.declared_demand),
            r.scale / r.declared_scale,
            r.declared_scale,
            r.scale,
            asked(&sc.wheel_demand())
        ),
        None => println!(
            "wheels: the target asks {} of a wheel, within the {limits}",
            asked(&sc.wheel_demand())
        ),
    }
}

fn run(cli: Cli) -> Result<Outcome, String> {
    match cli.command {
        Command::Simulate {
            scenario,
            law,
            out,
            telemetry,
            telemetry_rate_hz,
        } => {
            let sc = load(scenario.as_deref())?;
            let every = telemetry
                .then(|| telemetry_rate(telemetry_rate_hz))
                .transpose()?
                .map(|r| r.every(sc.control_period_s));
            let law = law.unwrap_or(sc.default_law);
            let run = simulate(&sc, law).map_err(|e| e.to_string())?;
            let report = LawReport::of(&run, &sc);
            fs::create_dir_all(&out)
                .map_err(|e| format!("cannot create `{}`: {e}", out.display()))?;
            let stem = format!("{}-{}", sc.name, law);
            let csv = write_run_csv(&out, &stem, &run)?;
            let svg = write_text(
                &out.join(format!("{stem}.svg")),
                &run_figure(&sc.name, &run),
            )?;
            println!(
                "scenario {} ({}), law {law}, {} s at {} s control period",
                sc.name, sc.description, sc.duration_s, sc.control_period_s
            );
            println!("reference robot (chosen values, not the dissertation's)");
            print_wheels(&sc);
            println!();
            let reports = [report];
            print!("{}", figures_table(&reports));
            print_learning(&reports);
            println!("\nwrote {} and {}", csv.display(), svg.display());
            if let Some(every) = every {
                write_run_telemetry(&out, &stem, &run, every)?;
            }
            Ok(Outcome::of(&reports))
        }
        Command::Compare {
            scenario,
            laws,
            out,
            json,
            set,
        } => {
            let sc = load_with(scenario.as_deref(), &set)?;
            let (runs, reports): (Vec<Run>, Vec<LawReport>) = laws
                .iter()
                .map(|&law| run_with_ablation(&sc, law).map_err(|e| e.to_string()))
                .collect::<Result<Vec<_>, String>>()?
                .into_iter()
                .unzip();
            fs::create_dir_all(&out)
                .map_err(|e| format!("cannot create `{}`: {e}", out.display()))?;
            let svg = write_text(
                &out.join(format!("{}-compare.svg", sc.name)),
                &compare_figure(&sc.name, &runs),
            )?;
            for run in &runs {
                write_run_csv(&out, &format!("{}-{}", sc.name, run.law), run)?;
            }
            if json {
                let laws: BTreeMap<&str, &LawReport> =
                    reports.iter().map(|r| (r.law.name(), r)).collect();
                // Non-finite figures as "NaN"/"inf" strings; null only means "does not apply".
                let laws = wmr::sim::json::to_value(&laws).map_err(|e| e.to_string())?;
                let doc = serde_json::json!({ "scenario": sc.name, "laws": laws });
                println!("{doc}");
            } else {
                println!(
                    "scenario {} ({}): reference robot (chosen values, not the dissertation's)",
                    sc.name, sc.description
                );
                print_wheels(&sc);
                println!();
                print!("{}", figures_table(&reports));
                print_learning(&reports);
                println!(
                    "\nwrote {} and one CSV per law in {}",
                    svg.display(),
                    out.display()
                );
            }
            Ok(Outcome::of(&reports))
        }
        Command::Claims { scenario, markdown } => {
            let sc = load(scenario.as_deref())?;
            let reports = LawKind::ALL
                .iter()
                .map(|&law| Ok(LawReport::of(&simulate(&sc, law)?, &sc)))
                .collect::<Result<Vec<_>, wmr::laws::LawError>>()
                .map_err(|e| e.to_string())?;
            let rows = claim_rows(&reports).map_err(|e| e.to_string())?;
            if markdown {
                print!("{}", claims_markdown(&rows));
            } else {
                println!("scenario {} ({})\n", sc.name, sc.description);
                print!("{}", claims_text(&rows));
            }
            Ok(Outcome::of(&reports))
        }
        Command::Target {
            scenario,
            step_s,
            knots,
            wheels,
        } => {
            let sc = load(scenario.as_deref())?;
            print!("{}", target_csv(&sc, step_s, knots, wheels)?);
            Ok(Outcome::Done)
        }
        Command::Campaign(args) => cli::campaign::campaign(&args).map(|()| Outcome::Done),
        Command::Fmu {
            out,
            library,
            scenario,
        } => {
            let library = match library {
                Some(l) => l,
                None => wmr::fmi::package::default_library().map_err(|e| e.to_string())?,
            };
            let written = wmr::fmi::package::write_fmus(&library, &out, scenario.as_deref())
                .map_err(|e| e.to_string())?;
            for path in written {
                println!("wrote {}", path.display());
            }
            let elf = fs::read(&library)
                .map_err(|e| format!("cannot read `{}`: {e}", library.display()))?;
            match wmr::fmi::package::required_glibc(&elf) {
                Some((major, minor)) => println!(
                    "their binary ({}) loads on glibc {major}.{minor} and newer{}",
                    library.display(),
                    if (major, minor) > (2, 17) {
                        "; for glibc 2.17 (RHEL/CentOS 7), package the zigbuild library \
                         scripts/test-fmu builds (see docs/fmu.md)"
                    } else {
                        ""
                    }
                ),
                None => println!(
                    "their binary ({}) names no glibc version",
                    library.display()
                ),
            }
            Ok(Outcome::Done)
        }
        Command::BusLoad {
            dbc,
            config,
            limit_percent,
        } => bus_load(dbc.as_deref(), config.as_deref(), limit_percent).map(|()| Outcome::Done),
        Command::Gateway {
            iface,
            config,
            log,
            duration_s,
            report,
            telemetry,
            bus_time,
        } => {
            let loaded = GatewayConfig::load(&config).map_err(|e| e.to_string())?;
            let telemetry = telemetry.request()?;
            let opts = GatewayOptions {
                iface,
                log,
                duration_s,
                report,
                telemetry,
                time_scale: bus_time.time_scale,
            };
            let r = run_gateway(&loaded, &opts, |notes| {
                for n in notes {
                    eprintln!("wmr gateway: {n}");
                }
                eprintln!("wmr gateway: ready on {}", opts.iface);
            })
            .map_err(|e| e.to_string())?;
            println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
            Ok(Outcome::Done)
        }
        Command::Robot {
            iface,
            config,
            profile,
            scenario,
            fault,
            duration_s,
            log,
            trace,
            bus_time,
            lockstep,
            planner,
        } => {
            let (plan, drives) = match &config {
                Some(c) => {
                    let l = GatewayConfig::load(c).map_err(|e| e.to_string())?;
                    (l.plan, (l.config.profile, l.config.wheels, l.config.sync))
                }
                None => (
                    Plan::wmr(),
                    (ProfileKind::Wmr, Wheels::default(), Default::default()),
                ),
            };
            let opts = RobotOptions {
                iface,
                faults: fault,
                duration_s,
                log,
                trace,
                time_scale: bus_time.time_scale,
                lockstep,
                profile: profile.unwrap_or(drives.0),
                wheels: drives.1,
                sync: drives.2,
                planner,
            };
            let r =
                run_robot(&load(scenario.as_deref())?, &plan, &opts).map_err(|e| e.to_string())?;
            println!("{r}");
            Ok(Outcome::Done)
        }
        Command::Replay {
            log,
            config,
            telemetry,
            bus_time,
        } => replay(&log, &config, bus_time.time_scale, &telemetry).map(|()| Outcome::Done),
    }
}

/// `wmr target`: the target's motion as CSV, each number in its shortest exact form.
fn target_csv(sc: &Scenario, step_s: f64, knots: bool, wheels: bool) -> Result<String, String> {
    use std::fmt::Write as _;
    let times: Vec<f64> = if knots {
        match &sc.target {
            wmr::model::Trajectory::File(f) => f.knot_times_s().to_vec(),
            _ => return Err("`--knots`: the scenario's target is not a file".into()),
        }
    } else {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(format!("`--step-s` must be finite and > 0, got {step_s}"));
        }
        let n = (sc.duration_s / step_s).floor() as u64;
        (0..=n).map(|i| i as f64 * step_s).collect()
    };
    let mut out = String::from("t_s,x_m,y_m,vx_m_s,vy_m_s,ax_m_s2,ay_m_s2");
    out.push_str(if wheels {
        ",wheel_r_rad_s,wheel_l_rad_s,wheel_r_rad_s2,wheel_l_rad_s2\n"
    } else {
        "\n"
    });
    let geometry = sc.tracking_geometry();
    let mut motion =
        wheels.then(|| wmr::model::wheel_motion(&sc.target, &geometry, sc.duration_s, step_s));
    for t in times {
        let d = sc.target.at(t);
        let _ = write!(
            out,
            "{t},{},{},{},{},{},{}",
            d.pos_m.x, d.pos_m.y, d.vel_m_s.x, d.vel_m_s.y, d.acc_m_s2.x, d.acc_m_s2.y
        );
        if let Some(w) = motion.as_mut().and_then(Iterator::next) {
            let _ = write!(
                out,
                ",{},{},{},{}",
                w.speed_rad_s.x, w.speed_rad_s.y, w.accel_rad_s2.x, w.accel_rad_s2.y
            );
        }
        out.push('\n');
    }
    Ok(out)
}

/// `wmr bus-load`: the worst-case load the DBC's cycle times (and a profile's drives) put on
/// the bus.
fn bus_load(dbc: Option<&Path>, config: Option<&Path>, limit_percent: f64) -> Result<(), String> {
    let (plan, load) = match config {
        Some(c) => {
            let l = GatewayConfig::load(c).map_err(|e| e.to_string())?;
            let load = l
                .config
                .profile
                .bus_load(&l.plan, &l.config.wheels)
                .map_err(|e| e.to_string())?;
            (l.plan, load)
        }
        None => {
            let plan = Plan::load(dbc).map_err(|e| e.to_string())?;
            let load = BusLoad::of(&plan);
            (plan, load)
        }
    };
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

/// `wmr replay LOG --config FILE`.
fn replay(
    log: &Path,
    config: &Path,
    time_scale: u32,
    telemetry: &GatewayTelemetry,
) -> Result<(), String> {
    let request = telemetry.request()?;
    let r = wmr::can::replay::replay(log, config, time_scale, request.as_ref())
        .map_err(|e| e.to_string())?;
    if let Some(t) = &request {
        println!(
            "wrote {} (the replayed steps; its layout beside it)",
            t.path.display()
        );
    }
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
    match r.ticks_logged {
        0 => println!("ticks: none in the log (made at whole control periods)"),
        n => println!("ticks: {n} from the log"),
    }
    let j = r.time_jumps;
    if j.any() {
        println!(
            "time jumps in the log: {} forward (> {} periods), {} backward, largest {:.6} s; \
             not ticked through",
            j.forward,
            wmr::can::replay::JUMP_PERIODS,
            j.backward,
            j.largest_us as f64 / 1e6
        );
    }
    if r.reproduced() {
        println!("reproduced: yes");
        Ok(())
    } else {
        Err("the log is not reproduced".into())
    }
}

fn load(scenario: Option<&Path>) -> Result<Scenario, String> {
    match scenario {
        Some(path) => Scenario::load(path).map_err(|e| e.to_string()),
        None => Ok(Scenario::builtin_circle()),
    }
}

/// The scenario with `--set KEY=VALUE` applied to its file's table (its `base` resolved).
fn load_with(scenario: Option<&Path>, set: &[String]) -> Result<Scenario, String> {
    if set.is_empty() {
        return load(scenario);
    }
    let path = scenario.ok_or("--set needs --scenario")?;
    let mut table = Scenario::resolved_table(path).map_err(|e| e.to_string())?;
    for assignment in set {
        let bad = |why: String| format!("--set `{assignment}`: {why}");
        let (key, text) = assignment
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=VALUE".into()))?;
        let value = toml::from_str::<toml::Table>(&format!("value = {text}"))
            .map_err(|e| bad(format!("not a TOML value: {e}")))?
            .remove("value")
            .ok_or_else(|| bad("no value".into()))?;
        let mut names: Vec<&str> = key.trim().split('.').collect();
        let last = names.pop().unwrap_or_default();
        let mut at = &mut table;
        for name in names {
            at = at
                .entry(name)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| bad(format!("`{name}` is not a table")))?;
        }
        at.insert(last.to_owned(), value);
    }
    Scenario::from_table_at(table, path).map_err(|e| e.to_string())
}

fn write_run_csv(out: &Path, stem: &str, run: &Run) -> Result<PathBuf, String> {
    let path = out.join(format!("{stem}.csv"));
    let file =
        fs::File::create(&path).map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    write_csv(run, &mut BufWriter::new(file))
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    Ok(path)
}

/// `--telemetry-rate-hz`, checked.
fn telemetry_rate(rate_hz: f64) -> Result<wmr::sim::TelemetryRate, String> {
    wmr::sim::TelemetryRate::hz(rate_hz)
        .map_err(|_| format!("`--telemetry-rate-hz` = {rate_hz}: a positive rate"))
}

/// The run as MCAP telemetry and the Foxglove layout that shows it; prints what it wrote.
fn write_run_telemetry(out: &Path, stem: &str, run: &Run, every: usize) -> Result<(), String> {
    let path = out.join(format!("{stem}.mcap"));
    let (summary, layout) =
        wmr::sim::write_telemetry_file(&run.samples, &path, every).map_err(|e| e.to_string())?;
    print_telemetry(&path, &summary, &layout);
    Ok(())
}

fn print_telemetry(path: &Path, summary: &wmr::sim::TelemetrySummary, layout: &Path) {
    let topics: Vec<String> = summary
        .topics
        .iter()
        .map(|(topic, n)| format!("{topic} {n}"))
        .collect();
    println!(
        "wrote {} (messages: {}) and {} (Foxglove: Import layout)",
        path.display(),
        topics.join(", "),
        layout.display()
    );
}

fn write_text(path: &Path, text: &str) -> Result<PathBuf, String> {
    fs::write(path, text).map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    Ok(path.to_path_buf())
}
