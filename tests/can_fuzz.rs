//! Nothing the gateway accepts can crash it. Frames: a closed loop with the plant, in process,
//! with ≥ 10 000 random and mutated frames mixed in (random ids of both kinds, lengths 0–8,
//! flipped bits, swapped id kinds, bus faults and error frames); checked: no panic, every frame
//! accounted for (accepted, rejected and counted, foreign, or held by a fault), and never a law
//! torque while feedback is stale, the commander stops the drives or a planner's target is lost.
//! In a debug build (`cargo test --test can_fuzz random`, run by scripts/test: overflow checks
//! on) one seed per profile and mode. Files: random mutations of the DBC and of the config give a
//! clear error or a working gateway, never a panic.

use std::path::Path;

use wmr::can::drives::{Drives, ProfileKind};
use wmr::can::gateway::{Fault, GatewayConfig, GatewayCore, TargetFrom, TxFrames};
use wmr::can::profile::DriveProfile;
use wmr::can::profile::{DriveSetup, Wheels};
use wmr::can::protocol::{MAX_SIGNALS, Plan, WMR_DBC};
use wmr::can::{CanId, Frame};
use wmr::config::Scenario;
use wmr::control::Controller;
use wmr::laws::{AnyLaw, LawKind};

mod common;
use common::bus::{loaded, robot_for};

/// xorshift64*: a small deterministic generator (the seed makes a failure reproducible).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 > 1.0 - p
    }
    fn bytes(&mut self) -> [u8; 8] {
        self.next().to_le_bytes()
    }
}

fn scenario() -> Scenario {
    Scenario::load(Path::new("scenarios/circle.toml")).unwrap()
}

/// A frame nobody sent: random id of either kind, random length and data.
fn random_frame(rng: &mut Rng, near: &[CanId]) -> Frame {
    let id = match rng.below(4) {
        0 => CanId::Standard(rng.below(0x800) as u16),
        1 => CanId::Extended(rng.below(0x2000_0000) as u32),
        // The gateway's own ids, with the other kind: must never alias.
        2 => match near[rng.below(near.len() as u64) as usize] {
            CanId::Standard(i) => CanId::Extended(u32::from(i)),
            CanId::Extended(i) => CanId::Standard((i & 0x7FF) as u16),
        },
        _ => near[rng.below(near.len() as u64) as usize],
    };
    let len = rng.below(9) as usize;
    Frame::new(id, &rng.bytes()[..len])
}

/// A valid frame, mutated: a flipped bit, another length, or the other id kind.
fn mutate(rng: &mut Rng, f: &Frame) -> Frame {
    let mut g = *f;
    match rng.below(4) {
        0 => {
            let n = g.len().max(1);
            let bit = rng.below(8 * n as u64) as usize;
            if let Some(b) = g.bytes_mut().get_mut(bit / 8) {
                *b ^= 1 << (bit % 8);
            }
        }
        1 => g.set_len(rng.below(9) as usize),
        2 => g.id = CanId::Extended(g.id.raw()),
        _ => {
            let b = rng.bytes();
            g = Frame::new(g.id, &b[..g.len()]);
        }
    }
    g
}

/// What the gateway sent: law torques, and holds while an input was stale.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    law_torques: u64,
    stale_holds: u64,
}

impl Tally {
    /// A law torque goes out only when every input is fresh; while one is stale, the drives
    /// are told to hold. Returns the tally so far.
    fn check(
        &mut self,
        core: &GatewayCore,
        plan: &Plan,
        out: &TxFrames,
        t: u64,
        p: ProfileKind,
    ) -> Tally {
        let stale = core.masks(t).stale;
        if core.drives.run_torques(plan, out.as_slice()).is_some() {
            assert_eq!(
                stale,
                0,
                "{}: law torque on stale feedback at {t}",
                p.name()
            );
            assert_eq!(
                core.commander_stop(t),
                None,
                "{}: law torque while the commander stops the drives at {t}",
                p.name()
            );
            assert!(
                !core.target_lost(t),
                "{}: law torque without a target at {t}",
                p.name()
            );
            self.law_torques += 1;
        }
        if stale != 0 && !out.as_slice().is_empty() {
            self.stale_holds += 1;
        }
        *self
    }
}

/// Cycles of garbage before the clean ones.
const GARBAGE: u64 = 20_000;

/// The gateway and the robot node in process, ≥ `GARBAGE`/2 random and mutated frames among the
/// real ones (the commander's heartbeat among them, and the planner's target with `planner`),
/// bus faults now and then, bursts of silence; then 4000 clean cycles, and how the gateway came
/// back in them. `keep_learned`: the law keeps what it learned across stops (the config switch).
fn fuzz_frames(profile: ProfileKind, seed: u64, keep_learned: bool, planner: bool) -> Recovery {
    let mut l = loaded(profile);
    l.config.keep_learned_state = keep_learned;
    if planner {
        l.config.target = TargetFrom::Bus;
    }
    let plan = l.plan.clone();
    let commander = plan.messages[plan.message("WMR_Commander").unwrap()].id;
    let target_ids =
        ["WMR_Target", "WMR_TargetMotion"].map(|n| plan.messages[plan.message(n).unwrap()].id);
    let (mut commander_injected, mut target_injected) = (0u64, 0u64);
    let mut core = l.core(100, 1).unwrap();
    let robot_node = || {
        let mut r = robot_for(&l);
        if planner {
            r.stream_target(l.scenario.target.clone()).unwrap();
        }
        r
    };
    let mut robot = robot_node();
    let ids: Vec<CanId> = core.rx_ids();
    let mut rng = Rng(seed);
    let (mut rb, mut gw) = (TxFrames::default(), TxFrames::default());
    let (mut fed, mut injected) = (0u64, 0u64);
    let mut tally = Tally::default();
    let mut check =
        |core: &GatewayCore, out: &TxFrames, t: u64| tally.check(core, &plan, out, t, profile);
    // 20 000 cycles of garbage, faults and silences, then 4000 clean ones. With the wmr
    // profile (E2E-protected) the law must run again through all of them. ODrive and CANopen
    // frames carry no CRC: garbage on their ids passes as feedback, a heartbeat or an EMCY,
    // and can drive the plant out of its sensors' range (the pose then stays invalid and the
    // gateway holds the drives stopped, which is what it must do). For them the robot is put
    // back when the bus turns clean (a fresh robot node: drives booting, plant at its start),
    // and the gateway must bring its drives up and run the law again by itself.
    let mut fuzz_torques = 0;
    let mut ready_after = 0u64;
    let mut first_ready: Option<u64> = None;
    for k in 0..GARBAGE + 4_000 {
        let t = 1_000_000 + k * 1000;
        let clean = k >= GARBAGE;
        if k == GARBAGE && profile != ProfileKind::Wmr {
            robot = robot_node();
        }
        let silent = !clean && (k / 500) % 7 == 3 && k % 500 < 30;
        rb.clear();
        robot.sense(&mut rb).unwrap();
        if !clean && rng.chance(0.002) {
            let fault = [
                Fault::BusOff,
                Fault::Controller,
                Fault::LinkDown,
                Fault::TxQueueFull,
            ][rng.below(4) as usize];
            gw.clear();
            core.on_fault(t + 10, fault, &mut gw);
            check(&core, &gw, t + 10);
        }
        // The robot's frames, then whatever each side answers the other, in order.
        let mut queue: std::collections::VecDeque<Frame> = if silent {
            Default::default()
        } else {
            rb.as_slice().iter().copied().collect()
        };
        gw.clear();
        core.on_tick(t + 500, &mut gw);
        check(&core, &gw, t + 500);
        let mut answers = TxFrames::default();
        let mut deliver =
            |gw: &TxFrames, queue: &mut std::collections::VecDeque<Frame>, tf: u64| {
                answers.clear();
                for g in gw.as_slice() {
                    robot.on_frame(tf, g, &mut answers);
                }
                if !silent {
                    queue.extend(answers.as_slice().iter().copied());
                }
            };
        deliver(&gw, &mut queue, t + 510);
        let mut i = 0u64;
        while let Some(f) = queue.pop_front() {
            i += 1;
            assert!(i < 1000, "the cores keep talking");
            let tf = t + 520 + i;
            let mut feed = |core: &mut GatewayCore, f: &Frame, out: &mut TxFrames| {
                out.clear();
                core.on_frame(tf, f, out);
                fed += 1;
            };
            if !clean && rng.chance(0.3) {
                let g = mutate(&mut rng, &f);
                commander_injected += u64::from(g.id == commander);
                target_injected += u64::from(target_ids.contains(&g.id));
                feed(&mut core, &g, &mut gw);
                check(&core, &gw, tf);
                deliver(&gw, &mut queue, tf);
                injected += 1;
            }
            if !clean && rng.chance(0.3) {
                let g = random_frame(&mut rng, &ids);
                commander_injected += u64::from(g.id == commander);
                target_injected += u64::from(target_ids.contains(&g.id));
                feed(&mut core, &g, &mut gw);
                check(&core, &gw, tf);
                deliver(&gw, &mut queue, tf);
                injected += 1;
            }
            feed(&mut core, &f, &mut gw);
            check(&core, &gw, tf);
            deliver(&gw, &mut queue, tf);
        }
        robot.advance(t + 999);
        if k + 1 == GARBAGE {
            fuzz_torques = check(&core, &TxFrames::default(), t).law_torques;
        }
        let h = core.drives.health(t + 999);
        if clean && h.ready && h.fault == 0 {
            ready_after += 1;
            first_ready.get_or_insert(k - GARBAGE);
        }
    }
    let Tally {
        law_torques,
        stale_holds,
    } = check(&core, &TxFrames::default(), 0);
    let accounted =
        core.accepted + u64::from(core.counts.total()) + core.foreign_frames + core.held_frames;
    eprintln!(
        "{}{}: fed {fed} frames ({injected} random or mutated, {commander_injected} of them on \
         the commander's id, {target_injected} on the planner's): accepted {}, rejected {:?}, foreign {}, held {}; law torques \
         {fuzz_torques} under garbage, {} after it (drives ready in {ready_after} of 4000 clean \
         cycles), holds while stale {stale_holds}, law restarts {}",
        profile.name(),
        match (keep_learned, planner) {
            (true, _) => " (keep_learned_state)",
            (false, true) => " (a planner's target)",
            _ => "",
        },
        core.accepted,
        core.counts,
        core.foreign_frames,
        core.held_frames,
        law_torques - fuzz_torques,
        core.stop_counts().law_restarts
    );
    assert!(injected >= GARBAGE / 2, "{injected}");
    assert!(commander_injected >= GARBAGE / 40, "{commander_injected}");
    if planner {
        assert!(target_injected >= GARBAGE / 20, "{target_injected}");
        assert!(core.target_counts().unwrap().samples > 0);
    }
    assert_eq!(
        accounted, fed,
        "every frame is accepted, rejected, foreign or held"
    );
    assert!(core.counts.total() > 0);
    // The garbage reached the law, not only the supervision: it stepped under it, now and
    // then (at least once per 1000 cycles; a CiA 402 gateway with a fuzzed planner: 42 times
    // in 20 000, most garbage TPDO1s and estimates being repeats or breaking the target's
    // pairs).
    assert!(
        fuzz_torques >= GARBAGE / 1000,
        "{}: the law ran: {fuzz_torques}",
        profile.name()
    );
    // Back by itself: the drives ready within 1000 clean cycles (the wmr drives at once;
    // ODrive's and CiA 402's start-up, and ODrive's 500 ms pause before it re-arms an axis that
    // failed to), and the law stepping in at least a quarter of the 4000 cycles, in every
    // profile, seed and mode. How much more is not the gateway's doing: for ODrive and CiA 402
    // the robot is put back at its start while the target has run on for 21 s, so the law,
    // restarted or not, chases a large error with saturated torques and now and then spins the
    // robot past the IMU's ±20 rad/s; the gateway holds the drives until it slows down (ODrive:
    // torque 0, the axis stays armed and counts as ready; CiA 402: a quick stop, braked to a
    // halt, then the enable walk). Figures per seed: `cargo test --release --test can_fuzz --
    // random --nocapture` (docs/can.md).
    let first = first_ready.unwrap_or(u64::MAX);
    assert!(
        first <= 1_000,
        "{}: first ready {first} cycles after the garbage",
        profile.name()
    );
    let after = law_torques - fuzz_torques;
    assert!(
        after >= 1_000 && ready_after >= 1_000,
        "{}: after the garbage, ready in {ready_after} cycles, law torques {after}",
        profile.name()
    );
    assert!(stale_holds > 0, "stale feedback was seen and held");
    assert_eq!(core.encode_errors, 0);
    if !keep_learned && profile != ProfileKind::Wmr {
        assert!(
            core.stop_counts().law_restarts > 0,
            "the law restarted after the stops"
        );
    }
    Recovery {
        ready: ready_after,
        first_ready: first,
        law_restarts: core.stop_counts().law_restarts,
    }
}

/// How the gateway came back in the 4000 clean cycles after the garbage.
struct Recovery {
    /// Cycles in which both drives were ready, without a fault.
    ready: u64,
    /// The first of them, counted from the first clean cycle.
    first_ready: u64,
    law_restarts: u32,
}

/// Four seeds (a debug build: one), the law restarted after stops (the default) and kept: the
/// ready cycles of each.
fn fuzz_seeds(profile: ProfileKind, seed: u64) {
    let seeds = if cfg!(debug_assertions) { 1 } else { 4 };
    let mut cells = vec![format!("`{}`", profile.name())];
    for keep in [false, true] {
        let runs: Vec<Recovery> = (0..seeds)
            .map(|i| fuzz_frames(profile, seed + i * 7919, keep, false))
            .collect();
        let line: Vec<String> = runs
            .iter()
            .map(|r| {
                format!(
                    "{} (first {}, {} restarts)",
                    r.ready, r.first_ready, r.law_restarts
                )
            })
            .collect();
        eprintln!(
            "{}: ready in {} of 4000 clean cycles ({}), seeds {seed:#x} + 7919 i",
            profile.name(),
            line.join(", "),
            if keep { "law kept" } else { "law restarted" }
        );
        cells.push(
            runs.iter()
                .map(|r| r.ready.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    common::table::head(
        "recovery",
        &[
            "profile",
            "law restarted (default)",
            "law kept (`keep_learned_state`)",
        ],
    );
    common::table::row("recovery", &cells);
}

#[test]
fn random_and_mutated_frames_never_crash_the_gateway_and_are_all_counted() {
    fuzz_frames(ProfileKind::Wmr, 0x5EED_CAFE_F00D_0001, false, false);
}

/// With a planner on the bus (`target = "bus"`), its frames fuzzed too: never a law torque
/// without a fresh target, in every profile.
#[test]
fn random_and_mutated_frames_with_a_planner_never_crash_any_profile() {
    for (i, profile) in [ProfileKind::Wmr, ProfileKind::Odrive, ProfileKind::Cia402]
        .into_iter()
        .enumerate()
    {
        fuzz_frames(profile, 0x5EED_CAFE_F00D_0010 + i as u64, false, true);
    }
}

/// Four seeds, each with the law restarted after stops and with it keeping what it learned
/// (the config switch).
#[test]
fn random_and_mutated_frames_never_crash_an_odrive_gateway() {
    fuzz_seeds(ProfileKind::Odrive, 0x5EED_CAFE_F00D_0002);
}

#[test]
fn random_and_mutated_frames_never_crash_a_cia402_gateway() {
    fuzz_seeds(ProfileKind::Cia402, 0x5EED_CAFE_F00D_0003);
}

/// One random edit of a DBC line: a number changed, a sign or byte order flipped, a line
/// dropped or doubled.
fn mutate_text(rng: &mut Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(3) {
        let i = rng.below(lines.len() as u64) as usize;
        match rng.below(6) {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            2 => lines[i] = lines[i].replace("@1+", "@1-").replace("@1-", "@0+"),
            _ => {
                // Replace one number in the line with another.
                let l = &lines[i];
                let starts: Vec<usize> = l
                    .char_indices()
                    .filter(|&(j, c)| {
                        c.is_ascii_digit() && (j == 0 || !l.as_bytes()[j - 1].is_ascii_digit())
                    })
                    .map(|(j, _)| j)
                    .collect();
                if starts.is_empty() {
                    continue;
                }
                let j = starts[rng.below(starts.len() as u64) as usize];
                let end = l[j..]
                    .find(|c: char| !c.is_ascii_digit())
                    .map_or(l.len(), |e| j + e);
                let new = match rng.below(5) {
                    0 => "0".to_string(),
                    1 => "64".to_string(),
                    2 => "4294967296".to_string(),
                    3 => (rng.below(70)).to_string(),
                    _ => (rng.next() % 100_000).to_string(),
                };
                lines[i] = format!("{}{}{}", &l[..j], new, &l[end..]);
            }
        }
    }
    lines.join("\n")
}

#[test]
fn mutated_dbcs_give_a_clear_error_or_a_working_gateway() {
    let sc = scenario();
    let mut rng = Rng(0xDBC0_0000_0000_0042);
    let (mut refused, mut working) = (0, 0);
    for _ in 0..600 {
        let text = mutate_text(&mut rng, WMR_DBC);
        let plan = match Plan::from_dbc(&text) {
            Ok(p) => p,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                refused += 1;
                continue;
            }
        };
        let ctx = wmr::laws::LawContext {
            dt_s: plan.control_period_s(),
            ..sc.law_context()
        };
        let law = AnyLaw::new(LawKind::Ch4, &sc.laws, &ctx).unwrap();
        let Ok(drives) = Drives::new(
            ProfileKind::Wmr,
            &DriveSetup::new(&plan, &Wheels::default()),
        ) else {
            refused += 1;
            continue;
        };
        let Ok(mut core) = GatewayCore::new(
            plan.clone(),
            drives,
            Controller::direct(law),
            None,
            sc.target.clone(),
            10,
        ) else {
            refused += 1;
            continue;
        };
        // It runs: random frames on its own ids, ticks, a stop.
        let ids = core.rx_ids();
        let mut out = TxFrames::default();
        for k in 0..300u64 {
            out.clear();
            core.on_tick(1_000_000 + k * 1000, &mut out);
            let f = random_frame(&mut rng, &ids);
            core.on_frame(1_000_000 + k * 1000 + 10, &f, &mut out);
        }
        out.clear();
        core.on_stop(2_000_000, &mut out);
        working += 1;
    }
    eprintln!("mutated DBCs: {refused} refused with an error, {working} ran");
    assert!(refused > 100 && working > 50, "{refused} / {working}");
}

#[test]
fn a_dbc_whose_ranges_exceed_their_bits_is_refused_at_load() {
    // The review's case: Status_Rejected narrowed to 8 bits but still declared 0..65535.
    let bad = WMR_DBC.replace(
        "Status_Rejected : 24|16@1+ (1,0) [0|65535]",
        "Status_Rejected : 24|8@1+ (1,0) [0|65535]",
    );
    assert_ne!(bad, WMR_DBC);
    let e = Plan::from_dbc(&bad).unwrap_err().to_string();
    assert!(
        e.contains("Status_Rejected") && e.contains("does not fit"),
        "{e}"
    );
    // Declared honestly as 0..255: accepted, and counts beyond 255 saturate, never panic.
    let ok = bad.replace("24|8@1+ (1,0) [0|65535]", "24|8@1+ (1,0) [0|255]");
    let plan = Plan::from_dbc(&ok).unwrap();
    let sc = scenario();
    let law = sc.build_law(LawKind::Ch4).unwrap();
    let drives = Drives::new(
        ProfileKind::Wmr,
        &DriveSetup::new(&plan, &Wheels::default()),
    )
    .unwrap();
    let mut core = GatewayCore::new(
        plan.clone(),
        drives,
        Controller::direct(law),
        None,
        sc.target.clone(),
        10,
    )
    .unwrap();
    let mut out = TxFrames::default();
    let enc = &plan.messages[plan.message("WMR_EncR").unwrap()];
    let v = [0.0; MAX_SIGNALS];
    let good = enc.encode(&v, 0).unwrap();
    for k in 0..300u64 {
        let mut f = good;
        f.bytes_mut()[0] ^= 0xFF; // bad CRC
        out.clear();
        core.on_frame(1_000_000 + k, &f, &mut out);
    }
    for k in 0..20u64 {
        out.clear();
        core.on_tick(2_000_000 + k * 1000, &mut out);
    }
    assert_eq!(core.counts.crc, 300);
    assert_eq!(core.encode_errors, 0);
    out.clear();
    core.on_stop(3_000_000, &mut out);
    let status = &plan.messages[plan.message("WMR_GatewayStatus").unwrap()];
    let last = out.as_slice().last().unwrap();
    let mut s = [0.0; MAX_SIGNALS];
    status.decode_checked(last.bytes(), &mut s).unwrap();
    assert_eq!(s[status.signal("Status_Rejected").unwrap()], 255.0);
    let torque = &plan.messages[plan.message("WMR_TorqueCmd").unwrap()];
    let mut t = [0.0; MAX_SIGNALS];
    let zero = out.as_slice().iter().any(|f| {
        f.id == torque.id
            && torque.decode_checked(f.bytes(), &mut t).is_ok()
            && ["Torque_Mode", "Torque_R", "Torque_L"]
                .iter()
                .all(|n| t[torque.signal(n).unwrap()] == 0.0)
    });
    assert!(zero, "the final zero torque goes out");
}

#[test]
fn mutated_configs_give_a_clear_error_or_a_gateway() {
    mutate_config(Path::new("can-dbc/gateway.toml"), 0xC0F1_6000_0000_0007);
    mutate_config(
        Path::new("can-dbc/gateway-odrive.toml"),
        0xC0F1_6000_0000_0008,
    );
    mutate_config(
        Path::new("can-dbc/gateway-cia402.toml"),
        0xC0F1_6000_0000_0009,
    );
}

/// The drives' EDS, mutated (another drive than the one the config describes): the drive
/// emulator refuses it with an error naming the line or object, or the gateway, as the
/// drives' master, either runs the law with them or names the start-up step that failed.
/// Never a panic, and never a drive left silently unusable.
#[test]
fn mutated_edss_give_a_clear_error_a_running_gateway_or_a_named_problem() {
    use wmr::can::drives::EmulatedDrives;
    use wmr::can::profile::cia402::DRIVE_EDS;
    use wmr::can::robot::RobotCore;
    use wmr::can::robot::drives::cia402::Cia402Emulator;
    let l = loaded(ProfileKind::Cia402);
    let mut rng = Rng(0xED50_0000_0000_0402);
    let (mut refused, mut ran, mut named) = (0, 0, 0);
    let mut problems = std::collections::BTreeMap::<String, u32>::new();
    for _ in 0..300 {
        let eds = mutate_text(&mut rng, DRIVE_EDS);
        let setup = DriveSetup::new(&l.plan, &l.config.wheels).with_sync(l.config.sync);
        let drives = match Cia402Emulator::with_eds(&eds, &setup) {
            Ok(d) => EmulatedDrives::Cia402(d),
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("EDS"), "{e}");
                refused += 1;
                continue;
            }
        };
        let mut bus = common::bus::Bus::new(&l, 100);
        bus.robot = RobotCore::new(&l.scenario, l.plan.clone(), drives, Vec::new(), 1).unwrap();
        let mut law_torques = 0;
        for _ in 0..1500 {
            let frames = bus.cycle();
            if bus.gateway.drives.run_torques(&l.plan, &frames).is_some() {
                law_torques += 1;
            }
        }
        let p = bus.gateway.drives.problems();
        if law_torques > 500 {
            ran += 1;
        } else {
            assert!(
                !p.is_empty(),
                "neither running ({law_torques} law torques) nor a named problem"
            );
            named += 1;
            for q in p {
                *problems.entry(q).or_default() += 1;
            }
        }
    }
    eprintln!(
        "mutated EDSs: {refused} refused by the drive, {ran} ran the law, {named} a named \
         start-up problem: {problems:#?}"
    );
    assert!(
        refused > 20 && ran > 20 && named > 5,
        "{refused} / {ran} / {named}"
    );
}

/// ODrive's DBC (compiled in), mutated: the plan and both axes' messages are refused with an
/// error naming what does not fit, or every message decodes and encodes anything without a
/// panic.
#[test]
fn mutated_odrive_dbcs_give_a_clear_error_or_a_codec_that_never_panics() {
    use wmr::can::profile::odrive::{AxisMessages, ODRIVE_DBC, OdriveSignals};
    let mut rng = Rng(0xDBC0_0000_0D21_0E00);
    let (mut refused, mut working) = (0, 0);
    for _ in 0..400 {
        let text = mutate_text(&mut rng, ODRIVE_DBC);
        let built = Plan::from_dbc(&text).and_then(|plan| {
            OdriveSignals::new(&plan)?;
            let axes = [AxisMessages::new(&plan, 1)?, AxisMessages::new(&plan, 2)?];
            Ok((plan, axes))
        });
        let (plan, _axes) = match built {
            Ok(b) => b,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                refused += 1;
                continue;
            }
        };
        for m in &plan.messages {
            let mut v = [0.0; MAX_SIGNALS];
            for _ in 0..50 {
                let f = random_frame(&mut rng, &[m.id]);
                let _ = m.decode_checked(f.bytes(), &mut v);
                for x in v.iter_mut() {
                    *x = match rng.below(4) {
                        0 => f64::NAN,
                        1 => f64::INFINITY,
                        2 => -1e30,
                        _ => (rng.next() as i64) as f64 / 1e9,
                    };
                }
                let _ = m.encode(&v, 0);
                let _ = m.encode_saturated(&v, 0);
            }
        }
        working += 1;
    }
    eprintln!("mutated ODrive DBCs: {refused} refused with an error, {working} worked");
    assert!(refused > 50 && working > 50, "{refused} / {working}");
}

fn mutate_config(path: &Path, seed: u64) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut rng = Rng(seed);
    let (mut refused, mut built) = (0, 0);
    let edits = [
        "law = \"nope\"",
        "rt_priority = 500",
        "rt_priority = -1",
        "scenario = \"missing.toml\"",
        "dbc = \"missing.dbc\"",
        "unknown = 1",
        "law = 3",
        "[table]",
        "scenario = ",
        "profile = \"canopen\"",
        "profile = \"odrive\"",
        "profile = \"wmr\"",
        "[wheels.right]\ngear_ratio = -2.0",
        "[wheels.left]\ndirection = 0",
        "[wheels.left]\nnode_id = 300",
        "[wheels.right]\nnode_id = 70",
        "[wheels.front]\nnode_id = 1",
        "sync = \"robot\"",
        "sync = \"external\"",
        "[wheels.right]\nrated_torque_nm = 0",
    ];
    for _ in 0..200 {
        let mut t = text.clone();
        match rng.below(3) {
            0 => t.push_str(&format!(
                "\n{}\n",
                edits[rng.below(edits.len() as u64) as usize]
            )),
            1 => t = mutate_text(&mut rng, &t),
            _ => {
                let cut = rng.below(t.len() as u64) as usize;
                t.truncate(cut);
            }
        }
        match GatewayConfig::from_toml(&t, path) {
            Ok(loaded) => match loaded.core(10, 1) {
                Ok(_) => built += 1,
                Err(e) => {
                    assert!(!e.to_string().is_empty());
                    refused += 1
                }
            },
            Err(e) => {
                assert!(e.to_string().contains("gateway"), "{e}");
                refused += 1;
            }
        }
    }
    eprintln!(
        "mutated {}: {refused} refused with an error, {built} built a gateway",
        path.display()
    );
    assert!(refused > 50 && built > 5, "{refused} / {built}");
}
