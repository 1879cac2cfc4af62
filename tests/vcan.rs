//! Tests on a real vcan0: the gateway and the robot node as processes on the bus. They FAIL
//! (never skip) without vcan0; `scripts/test-vcan` provides one (a guest kernel under qemu when
//! the host kernel has no CAN) and runs them one at a time (`--test-threads=1`).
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
use wmr::laws::LawKind;
use wmr::sim::{Figures, simulate};

const WMR: &str = env!("CARGO_BIN_EXE_wmr");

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
    let c = Command::new(WMR)
        .args(["gateway", "--iface", "vcan0", "--config"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("can-dbc/gateway.toml"))
        .arg("--log")
        .arg(dir.join("gateway.log"))
        .arg("--report")
        .arg(dir.join("gateway.json"))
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
    Command::new(WMR)
        .args(["robot", "--iface", "vcan0", "--scenario"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/circle.toml"))
        .args(["--time-scale", &scale.to_string()])
        .args(args)
        .stdout(std::fs::File::create(dir.join("robot.out")).unwrap())
        .spawn()
        .expect("start the robot node")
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

fn native_figures() -> Figures {
    let sc = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/circle.toml"))
        .unwrap();
    simulate(&sc, LawKind::Ch4).unwrap().figures(&sc.metrics)
}

#[test]
fn closed_loop_on_vcan_reaches_the_native_figures_replays_and_cantools_agrees() {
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
    assert!(st.success(), "robot node failed");
    stop(&mut gw.0);
    // SAFETY: our own child.
    unsafe { libc::kill(listener.0.id() as i32, libc::SIGTERM) };
    listener.0.wait().unwrap();
    keep(&dir, "closed-loop");
    let r = report(&dir);
    let f = &r["figures"]["figures"];
    let native = native_figures();
    let get = |k: &str| f[k].as_f64().unwrap();
    eprintln!(
        "closed loop on vcan (lockstep, time scale {s}, {:.1} s wall for 60 s):\n  \
         max‖e‖ {:.3e} m (native {:.3e}), rms‖e‖ {:.3e} m (native {:.3e}), \
         peak τ {:.2} N·m (native {:.2}), max|s| {:.3e} (native {:.3e}), steps {}",
        wall.as_secs_f64(),
        get("ss_max_norm_e_m"),
        native.ss_max_norm_e_m,
        get("ss_rms_e_m"),
        native.ss_rms_e_m,
        get("peak_tau_r_nm").max(get("peak_tau_l_nm")),
        native.peak_tau_nm(),
        get("ss_max_abs_s1_rad_s").max(get("ss_max_abs_s2_rad_s")),
        native.ss_max_abs_s_rad_s().unwrap(),
        r["steps"]
    );
    assert!(r["steps"].as_u64().unwrap() >= 59_000, "{r}");
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    // Tolerance: bus quantization alone gives +12 % on max‖e‖, +0.1 % on rms‖e‖ and +2.3 % on
    // the initial torque peak (ϒ̂ adapts to the quantization chatter; tests/can_protocol.rs,
    // in-process); on the bus: max‖e‖ within 2×, rms within 5 %, peak τ within 5 %.
    assert!(get("ss_max_norm_e_m") < 2.0 * native.ss_max_norm_e_m, "{f}");
    assert!(rel(get("ss_rms_e_m"), native.ss_rms_e_m) < 0.05, "{f}");
    assert!(
        rel(
            get("peak_tau_r_nm").max(get("peak_tau_l_nm")),
            native.peak_tau_nm()
        ) < 0.05,
        "{f}"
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

    // Replay reproduces the logged torques.
    let out = Command::new(WMR)
        .arg("replay")
        .arg(dir.join("gateway.log"))
        .arg("--config")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("can-dbc/gateway.toml"))
        .args(["--time-scale", &s.to_string()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert!(out.status.success(), "replay: {text}");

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

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02X}")).collect()
}

fn sh(cmd: &str) {
    let st = Command::new("sh").arg("-c").arg(cmd).status().unwrap();
    assert!(st.success(), "`{cmd}` failed");
}

#[test]
fn faults_on_vcan_give_the_specified_behaviour() {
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
    assert!(rb.wait().unwrap().success(), "robot node failed");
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

    let log = read_log(&dir.join("gateway.log"));
    let d = Decoded { plan: Plan::wmr() };
    let enc_r = CanId::Standard(0x110);
    let is_enc_r = |l: &LogLine| l.frame().is_some_and(|f| f.id == enc_r);
    let is_run = |l: &LogLine| l.is_tx() && d.torque_of(l).is_some_and(|t| t.0 == 1.0);
    let is_zero = |l: &LogLine| l.is_tx() && d.torque_of(l).is_some_and(|t| t.0 == 0.0);
    // Silence: the robot's sim time 3.0 s; find the gap in encoder frames.
    let rx_enc: Vec<u64> = log
        .iter()
        .filter(|l| !l.is_tx() && is_enc_r(l))
        .map(|l| l.t_us)
        .collect();
    let (gap_from, gap_to) = rx_enc
        .windows(2)
        .filter(|w| w[1] < down_wall)
        .map(|w| (w[0], w[1]))
        .max_by_key(|&(a, b)| b - a)
        .filter(|&(a, b)| b - a > 20 * period_us)
        .expect("the silence appears in the log");
    let timeout_us = 2500 * u64::from(s);
    let first_zero = log
        .iter()
        .find(|l| l.t_us > gap_from && is_zero(l))
        .expect("zero torque after the silence")
        .t_us;
    let delay = first_zero - gap_from;
    eprintln!(
        "silence: zero torque {delay} µs after the last encoder frame (timeout {timeout_us} µs + 3 periods = {} µs)",
        timeout_us + 3 * period_us
    );
    assert!(
        delay <= timeout_us + 3 * period_us,
        "zero torque came {delay} µs late"
    );
    assert!(
        !log.iter()
            .any(|l| l.t_us > first_zero && l.t_us < gap_to && is_run(l)),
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
    assert!(
        !log.iter()
            .any(|l| l.t_us > down_wall && l.t_us < up_start && l.is_tx()),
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
fn benchmark_latency_and_jitter_gateway_vs_python_can_loop() {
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
    // each loop's answer (gateway 0x100, python 0x101).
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
    let ok = robot(s, &["--duration-s", &seconds.to_string()], &dir)
        .wait()
        .unwrap()
        .success();
    assert!(ok, "robot node failed");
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
            .filter(|x| x.1 == id && (raw == 0x101 || x.2))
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
    let (pl, pj, pn) = lat(0x101);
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
