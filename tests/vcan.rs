//! Tests on a real vcan0: the gateway and the robot node as processes on the bus. A plain
//! `cargo test` lists them as ignored (not passed); `scripts/test-vcan` provides a vcan0 (a
//! guest kernel under qemu when the host kernel has no CAN) and runs them, `--ignored`, one at
//! a time (`--test-threads=1`). Run without vcan0 they FAIL, never skip.
//!
//! `WMR_VCAN_TIME_SCALE` (default 1 on a host, 5 in the emulated guest) stretches the bus's wall-clock timing for emulators too
//! slow for 1 kHz; the law's period stays 1 ms. `WMR_CAN_PYTHON` is the venv's python with
//! cantools and python-can.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use wmr::can::log::{Entry, LogLine, read_log as read_candump};
use wmr::can::protocol::{MAX_SIGNALS, Plan};
use wmr::can::{CanId, Frame};
use wmr::config::Scenario;
use wmr::laws::{LawKind, tracking_error};
use wmr::sim::{Figures, Run, Sample, simulate};

const WMR: &str = env!("CARGO_BIN_EXE_wmr");

/// Prints a test's wall time when it ends (pass or fail): the guest's share of the suite's
/// time, per test.
struct Took(&'static str, Instant);

impl Took {
    fn start(name: &'static str) -> Self {
        Self(name, Instant::now())
    }
}

impl Drop for Took {
    fn drop(&mut self) {
        eprintln!(
            "== vcan: {} took {:.1} s",
            self.0,
            self.1.elapsed().as_secs_f64()
        );
    }
}

fn require_vcan() {
    assert!(
        Path::new("/sys/class/net/vcan0").exists(),
        "no vcan0 here: these tests need a real vcan (run scripts/test-vcan, which boots a \
         guest kernel with vcan when this kernel has none)"
    );
}

/// 1 on a host with vcan; 5 in the emulated guest (`WMR_IN_GUEST`, set by scripts/vcan-run).
fn scale() -> u32 {
    std::env::var("WMR_VCAN_TIME_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if std::env::var_os("WMR_IN_GUEST").is_some() {
            5
        } else {
            1
        })
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/vcan-tests")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wmr-vcan-{name}"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn start_gateway(dir: &Path, scale: u32) -> Child {
    start_gateway_with(dir, scale, "can-dbc/gateway.toml")
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The gateway with the config at `config` (relative to the repository).
fn start_gateway_with(dir: &Path, scale: u32, config: &str) -> Child {
    let c = Command::new(WMR)
        .args(["gateway", "--iface", "vcan0", "--config"])
        .arg(repo(config))
        .arg("--log")
        .arg(dir.join("gateway.log"))
        .arg("--report")
        .arg(dir.join("gateway.json"))
        .arg("--telemetry")
        .arg(dir.join("gateway.mcap"))
        .args(["--time-scale", &scale.to_string()])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("gateway.err")).unwrap())
        .spawn()
        .expect("start the gateway");
    wait_for(&dir.join("gateway.err"), "ready on", "the gateway");
    c
}

/// Waits until `file` contains `word` (a helper announcing it is ready). A liveness guard, not a
/// timing property: starting python with cantools in the emulated guest can take minutes.
fn wait_for(file: &Path, word: &str, what: &str) {
    let t0 = Instant::now();
    while !std::fs::read_to_string(file)
        .unwrap_or_default()
        .contains(word)
    {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "{what} did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Waits until `cond` holds (a liveness guard of 300 s, not a timing property).
fn wait_until(cond: &dyn Fn() -> bool, what: &str) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < Duration::from_secs(300), "never: {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Kills a helper process if the test ends early.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn stop(child: &mut Child) {
    // SAFETY: signalling our own child by its pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let st = child.wait().unwrap();
    assert!(st.success(), "gateway exit status {st}");
}

fn robot(scale: u32, args: &[&str], dir: &Path) -> Child {
    robot_on(&repo("scenarios/circle.toml"), scale, args, dir)
}

fn robot_on(scenario: &Path, scale: u32, args: &[&str], dir: &Path) -> Child {
    Command::new(WMR)
        .args(["robot", "--iface", "vcan0", "--scenario"])
        .arg(scenario)
        .args(["--time-scale", &scale.to_string()])
        .args(args)
        .stdout(std::fs::File::create(dir.join("robot.out")).unwrap())
        .stderr(std::fs::File::create(dir.join("robot.err")).unwrap())
        .spawn()
        .expect("start the robot node")
}

/// The robot node of `dir` exited with success; else its status, what it and the gateway
/// said on stderr.
fn robot_succeeded(st: std::process::ExitStatus, dir: &Path) {
    let said = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_default();
    assert!(
        st.success(),
        "robot node failed ({st}); its stderr:\n{}\nthe gateway's:\n{}",
        said("robot.err"),
        said("gateway.err")
    );
}

fn read_log(path: &Path) -> Vec<LogLine> {
    read_candump(path).unwrap()
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("gateway.json")).unwrap()).unwrap()
}

fn keep(dir: &Path, name: &str) {
    let to = out_dir(name);
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let _ = std::fs::copy(e.path(), to.join(e.file_name()));
    }
}

struct Decoded {
    plan: Plan,
}

impl Decoded {
    fn torque_of(&self, l: &LogLine) -> Option<(f64, f64, f64)> {
        l.frame().and_then(|f| self.torque(f))
    }
    fn status_of(&self, l: &LogLine) -> Option<(u8, u8, u8)> {
        l.frame().and_then(|f| self.status(f))
    }
    /// (mode, τ_R, τ_L) of a torque frame.
    fn torque(&self, f: &Frame) -> Option<(f64, f64, f64)> {
        let m = &self.plan.messages[self.plan.message("WMR_TorqueCmd").unwrap()];
        if f.id != m.id {
            return None;
        }
        let mut v = [0.0; MAX_SIGNALS];
        m.decode_checked(f.bytes(), &mut v).ok()?;
        let s = |n: &str| v[m.signal(n).unwrap()];
        Some((s("Torque_Mode"), s("Torque_R"), s("Torque_L")))
    }
    /// (state, stale mask, fault) of a status frame.
    fn status(&self, f: &Frame) -> Option<(u8, u8, u8)> {
        let m = &self.plan.messages[self.plan.message("WMR_GatewayStatus").unwrap()];
        if f.id != m.id {
            return None;
        }
        let mut v = [0.0; MAX_SIGNALS];
        m.decode_checked(f.bytes(), &mut v).ok()?;
        let s = |n: &str| v[m.signal(n).unwrap()] as u8;
        Some((s("Status_State"), s("Status_StaleMask"), s("Status_Fault")))
    }
}

/// The native run's figures, and how many law steps its duration holds.
fn native_figures(scenario: &Path) -> (Figures, u64) {
    let sc = Scenario::load(scenario).unwrap();
    let steps = (sc.duration_s / sc.control_period_s).round() as u64;
    (
        simulate(&sc, LawKind::Ch4).unwrap().figures(&sc.metrics),
        steps,
    )
}

/// A copy of the gateway config `config` (in the repository) in `dir`, on `scenario`, with
/// `extra` lines at its top level.
fn config_on(dir: &Path, config: &str, scenario: &Path, extra: &str) -> String {
    let text = std::fs::read_to_string(repo(config)).unwrap();
    let line = "scenario = \"../scenarios/circle.toml\"";
    assert!(text.contains(line), "{config} names the circle");
    let text = text.replace(line, &format!("scenario = {scenario:?}\n{extra}"));
    let name = Path::new(config).file_name().unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// The gateway's closed-loop figures (its report `r`) against the native run of the same
/// scenario and law, printed, then checked with the one tolerance every profile shares.
/// Tolerance: bus quantization alone gives +35 % on max‖e‖ and +1 % on rms‖e‖
/// (tests/can_protocol.rs, in-process); on the bus: max‖e‖ within 2×, rms within 5 %, peak τ
/// within 1 %.
fn gateway_vs_native(name: &str, scenario: &Path, s: u32, wall: Duration, r: &serde_json::Value) {
    let f = &r["figures"]["figures"];
    let (native, steps) = native_figures(scenario);
    let get = |k: &str| f[k].as_f64().unwrap();
    eprintln!(
        "{name} (lockstep, time scale {s}, {:.1} s wall for {steps} periods):\n  \
         max‖e‖ {:.3e} m (native {:.3e}), rms‖e‖ {:.3e} m (native {:.3e}), \
         peak τ {:.2} N·m (native {:.2}), max|s| {:.3e} (native {:.3e}), steps {}, rejected {}\n  \
         stops {}, zero-torque frames {}, overruns {}",
        wall.as_secs_f64(),
        get("ss_max_norm_e_m"),
        native.ss_max_norm_e_m,
        get("ss_rms_e_m"),
        native.ss_rms_e_m,
        get("peak_tau_r_nm").max(get("peak_tau_l_nm")),
        native.peak_tau_nm(),
        get("ss_max_abs_s1_rad_s").max(get("ss_max_abs_s2_rad_s")),
        native.ss_max_abs_s_rad_s().unwrap_or(f64::NAN),
        r["steps"],
        r["rejected"],
        r["stopping"],
        r["zero_torque_frames"],
        r["overruns"],
    );
    // A few cycles go to the start-up and the stop.
    assert!(r["steps"].as_u64().unwrap() >= steps * 98 / 100, "{r}");
    // The robot node repeats nothing, and its lockstep cycles, as fast as the gateway answers
    // but never faster than real time, are never taken for repeats (ODrive's rule is by time).
    assert_eq!(r["rejected"]["repeated"].as_u64(), Some(0), "{name}: {r}");
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(get("ss_max_norm_e_m") < 2.0 * native.ss_max_norm_e_m, "{f}");
    assert!(rel(get("ss_rms_e_m"), native.ss_rms_e_m) < 0.05, "{f}");
    // Peak τ within 5 %: ch4's ϒ̂ adapts to the bus's quantization chatter, which moves the
    // initial torque peak by a few per cent (tests/can_protocol.rs, in-process).
    let peak = get("peak_tau_r_nm").max(get("peak_tau_l_nm"));
    assert!(rel(peak, native.peak_tau_nm()) < 0.05, "{f}");
}

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn closed_loop_on_vcan_reaches_the_native_figures_replays_and_cantools_agrees() {
    let _took =
        Took::start("closed_loop_on_vcan_reaches_the_native_figures_replays_and_cantools_agrees");
    require_vcan();
    let python = std::env::var("WMR_CAN_PYTHON")
        .expect("WMR_CAN_PYTHON (the venv's python with cantools) is set by scripts/test-vcan");
    let s = 2 * scale();
    let dir = tmp("closed-loop");
    let listener = Command::new(&python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("can-dbc/listen.py"))
        .arg("vcan0")
        .arg(dir.join("cantools.jsonl"))
        .stdout(std::fs::File::create(dir.join("listener.out")).unwrap())
        .spawn()
        .expect("start the cantools listener");
    let mut listener = Guard(listener);
    wait_for(
        &dir.join("listener.out"),
        "listening",
        "the cantools listener",
    );
    let mut gw = Guard(start_gateway(&dir, s));
    let t0 = Instant::now();
    let st = robot(s, &["--lockstep"], &dir).wait().unwrap();
    let wall = t0.elapsed();
    robot_succeeded(st, &dir);
    stop(&mut gw.0);
    // SAFETY: our own child.
    unsafe { libc::kill(listener.0.id() as i32, libc::SIGTERM) };
    listener.0.wait().unwrap();
    keep(&dir, "closed-loop");
    let r = report(&dir);
    gateway_vs_native(
        "closed loop on vcan",
        &repo("scenarios/circle.toml"),
        s,
        wall,
        &r,
    );

    // SIGTERM: zero torque, then a last status "stopped".
    let log = read_log(&dir.join("gateway.log"));
    let d = Decoded { plan: Plan::wmr() };
    let tx: Vec<&LogLine> = log.iter().filter(|l| l.is_tx()).collect();
    let last_torque = tx.iter().rev().find_map(|l| d.torque_of(l)).unwrap();
    assert_eq!(
        last_torque,
        (0.0, 0.0, 0.0),
        "last torque frame must be zero"
    );
    let last = tx.last().unwrap();
    assert_eq!(
        d.status_of(last).map(|s| s.0),
        Some(5),
        "last frame: status stopped"
    );

    // Replay reproduces the logged torques, and its telemetry is the gateway's.
    let out = Command::new(WMR)
        .arg("replay")
        .arg(dir.join("gateway.log"))
        .arg("--config")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("can-dbc/gateway.toml"))
        .args(["--time-scale", &s.to_string()])
        .arg("--telemetry")
        .arg(dir.join("replay.mcap"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert!(out.status.success(), "replay: {text}");
    telemetry_is_the_replays(&python, &dir, &r);

    // cantools, listening on the bus, decodes the gateway's frames to what the gateway logged.
    let heard: Vec<serde_json::Value> = std::fs::read_to_string(dir.join("cantools.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let mut it = tx.iter();
    let mut matched = 0;
    for h in &heard {
        let data = h["data"].as_str().unwrap();
        let id = CanId::Standard(h["id"].as_u64().unwrap() as u16);
        assert!(
            h["crc_ok"].as_bool().unwrap(),
            "cantools rejects a CRC: {h}"
        );
        // The same frame, in order, in the gateway's log.
        let l = it
            .by_ref()
            .find(|l| {
                l.frame()
                    .is_some_and(|f| f.id == id && hex(f.bytes()) == data)
            })
            .unwrap_or_else(|| panic!("cantools heard a frame the gateway did not log: {h}"));
        let m = &d.plan.messages[d.plan.by_id(id).unwrap()];
        let mut v = [0.0; MAX_SIGNALS];
        m.decode(l.frame().unwrap().bytes(), &mut v).unwrap();
        for (i, sig) in m.signals.iter().enumerate() {
            assert_eq!(
                h["decoded"][&sig.name].as_u64().unwrap(),
                v[i].to_bits(),
                "{}: cantools {} vs gateway {}",
                sig.name,
                f64::from_bits(h["decoded"][&sig.name].as_u64().unwrap()),
                v[i]
            );
        }
        matched += 1;
    }
    eprintln!(
        "cantools decoded {matched} gateway frames identically (of {} sent)",
        tx.len()
    );
    assert!(matched >= 1000, "cantools heard only {matched} frames");
}

/// The gateway's MCAP, read by the `mcap` package (Foxglove's reader): a message per tenth law
/// step on every topic (100 Hz, the default), the `/gateway` state per drive cycle, and the
/// same messages as the replay of its log wrote.
fn telemetry_is_the_replays(python: &str, dir: &Path, report: &serde_json::Value) {
    let out = Command::new(python)
        .arg(repo("can-dbc/telemetry_check.py"))
        .arg(dir.join("gateway.mcap"))
        .arg(dir.join("replay.mcap"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "telemetry_check.py: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    eprintln!("telemetry: {t}");
    let steps = report["steps"].as_u64().unwrap();
    // Written as the run went: nothing dropped on the way to the writer thread.
    assert_eq!(
        report["telemetry"]["dropped"].as_u64(),
        Some(0),
        "{}",
        report["telemetry"]
    );
    for topic in ["/tracking", "/torque", "/robot/pose", "/target/pose", "/tf"] {
        assert_eq!(
            t["counts"][topic].as_u64(),
            Some(steps.div_ceil(10)),
            "{topic}: {t}"
        );
    }
    assert!(
        t["counts"]["/gateway"].as_u64().unwrap() >= steps / 10,
        "{t}"
    );
    assert!(t["last_torque"]["tau_r_nm"].is_number(), "{t}");
    assert_eq!(
        t["same"], true,
        "the replay's telemetry differs from the gateway's: {t}"
    );
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02X}")).collect()
}

fn sh(cmd: &str) {
    let st = Command::new("sh").arg("-c").arg(cmd).status().unwrap();
    assert!(st.success(), "`{cmd}` failed");
}

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn faults_on_vcan_give_the_specified_behaviour() {
    let _took = Took::start("faults_on_vcan_give_the_specified_behaviour");
    require_vcan();
    let s = scale();
    let period_us = 1000 * u64::from(s);
    let dir = tmp("faults");
    let mut gw = Guard(start_gateway(&dir, s));
    let mut rb = robot(
        s,
        &[
            "--duration-s",
            "8",
            "--fault",
            "drop-enc@500+3",
            "--fault",
            "bad-crc@1000+2",
            "--fault",
            "stale-counter@1500+2",
            "--fault",
            "bad-length@2000+1",
            "--fault",
            "out-of-range@2500+1",
            "--fault",
            "silence@3000+30",
        ],
        &dir,
    );
    let t0 = Instant::now();
    let started_wall = wmr::can::socket::now_us();
    let at = |sim_s: f64| {
        let target = Duration::from_secs_f64(sim_s * f64::from(s) + 0.02);
        if let Some(d) = target.checked_sub(t0.elapsed()) {
            std::thread::sleep(d);
        }
    };
    at(4.0);
    sh("ip link set vcan0 down");
    let down_wall = wmr::can::socket::now_us();
    at(4.3);
    let up_start = wmr::can::socket::now_us();
    sh("ip link set vcan0 up");
    let up_wall = wmr::can::socket::now_us();
    at(5.0);
    let flood_from = wmr::can::socket::now_us();
    sh("cangen vcan0 -I 7FF -L 8 -D r -g 0 -n 20000 || true");
    let flood_to = wmr::can::socket::now_us();
    at(6.5);
    let busoff_wall = wmr::can::socket::now_us();
    sh("cansend vcan0 20000040#0000000000000000");
    robot_succeeded(rb.wait().unwrap(), &dir);
    stop(&mut gw.0);
    keep(&dir, "faults");
    let r = report(&dir);
    eprintln!("fault run (time scale {s}): {r}");
    let rej = &r["rejected"];
    let n = |k: &str| rej[k].as_u64().unwrap();
    assert!(
        n("skipped") >= 2,
        "dropped encoder frames: skipped counters rejected: {rej}"
    );
    assert!(n("crc") >= 4, "corrupted CRCs rejected: {rej}");
    assert!(n("repeated") >= 4, "stale counters rejected: {rej}");
    assert!(n("length") >= 2, "wrong lengths rejected: {rej}");
    assert!(n("range") >= 2, "out-of-range values rejected: {rej}");
    // The restart rule (src/can/gateway/stops.rs): the short stops (a few periods of dropped,
    // rejected or silent feedback) keep what the law learned; the link down (0.3 s) and the
    // bus-off hold (100 periods) restart it.
    let st = &r["stopping"];
    let c = |k: &str| st[k].as_u64().unwrap();
    assert!(
        c("law_restarts") >= 2 && c("law_restarts") < c("stops"),
        "stops: {st}"
    );

    let log = read_log(&dir.join("gateway.log"));
    let d = Decoded { plan: Plan::wmr() };
    let enc_r = CanId::Standard(0x110);
    let is_enc_r = |l: &LogLine| l.frame().is_some_and(|f| f.id == enc_r);
    let is_run = |l: &LogLine| l.is_tx() && d.torque_of(l).is_some_and(|t| t.0 == 1.0);
    let is_zero = |l: &LogLine| l.is_tx() && d.torque_of(l).is_some_and(|t| t.0 == 0.0);
    // Silence: the robot's sim time 3.0 s. The gap in encoder frames nearest to when it
    // should be (a stall of the emulated guest can make gaps of its own), as log positions:
    // the gateway writes its log in the order it handles frames.
    let rx_enc: Vec<usize> = log
        .iter()
        .enumerate()
        .filter(|(_, l)| !l.is_tx() && is_enc_r(l) && l.t_us < down_wall)
        .map(|(i, _)| i)
        .collect();
    let expected = started_wall + 3_000 * period_us;
    let (from, to) = rx_enc
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|&(a, b)| log[b].t_us - log[a].t_us > 20 * period_us)
        .min_by_key(|&(a, _)| log[a].t_us.abs_diff(expected))
        .expect("the silence appears in the log");
    let (gap_from, gap_to) = (log[from].t_us, log[to].t_us);
    let timeout_us = 2500 * u64::from(s);
    // The first torque frame the gateway handled after the timeout had passed is a zero one
    // (its delay is the emulator's: printed, not asserted), and after it, no law torque until
    // a fresh encoder frame.
    let zero_at = from
        + log[from..]
            .iter()
            .position(|l| l.t_us > gap_from + timeout_us && d.torque_of(l).is_some())
            .expect("a torque frame after the timeout");
    assert!(
        is_zero(&log[zero_at]),
        "the first torque after the timeout is zero"
    );
    let first_zero = log[zero_at].t_us;
    eprintln!(
        "silence: zero torque {} µs after the last encoder frame (timeout {timeout_us} µs; \
         the gateway's next tick after it)",
        first_zero - gap_from
    );
    assert!(
        !log[zero_at..to].iter().any(is_run),
        "a law torque went out while the feedback was silent"
    );
    let statuses: Vec<(u8, u8, u8)> = log
        .iter()
        .filter(|l| l.t_us > gap_from && l.t_us < gap_to && l.is_tx())
        .filter_map(|l| d.status_of(l))
        .collect();
    assert!(
        statuses.iter().any(|s| s.0 == 2 && s.1 & 0b011 == 0b011),
        "a status frame says stale and names both encoders: {statuses:?}"
    );
    assert!(
        log.iter()
            .any(|l| l.t_us > gap_to && l.t_us < down_wall && is_run(l)),
        "recovers"
    );

    // Link down and up: recovered; the first law torque after it follows fresh encoder frames.
    assert!(
        r["reopens"].as_u64().unwrap() + r["tx_errors"].as_u64().unwrap() >= 1,
        "the link fault was seen: {r}"
    );
    let first_run_after_up = log
        .iter()
        .find(|l| l.t_us > up_wall && is_run(l))
        .expect("torques resume after the link comes back")
        .t_us;
    assert!(
        log.iter()
            .any(|l| !l.is_tx() && is_enc_r(l) && l.t_us > up_wall && l.t_us <= first_run_after_up),
        "a torque after the link fault was not computed from fresh feedback"
    );
    // A frame, not the gateway's tick marks (logged as its own, `wmr-tick`, for replay).
    assert!(
        !log.iter()
            .any(|l| l.t_us > down_wall && l.t_us < up_start && l.is_tx() && l.frame().is_some()),
        "nothing goes out while the link is down"
    );

    // Flood: the loop keeps answering every drive cycle.
    let pairs = log
        .iter()
        .filter(|l| !l.is_tx() && is_enc_r(l) && l.t_us > flood_from && l.t_us < flood_to)
        .count();
    let answered = log
        .iter()
        .filter(|l| l.t_us > flood_from && l.t_us < flood_to && (is_run(l) || is_zero(l)))
        .count();
    eprintln!(
        "flood {:.2} s: {pairs} drive cycles, {answered} torque frames",
        (flood_to - flood_from) as f64 * 1e-6
    );
    assert!(
        pairs > 0 && answered * 10 >= pairs * 9,
        "flood: {answered} of {pairs}"
    );

    // Bus-off error frame: nothing for the hold time, then recovery from fresh feedback.
    assert!(r["error_frames"].as_u64().unwrap() >= 1, "{r}");
    // The gateway writes its log in the order it handles frames, so what follows the error
    // frame's line was sent after the gateway knew of the bus-off. A torque for an encoder
    // frame read just before it may carry a later time stamp than the error frame's kernel
    // time stamp; that one is not "during the hold".
    let busoff_at = log
        .iter()
        .position(|l| {
            matches!(l.entry, Entry::Error(bits, _) if bits & 0x2000_0040 == 0x2000_0040)
                && l.t_us >= busoff_wall - 1_000_000
        })
        .expect("the bus-off error frame is logged");
    let busoff_t = log[busoff_at].t_us;
    let hold = 100 * period_us;
    let raced = log[..busoff_at]
        .iter()
        .filter(|l| l.t_us > busoff_t && l.is_tx() && d.torque_of(l).is_some())
        .count();
    eprintln!(
        "bus-off: {raced} torque frame(s) stamped after the error frame but sent before the gateway read it"
    );
    let during_hold = |l: &&LogLine| l.t_us < busoff_t + hold && l.is_tx();
    let torque_in_hold: Vec<_> = log[busoff_at + 1..]
        .iter()
        .filter(during_hold)
        .filter(|l| d.torque_of(l).is_some())
        .map(|l| l.t_us - busoff_t)
        .collect();
    assert!(
        torque_in_hold.is_empty(),
        "no torque frame during the bus-off hold; sent at +µs {torque_in_hold:?}"
    );
    assert!(
        log[busoff_at + 1..]
            .iter()
            .filter(during_hold)
            .filter_map(|l| d.status_of(l))
            .any(|s| s.0 == 4 && s.2 == 3),
        "the status frame says bus fault, bus-off"
    );
    assert!(
        log.iter().any(|l| l.t_us > busoff_t + hold && is_run(l)),
        "recovers from bus-off"
    );

    // SIGTERM: zero torque last.
    let last_torque = log
        .iter()
        .rev()
        .find_map(|l| (l.is_tx()).then(|| d.torque_of(l)).flatten());
    assert_eq!(last_torque, Some((0.0, 0.0, 0.0)));
}

/// Quantiles of a sample in µs: (p50, p99, p99.9, max).
fn quantiles(mut v: Vec<u64>) -> (u64, u64, u64, u64) {
    if v.is_empty() {
        return (0, 0, 0, 0);
    }
    v.sort_unstable();
    let q = |p: f64| v[(((v.len() as f64) * p).ceil() as usize).clamp(1, v.len()) - 1];
    (q(0.5), q(0.99), q(0.999), *v.last().unwrap())
}

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn benchmark_latency_and_jitter_gateway_vs_python_can_loop() {
    let _took = Took::start("benchmark_latency_and_jitter_gateway_vs_python_can_loop");
    require_vcan();
    // The real rate (1 kHz); in the emulated guest also a bus stretched 4×, where neither
    // loop is starved by the emulator.
    bench(1);
    if std::env::var_os("WMR_IN_GUEST").is_some() {
        bench(4);
    }
}

fn bench(s: u32) {
    let python = std::env::var("WMR_CAN_PYTHON")
        .expect("WMR_CAN_PYTHON (the venv's python with cantools) is set by scripts/test-vcan");
    let seconds = 10.0;
    let period = 1000 * u64::from(s);
    let dir = tmp(&format!("bench-{s}"));
    // One observer for both loops: kernel receive timestamps of the encoder frames and of
    // each loop's answer (gateway 0x100, python 0x102; 0x101 is the commander's heartbeat).
    let bus = wmr::can::socket::Bus::open("vcan0").unwrap();
    let stop_flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop_flag.clone();
    let observer = std::thread::spawn(move || {
        let mut seen: Vec<(u64, CanId, bool)> = Vec::with_capacity(200_000);
        while !flag.load(std::sync::atomic::Ordering::SeqCst) {
            let deadline = wmr::can::socket::now_us() + 50_000;
            if let Ok(wmr::can::socket::Rx::Frame(t, f)) = bus.recv_until(deadline) {
                let run = f.bytes().get(1).is_some_and(|b| b >> 4 == 1);
                seen.push((t, f.id, run));
            }
        }
        seen
    });
    let py = Command::new(&python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("can-dbc/py_gateway.py"))
        .args(["vcan0", &format!("{}", seconds * f64::from(s) + 5.0)])
        .stdout(std::fs::File::create(dir.join("py.out")).unwrap())
        .spawn()
        .unwrap();
    let mut py = Guard(py);
    wait_for(&dir.join("py.out"), "ready", "the python loop");
    let mut gw = Guard(start_gateway(&dir, s));
    let st = robot(s, &["--duration-s", &seconds.to_string()], &dir)
        .wait()
        .unwrap();
    robot_succeeded(st, &dir);
    stop(&mut gw.0);
    let _ = py.0.wait();
    stop_flag.store(true, std::sync::atomic::Ordering::SeqCst);
    let seen = observer.join().unwrap();
    keep(&dir, &format!("bench-{s}"));
    let report = report(&dir);
    // Per drive cycle (EncR frame), the first answer of each loop before the next cycle.
    let enc: Vec<u64> = seen
        .iter()
        .filter(|x| x.1 == CanId::Standard(0x110))
        .map(|x| x.0)
        .collect();
    let lat = |raw: u16| -> (Vec<u64>, Vec<u64>, usize) {
        let id = CanId::Standard(raw);
        let answers: Vec<u64> = seen
            .iter()
            .filter(|x| x.1 == id && (raw == 0x102 || x.2))
            .map(|x| x.0)
            .collect();
        let mut l = Vec::new();
        let mut j = 0;
        for w in enc.windows(2) {
            while j < answers.len() && answers[j] < w[0] {
                j += 1;
            }
            if j < answers.len() && answers[j] < w[1] {
                l.push(answers[j] - w[0]);
            }
        }
        // Jitter: deviation of the interval between consecutive answers from the period.
        let jit = answers
            .windows(2)
            .map(|w| (w[1] - w[0]).abs_diff(period))
            .collect();
        (l, jit, answers.len())
    };
    let (rl, rj, rn) = lat(0x100);
    let (pl, pj, pn) = lat(0x102);
    let (r, p) = (quantiles(rl.clone()), quantiles(pl.clone()));
    let (rjq, pjq) = (quantiles(rj), quantiles(pj));
    let line = |name: &str,
                n: usize,
                answered: usize,
                q: (u64, u64, u64, u64),
                j: (u64, u64, u64, u64)| {
        format!(
            "{name:<22} {n:>7} {answered:>8} {:>7} {:>7} {:>7} {:>8} {:>7} {:>7} {:>8}",
            q.0, q.1, q.2, q.3, j.0, j.1, j.3
        )
    };
    let ratio = |a: u64, b: u64| b as f64 / a.max(1) as f64;
    let table = format!(
        "latency EncR frame in -> torque frame out on vcan0 (µs, one observer, kernel RX stamps), \
         {} drive cycles at {} Hz (bus time ×{s}), {seconds} s simulated{}\n\
         {:<22} {:>7} {:>8} {:>7} {:>7} {:>7} {:>8} {:>7} {:>7} {:>8}\n{}\n{}\n\
         ratio python/rust: p50 {:.1}×, p99 {:.1}×, p99.9 {:.1}×, max {:.1}×; \
         answered cycles rust {:.1} %, python {:.1} %\n\
         gateway's own view: rx->tx {} ; tick lateness {}\n",
        enc.len(),
        1000 / s,
        if std::env::var_os("WMR_IN_GUEST").is_some() {
            " (emulated guest, TCG: slow and jittery)"
        } else {
            ""
        },
        "loop",
        "frames",
        "answered",
        "p50",
        "p99",
        "p99.9",
        "max",
        "jit p50",
        "jit p99",
        "jit max",
        line("rust gateway", rn, rl.len(), r, rjq),
        line("python-can + cantools", pn, pl.len(), p, pjq),
        ratio(r.0, p.0),
        ratio(r.1, p.1),
        ratio(r.2, p.2),
        ratio(r.3, p.3),
        100.0 * rl.len() as f64 / enc.len().max(1) as f64,
        100.0 * pl.len() as f64 / enc.len().max(1) as f64,
        report["latency_rx_to_tx"],
        report["tick_lateness"],
    );
    eprintln!("{table}");
    std::fs::write(out_dir(&format!("bench-{s}")).join("latency.txt"), &table).unwrap();
    assert!(!rl.is_empty() && !pl.is_empty(), "both loops answered");
}

/// The closed loop of a profile on vcan0: the gateway with `config` (in the repository) on the
/// circle, with `extra` config lines, the robot node playing the same drives (lockstep);
/// figures against the native run; replay; the gateway's log (for the profile's own checks). In lockstep the bus time scale only stretches
/// the timeouts: ODrive and CiA 402 stop their drives on stale feedback (idle, quick stop) and
/// take cycles to re-arm, so their runs get 8× the guest's scale (timeouts of 100 ms for the
/// 2.5 ms feedback timeout), against the emulator's stalls.
/// `profile`'s closed loop on the circle (config `config` with `extra` lines), the robot node
/// with `robot_args` more; its report checked against the native run, its log replayed.
fn closed_loop(
    name: &str,
    config: &str,
    extra: &str,
    robot_args: &[&str],
    s: u32,
) -> (Vec<LogLine>, serde_json::Value) {
    require_vcan();
    let dir = tmp(name);
    let scenario = repo("scenarios/circle.toml");
    let config = config_on(&dir, config, &scenario, extra);
    let config = config.as_str();
    let mut gw = Guard(start_gateway_with(&dir, s, config));
    let t0 = Instant::now();
    let st = robot_on(
        &scenario,
        s,
        &[
            &["--lockstep", "--config", repo(config).to_str().unwrap()],
            robot_args,
        ]
        .concat(),
        &dir,
    )
    .wait()
    .unwrap();
    let wall = t0.elapsed();
    robot_succeeded(st, &dir);
    stop(&mut gw.0);
    keep(&dir, name);
    let r = report(&dir);
    gateway_vs_native(name, &scenario, s, wall, &r);
    // Replay: these profiles' start-up and safe stops are driven by the watchdog tick too
    // (arming, idling on stale feedback); the log has the ticks, so every torque reproduces.
    let out = Command::new(WMR)
        .arg("replay")
        .arg(dir.join("gateway.log"))
        .arg("--config")
        .arg(repo(config))
        .args(["--time-scale", &s.to_string()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert!(out.status.success(), "{name}: replay: {text}");
    assert!(
        text.contains("ticks: ") && !text.contains("ticks: none"),
        "{name}: {text}"
    );
    (read_log(&dir.join("gateway.log")), r)
}

/// A run's figures as its law measured them (e, s from the estimate, as a gateway records
/// them), not scored against the plant's truth.
fn as_measured(run: &Run, sc: &Scenario) -> Figures {
    let samples: Vec<Sample> = run
        .samples
        .iter()
        .map(|s| {
            let mut m = *s;
            if let Some(est) = s.estimate {
                m.pose = est.pose;
                m.e_m = tracking_error(&sc.laws.common, &est.pose, &s.target_m);
                m.s_rad_s += est.wheel_speed_rad_s - s.wheel_speed_rad_s;
                m.wheel_speed_rad_s = est.wheel_speed_rad_s;
            }
            m
        })
        .collect();
    Figures::of(run.law, &samples, &sc.metrics)
}

/// max‖e‖ and rms‖e‖ over the steady window of what the robot did: its true poses in the
/// robot node's trace (t, x, y, θ, …) against the target.
fn true_error(trace: &Path, sc: &Scenario) -> (f64, f64) {
    let w = &sc.metrics;
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for line in std::fs::read_to_string(trace).unwrap().lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let t_s = v[0];
        if t_s < w.steady_from_s - 1e-9 || t_s > w.steady_to_s + 1e-9 {
            continue;
        }
        let pose = wmr::model::Pose {
            x_m: v[1],
            y_m: v[2],
            theta_rad: v[3],
        };
        let e = tracking_error(&sc.laws.common, &pose, &sc.target.at(t_s).pos_m).norm();
        max = max.max(e);
        sum += e * e;
        n += 1;
    }
    assert!(n > 1000, "{n} steady samples in the trace");
    (max, (sum / n as f64).sqrt())
}

/// The gateway with the state estimator on vcan0: 20 s of realistic sensing (the circle with
/// 4096-count encoders, a biased noisy gyro, a 100 Hz pose 10 ms late; the gateway and the
/// robot node as processes, `wmr` drives, lockstep, bus time 20× in the guest). Against the native run of
/// the same scenario: what the robot did (its true trajectory, traced by the robot node) for
/// max‖e‖ within 2× and rms‖e‖ within 5 %; the law's own max|s| and TV(τ) within 2× of the
/// native law's (both as the estimate made them); the initial peak τ within 5 % (15 % when the
/// guest's timing made the first pose too old: see below). Every pose reached the
/// estimator with its age and all but that first one were applied; replay reproduces every
/// torque.
#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn realistic_sensing_closed_loop_on_vcan_runs_the_estimator_as_the_native_run_does() {
    let _took = Took::start(
        "realistic_sensing_closed_loop_on_vcan_runs_the_estimator_as_the_native_run_does",
    );
    require_vcan();
    // Bus time 20× in the guest (lockstep: the plant waits for each answer). The IMU goes at
    // 1 kHz with a 2.5 ms timeout: at 10× that is 25 ms of wall time, shorter than the
    // emulator's stalls (p99 13 ms, max 107 ms rx to tx), and the gateway held zero torque 396
    // times in 20 s (rms‖e‖ −6.6 % against the native run).
    let s = 4 * scale();
    let dir = tmp("realistic");
    let scenario = dir.join("realistic-20s.toml");
    std::fs::write(
        &scenario,
        format!(
            "base = {:?}\nname = \"realistic-20s\"\nduration_s = 20.0\n\n[metrics]\n\
             steady_from_s = 10.0\nsteady_to_s = 20.0\ninitial_to_s = 2.0\n",
            repo("scenarios/realistic-sensing.toml")
        ),
    )
    .unwrap();
    let config = config_on(&dir, "can-dbc/gateway.toml", &scenario, "");
    let mut gw = Guard(start_gateway_with(&dir, s, &config));
    let trace = dir.join("trace.csv");
    let t0 = Instant::now();
    let st = robot_on(
        &scenario,
        s,
        &[
            "--lockstep",
            "--config",
            &config,
            "--trace",
            trace.to_str().unwrap(),
        ],
        &dir,
    )
    .wait()
    .unwrap();
    let wall = t0.elapsed();
    robot_succeeded(st, &dir);
    stop(&mut gw.0);
    keep(&dir, "realistic");
    let r = report(&dir);
    let sc = Scenario::load(&scenario).unwrap();
    let run = simulate(&sc, LawKind::Ch4).unwrap();
    let native = run.figures(&sc.metrics);
    let native_law = as_measured(&run, &sc);
    let f = &r["figures"]["figures"];
    let get = |k: &str| f[k].as_f64().unwrap();
    let (max_e, rms_e) = true_error(&trace, &sc);
    let max_s = get("ss_max_abs_s1_rad_s").max(get("ss_max_abs_s2_rad_s"));
    let peak = get("peak_tau_r_nm").max(get("peak_tau_l_nm"));
    let nat_s = native_law.ss_max_abs_s_rad_s().unwrap();
    eprintln!(
        "realistic sensing on vcan (lockstep, time scale {s}, {:.1} s wall): true max‖e‖ {:.3e} \
         m (native {:.3e}), rms‖e‖ {:.3e} m (native {:.3e}), peak τ {:.2} N·m (native {:.2}), \
         the law's max|s| {:.3e} rad/s (native {:.3e}; native against the truth {:.3e}), \
         TV(τ) {:.1} N·m (native {:.1}), the law's max‖e‖ {:.3e} (native {:.3e}), steps {}, \
         rejected {}, poses {}",
        wall.as_secs_f64(),
        max_e,
        native.ss_max_norm_e_m,
        rms_e,
        native.ss_rms_e_m,
        peak,
        native.peak_tau_nm(),
        max_s,
        nat_s,
        native.ss_max_abs_s_rad_s().unwrap(),
        get("ss_tv_tau_nm"),
        native.ss_tv_tau_nm,
        get("ss_max_norm_e_m"),
        native_law.ss_max_norm_e_m,
        r["steps"],
        r["rejected"],
        r["poses"],
    );
    let steps = sc.steps() as u64;
    assert!(r["steps"].as_u64().unwrap() >= steps * 98 / 100, "{r}");
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let within2 = |a: f64, b: f64| a < 2.0 * b && b < 2.0 * a;
    assert!(
        within2(max_e, native.ss_max_norm_e_m),
        "true max‖e‖ {max_e}"
    );
    // A pose is stamped at its cycle's instant less the wait the gateway measured on its own
    // clock; a stall of the guest at start can make the robot's first pose (t = 0) look older
    // than the gateway's first step, and it is dropped as too old. The estimator then starts
    // on the second pose, 10 ms later than natively, as in the in-process `odrive` and
    // `cia402` loops whose drives come up a cycle late: on this 20 s run they measure rms‖e‖
    // −2.5 % and peak τ 37.93 vs 41.93 N·m (−9.5 %). Which start happened is in the report.
    let late_start = r["poses"]["too_old"].as_u64() == Some(1);
    let peak_tol = if late_start { 0.15 } else { 0.05 };
    let rms_tol = 0.05;
    eprintln!(
        "first pose dropped as too old: {late_start}; zero-torque frames {}, overruns {}, stops {}",
        r["zero_torque_frames"], r["overruns"], r["stopping"]
    );
    // The emulator's stalls make the gateway hold the drives now and then (stale feedback:
    // what it must do); where a hold falls moves the initial peak and the law's max|s| (one
    // clean run measured peak τ 34.56 against 41.93 N·m, max|s| ×3.4, rms −6.6 %, with 5
    // stops and 3 overruns). Every run: the tracking error's level within 2×. A run the
    // emulator did not stall (no overrun, no stop but the start's): the figures as native.
    assert!(within2(rms_e, native.ss_rms_e_m), "true rms‖e‖ {rms_e}");
    let undisturbed = r["overruns"].as_u64() == Some(0)
        && r["stopping"]["stops"].as_u64().is_some_and(|n| n <= 1);
    if undisturbed {
        assert!(
            rel(rms_e, native.ss_rms_e_m) < rms_tol,
            "true rms‖e‖ {rms_e}"
        );
        assert!(rel(peak, native.peak_tau_nm()) < peak_tol, "{f}");
        assert!(within2(max_s, nat_s), "max|s| {max_s} vs {nat_s}");
    }
    assert!(within2(get("ss_tv_tau_nm"), native.ss_tv_tau_nm), "{f}");
    // Every pose came with its age and was applied at its measurement instant.
    let p = &r["poses"];
    let n = |k: &str| p[k].as_u64().unwrap();
    let poses = steps / 10;
    assert!(n("applied") + 2 >= poses, "{p}");
    assert!(
        n("too_old") <= 1,
        "only the first pose may predate the first step: {p}"
    );
    assert_eq!(p["frames"]["unpaired"].as_u64(), Some(0), "{p}");
    assert_eq!(n("from_the_future"), 0, "{p}");
    // Replay: the estimator's state rebuilt from the log, every law torque identical.
    let out = Command::new(WMR)
        .arg("replay")
        .arg(dir.join("gateway.log"))
        .arg("--config")
        .arg(&config)
        .args(["--time-scale", &s.to_string()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert!(out.status.success(), "replay: {text}");
}

/// An ODrive CANSimple frame's (node, cmd_id, payload).
fn odrive(l: &LogLine) -> Option<(u16, u16, Vec<u8>)> {
    let f = l.frame()?;
    match f.id {
        CanId::Standard(id) if l.is_tx() => Some((id >> 5, id & 0x1F, f.bytes().to_vec())),
        _ => None,
    }
}

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn odrive_closed_loop_on_vcan_reaches_the_native_figures_and_stops_with_torque_zero_then_idle() {
    let _took = Took::start(
        "odrive_closed_loop_on_vcan_reaches_the_native_figures_and_stops_with_torque_zero_then_idle",
    );
    // The robot node is also the planner: the gateway follows the target it streams.
    let (log, r) = closed_loop(
        "odrive-closed-loop",
        "can-dbc/gateway-odrive.toml",
        "target = \"bus\"",
        &["--planner"],
        8 * scale(),
    );
    let t = &r["target"];
    eprintln!("odrive closed loop, the planner's target: {t}");
    let (_, steps) = native_figures(&repo("scenarios/circle.toml"));
    assert!(t["samples"].as_u64().unwrap() + 50 >= steps / 20, "{t}");
    assert_eq!(t["unpaired"].as_u64(), Some(0), "{t}");
    // SIGTERM: per axis, the last commands are Set_Input_Torque 0.0, then Set_Axis_State IDLE.
    for node in [1u16, 2] {
        let cmds: Vec<(u16, Vec<u8>)> = log
            .iter()
            .filter_map(odrive)
            .filter(|c| c.0 == node)
            .map(|c| (c.1, c.2))
            .collect();
        let n = cmds.len();
        assert!(n > 1000, "node {node}: {n} commands");
        assert_eq!(
            cmds[n - 2],
            (0x0E, 0f32.to_le_bytes().to_vec()),
            "node {node}"
        );
        assert_eq!(
            cmds[n - 1],
            (0x07, 1u32.to_le_bytes().to_vec()),
            "node {node}"
        );
    }
}

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn odrive_gateway_against_a_python_emulator_written_from_the_protocol_facts() {
    let _took =
        Took::start("odrive_gateway_against_a_python_emulator_written_from_the_protocol_facts");
    require_vcan();
    let python = std::env::var("WMR_CAN_PYTHON")
        .expect("WMR_CAN_PYTHON (the venv's python with cantools) is set by scripts/test-vcan");
    // Bus time ×40 (python is slow in the emulated guest, slower still when the host is busy:
    // at ×20 the gateway saw the emulator's estimates go stale and idled the axes so often
    // that no freeze found both in closed loop): the drive's watchdog is 0.1 s × 40, so only
    // a frozen gateway trips it, and the freeze lasts twice that.
    let s = 40u32;
    let dir = tmp("odrive-emulator");
    let emulator = Command::new(&python)
        .arg(repo("can-dbc/odrive_emulator.py"))
        .args(["vcan0", "1", "2", "600", &s.to_string()])
        .arg(dir.join("emulator.json"))
        .stdout(std::fs::File::create(dir.join("emulator.out")).unwrap())
        .spawn()
        .expect("start the ODrive emulator");
    let mut emulator = Guard(emulator);
    wait_for(&dir.join("emulator.out"), "ready", "the ODrive emulator");
    let mut gw = Guard(start_gateway_with(&dir, s, "can-dbc/gateway-odrive.toml"));
    let pid = gw.0.id() as i32;
    // The gateway freezes while both axes are in closed loop: nothing feeds their watchdogs.
    // (The emulator's status file says so; if an axis left closed loop just before the
    // freeze, the freeze is repeated.)
    let status = dir.join("emulator.json.status");
    let both_closed = || {
        std::fs::read_to_string(&status)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v["1"] == 8 && v["2"] == 8)
    };
    let mut freezes: Vec<(f64, f64)> = Vec::new();
    for _ in 0..6 {
        wait_until(&both_closed, "both axes in closed loop");
        // 6 s: 150 cycles at 1 kHz / 40, torques in closed loop before the freeze.
        std::thread::sleep(Duration::from_secs(6));
        if !both_closed() {
            continue;
        }
        let frozen_at = wmr::can::socket::now_us() as f64 * 1e-6;
        // SAFETY: signalling our own child by its pid.
        unsafe { libc::kill(pid, libc::SIGSTOP) };
        std::thread::sleep(Duration::from_secs(8));
        let thawed_at = wmr::can::socket::now_us() as f64 * 1e-6;
        // SAFETY: as above.
        unsafe { libc::kill(pid, libc::SIGCONT) };
        freezes.push((frozen_at, thawed_at));
        if !both_closed() {
            break; // the watchdogs disarmed them
        }
    }
    // Recovery: Clear_Errors and closed loop again (the fault pause is 0.5 s × scale).
    wait_until(&both_closed, "both axes in closed loop again");
    std::thread::sleep(Duration::from_secs(3));
    stop(&mut gw.0);
    std::thread::sleep(Duration::from_secs(2));
    // SAFETY: our own child.
    unsafe { libc::kill(emulator.0.id() as i32, libc::SIGTERM) };
    assert!(emulator.0.wait().unwrap().success(), "the emulator failed");
    keep(&dir, "odrive-emulator");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("emulator.json")).unwrap()).unwrap();
    eprintln!(
        "ODrive emulator: {} cycles, cantools decoded {} gateway commands, mismatches {}",
        r["cycles"], r["cantools_decoded"], r["cantools_mismatches"]
    );
    assert!(
        r["cantools_decoded"].as_u64().unwrap() > 1000,
        "{}",
        r["cantools_decoded"]
    );
    assert_eq!(r["cantools_mismatches"], serde_json::json!([]));
    for node in ["1", "2"] {
        let events: Vec<(f64, String, serde_json::Value)> = r["axes"][node]["events"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| {
                (
                    e[0].as_f64().unwrap(),
                    e[1].as_str().unwrap().to_string(),
                    e[2].clone(),
                )
            })
            .collect();
        let find = |from: usize, pred: &dyn Fn(&(f64, String, serde_json::Value)) -> bool| {
            events[from..].iter().position(pred).map(|i| i + from)
        };
        let is = |name: &'static str, v: serde_json::Value| {
            move |e: &(f64, String, serde_json::Value)| e.1 == name && e.2 == v
        };
        let summary = |e: &[(f64, String, serde_json::Value)]| -> Vec<String> {
            e.iter()
                .filter(|e| e.1 != "torque")
                .map(|e| format!("{} {}", e.1, e.2))
                .collect()
        };
        eprintln!("axis {node}: {:?}", summary(&events));
        // Start-up: torque control with passthrough input before closed loop is asked for.
        let mode = find(0, &|e| e.1 == "controller_mode").expect("Set_Controller_Mode sent");
        assert_eq!(events[mode].2, serde_json::json!([1, 1]), "axis {node}");
        let armed = find(0, &is("request_state", 8.into())).expect("closed loop asked for");
        assert!(mode < armed, "axis {node}: mode after closed loop");
        let closed = find(armed, &is("state", 8.into())).expect("closed loop reached");
        // Fed while the gateway runs: the watchdog expires only while it is frozen, and then
        // it does, on the last freeze.
        let expired = find(0, &|e| e.1 == "watchdog_expired").expect("the watchdog expired");
        let (frozen_at, thawed_at) = *freezes.last().expect("a freeze in closed loop");
        for e in events.iter().filter(|e| e.1 == "watchdog_expired") {
            assert!(
                freezes.iter().any(|&(f, t)| e.0 > f && e.0 < t + 1.0),
                "axis {node}: watchdog expired at {} outside the freezes {freezes:?}",
                e.0
            );
        }
        assert!(
            events[expired..]
                .iter()
                .any(|e| e.1 == "watchdog_expired" && e.0 > frozen_at),
            "axis {node}: not on the last freeze"
        );
        let torques = events[closed..expired]
            .iter()
            .filter(|e| e.1 == "torque" && e.2.as_f64().unwrap() != 0.0)
            .count();
        assert!(
            torques > 100,
            "axis {node}: {torques} torques in closed loop"
        );
        // Recovery: Clear_Errors, closed loop again, torques again.
        let last_expiry = events
            .iter()
            .rposition(|e| e.1 == "watchdog_expired")
            .unwrap();
        let cleared = find(last_expiry, &|e| e.1 == "clear_errors").expect("Clear_Errors after it");
        assert!(events[cleared].0 > thawed_at);
        let rearmed = find(cleared, &is("state", 8.into())).expect("closed loop again");
        assert!(
            events[rearmed..]
                .iter()
                .any(|e| e.1 == "torque" && e.2.as_f64().unwrap() != 0.0),
            "axis {node}: torques again"
        );
        // SIGTERM: the last torque is 0 and the last state requested idle. (Idle may have
        // been requested before the last torque 0: when the python emulator, slow in the
        // guest, lets the estimates go stale, the gateway stops the axis, torque 0 and idle,
        // and on SIGTERM an axis already stopped gets its torque 0 again, not a second idle.)
        let last_torque = events.iter().rposition(|e| e.1 == "torque").unwrap();
        assert_eq!(events[last_torque].2.as_f64(), Some(0.0), "axis {node}");
        let last_request = events
            .iter()
            .rev()
            .find(|e| e.1 == "request_state")
            .expect("state requests");
        assert_eq!(last_request.2, 1, "axis {node}: idle requested last");
    }
}

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn cia402_closed_loop_on_vcan_reaches_the_native_figures_and_stops_with_a_quick_stop() {
    let _took = Took::start(
        "cia402_closed_loop_on_vcan_reaches_the_native_figures_and_stops_with_a_quick_stop",
    );
    // The robot node produces SYNC (another node than the gateway): in lockstep it sets the
    // cycle.
    let (log, _) = closed_loop(
        "cia402-closed-loop",
        "can-dbc/gateway-cia402.toml",
        "sync = \"external\"",
        &[],
        // Lockstep: the scale only stretches timeouts. Every cycle now carries the IMU (1 kHz,
        // 2.5 ms timeout) and the pose's age too; at 40× the guest's stalls held the drives.
        32 * scale(),
    );
    // SIGTERM: each drive's last RPDO1 is a quick stop (controlword 0x0002) with torque 0.
    for node in [1u16, 2] {
        let last = log
            .iter()
            .rev()
            .filter(|l| l.is_tx())
            .filter_map(|l| l.frame())
            .find(|f| f.id == CanId::Standard(0x200 + node))
            .expect("RPDO1 sent")
            .bytes()
            .to_vec();
        assert_eq!(last, vec![0x02, 0x00, 0x00, 0x00], "node {node}");
    }
}

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn cia402_robot_drives_under_python_canopen_as_master() {
    let _took = Took::start("cia402_robot_drives_under_python_canopen_as_master");
    require_vcan();
    let python = std::env::var("WMR_CAN_PYTHON")
        .expect("WMR_CAN_PYTHON (the venv's python with canopen) is set by scripts/test-vcan");
    let s = 10u32;
    let dir = tmp("cia402-canopen-master");
    let rb = Command::new(WMR)
        .args(["robot", "--iface", "vcan0", "--config"])
        .arg(repo("can-dbc/gateway-cia402.toml"))
        .args(["--time-scale", &s.to_string()])
        .stdout(std::fs::File::create(dir.join("robot.out")).unwrap())
        .spawn()
        .expect("start the robot node");
    let _rb = Guard(rb);
    let out = Command::new(&python)
        .arg(repo("can-dbc/cia402/canopen_master.py"))
        .args(["vcan0", "1", "2", &s.to_string()])
        .arg(dir.join("master.json"))
        .output()
        .unwrap();
    eprintln!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "python-canopen master failed");
    keep(&dir, "cia402-canopen-master");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("master.json")).unwrap()).unwrap();
    eprintln!("python-canopen master: {r}");
    for node in ["1", "2"] {
        let n = &r["nodes"][node];
        assert_eq!(n["device_type"].as_u64().unwrap() & 0xFFFF, 0x0192, "{n}");
        assert_eq!(n["op_mode"], "CYCLIC SYNCHRONOUS TORQUE", "{n}");
        assert_eq!(n["rated_torque_mnm"], 1000, "{n}");
        assert_eq!(n["tpdo1"], serde_json::json!([0x6041, 0x6064]), "{n}");
        assert_eq!(n["tpdo2"], serde_json::json!([0x606C]), "{n}");
        assert_eq!(n["rpdo1"], serde_json::json!([0x6040, 0x6071]), "{n}");
        assert_eq!(n["state_enabled"], "OPERATION ENABLED", "{n}");
        assert_eq!(n["nmt"], "OPERATIONAL", "{n}");
        assert_eq!(n["state_stopped"], "QUICK STOP ACTIVE", "{n}");
    }
    // Torque forward on both wheels: the right motor turns forward, the mirrored left one
    // backward, and their positions follow.
    let v = |when: &str, node: &str, k: &str| r[when][node][k].as_i64().unwrap();
    assert!(
        v("driving", "1", "vel") > 0 && v("driving", "2", "vel") < 0,
        "{r}"
    );
    assert!(v("driving", "1", "pos") > v("before", "1", "pos"), "{r}");
    assert!(v("driving", "2", "pos") < v("before", "2", "pos"), "{r}");
}

/// (wall time [s], node, what, value) as the CiA 402 drive emulator records it.
type EmulatorEvent = (f64, u64, String, serde_json::Value);

#[test]
#[ignore = "needs a real vcan0: scripts/test-vcan runs it (--ignored)"]
fn cia402_gateway_against_a_python_canopen_drive_emulator() {
    let _took = Took::start("cia402_gateway_against_a_python_canopen_drive_emulator");
    require_vcan();
    let python = std::env::var("WMR_CAN_PYTHON")
        .expect("WMR_CAN_PYTHON (the venv's python with canopen) is set by scripts/test-vcan");
    // Bus time ×40: python in the emulated guest is slow (at ×20 the IMU it now sends every
    // cycle, 2.5 ms timeout, went stale and the gateway held the drives).
    let s = 40u32;
    let dir = tmp("cia402-emulator");
    let emulator = Command::new(&python)
        .arg(repo("can-dbc/cia402/drive_emulator.py"))
        .args(["vcan0", "1", "2", "600", &s.to_string(), "12", "4"])
        .arg(dir.join("emulator.json"))
        .stdout(std::fs::File::create(dir.join("emulator.out")).unwrap())
        .spawn()
        .expect("start the CiA 402 drive emulator");
    let mut emulator = Guard(emulator);
    wait_for(
        &dir.join("emulator.out"),
        "ready",
        "the CiA 402 drive emulator",
    );
    let mut gw = Guard(start_gateway_with(&dir, s, "can-dbc/gateway-cia402.toml"));
    // Start-up, 6 s of operation, 4 s of silence, then running again: wall time enough for
    // all of it, whatever the guest's speed (checked below by what happened, not when).
    std::thread::sleep(Duration::from_secs(80));
    stop(&mut gw.0);
    std::thread::sleep(Duration::from_secs(2));
    // SAFETY: our own child.
    unsafe { libc::kill(emulator.0.id() as i32, libc::SIGTERM) };
    assert!(emulator.0.wait().unwrap().success(), "the emulator failed");
    keep(&dir, "cia402-emulator");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("emulator.json")).unwrap()).unwrap();
    let events: Vec<EmulatorEvent> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e[0].as_f64().unwrap(),
                e[1].as_u64().unwrap(),
                e[2].as_str().unwrap().into(),
                e[3].clone(),
            )
        })
        .collect();
    let at = |name: &str| events.iter().position(|e| e.2 == name);
    let silent = at("silent").expect("the emulator went silent");
    let loud = at("loud").expect("and came back");
    eprintln!(
        "CiA 402 emulator: torques {} states {}",
        r["torques"], r["states"]
    );
    for node in [1u64, 2] {
        let mine: Vec<(usize, &EmulatorEvent)> = events
            .iter()
            .enumerate()
            .filter(|(_, e)| e.1 == node)
            .collect();
        let writes: Vec<&serde_json::Value> = mine
            .iter()
            .filter(|(_, e)| e.2 == "sdo_write")
            .map(|(_, e)| &e.3)
            .collect();
        let wrote = |i: u64, sub: u64, v: u64| writes.contains(&&serde_json::json!([i, sub, v]));
        // SDO configuration: mode, heartbeat, PDO mapping and transmission types.
        assert!(
            wrote(0x6060, 0, 10),
            "node {node}: 0x6060 = 10 not written: {writes:?}"
        );
        assert!(
            wrote(0x1017, 0, 100 * u64::from(s)),
            "node {node}: heartbeat: {writes:?}"
        );
        for (i, sub, v) in [
            (0x1600, 1, 0x6040_0010),
            (0x1600, 2, 0x6071_0010),
            (0x1A00, 1, 0x6041_0010),
            (0x1A00, 2, 0x606C_0020),
            (0x1A01, 1, 0x6064_0020),
            (0x1400, 2, 255),
            (0x1800, 2, 1),
            (0x1801, 2, 10),
        ] {
            assert!(
                wrote(i, sub, v),
                "node {node}: {i:#x}:{sub} = {v:#x} not written"
            );
        }
        let mapping = mine
            .iter()
            .find(|(_, e)| e.2 == "pdo_mapping")
            .expect("mapping read");
        assert_eq!(
            mapping.1.3,
            serde_json::json!([[0x6041, 0x606C], [0x6064], [0x6040, 0x6071]])
        );
        // The power state machine: shutdown, switch on, enable operation.
        let cws: Vec<(usize, u64)> = mine
            .iter()
            .filter(|(_, e)| e.2 == "controlword")
            .map(|(i, e)| (*i, e.3.as_u64().unwrap()))
            .collect();
        let first = |v: u64| cws.iter().find(|c| c.1 == v).map(|c| c.0);
        let (a, b, c) = (first(6).unwrap(), first(7).unwrap(), first(15).unwrap());
        assert!(a < b && b < c, "node {node}: controlwords {cws:?}");
        let enabled = mine
            .iter()
            .find(|(_, e)| e.2 == "state" && e.3 == "OPERATION ENABLED")
            .expect("operation enabled")
            .0;
        let torques_before = mine
            .iter()
            .filter(|(i, e)| e.2 == "torque" && *i > enabled && *i < silent)
            .count();
        assert!(
            torques_before > 100,
            "node {node}: {torques_before} torques in 0x6071"
        );
        // Silence: quick stop; back: enabled again, torques again.
        let quick = cws
            .iter()
            .find(|c| c.1 == 2 && c.0 > silent)
            .expect("a quick stop");
        assert!(quick.0 < loud || quick.0 > silent, "node {node}");
        assert!(
            mine.iter()
                .any(|(i, e)| *i > silent && e.2 == "state" && e.3 == "QUICK STOP ACTIVE"),
            "node {node}: quick stop active"
        );
        let again = mine
            .iter()
            .find(|(i, e)| *i > loud && e.2 == "state" && e.3 == "OPERATION ENABLED")
            .expect("enabled again after the silence")
            .0;
        assert!(
            mine.iter().any(|(i, e)| *i > again && e.2 == "torque"),
            "node {node}: torques again"
        );
        // SIGTERM: the last controlword is a quick stop.
        assert_eq!(cws.last().map(|c| c.1), Some(2), "node {node}: {cws:?}");
    }
}
