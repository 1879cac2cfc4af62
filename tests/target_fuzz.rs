//! Random and mutated target files (issue 16, item 6): whatever a planner or a broken export
//! writes, loading either refuses it with a typed error naming a line of the file (or the field
//! of the declaration) or gives a spline that is finite everywhere and within its limits. No
//! panic: a panic fails this test with the input that caused it.

use std::path::PathBuf;

use wmr::model::{FileSpec, FileTarget, PathLimits, TargetFileError};

/// SplitMix64: a small seeded generator, so a failure names a reproducible case.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

const AISLE: &str = include_str!("../scenarios/paths/aisle-loop.csv");

/// A planner's samples: 0.4 m/s along x with a lateral swing.
fn samples() -> String {
    let mut text = String::from("t_s,x_m,y_m\n");
    let mut t: f64 = 0.0;
    for i in 0..50 {
        text += &format!("{t},{},{}\n", 0.4 * t, 0.3 * (0.5 * t).sin());
        t += 0.2 + 0.1 * f64::from(i % 3);
    }
    text
}

/// A number a planner or a broken export might write.
fn odd_number(rng: &mut Rng) -> String {
    const ODD: [&str; 12] = [
        "NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "", " ", "0x10", "1,5", "--1", "1e",
    ];
    match rng.below(3) {
        0 => ODD[rng.below(ODD.len())].to_owned(),
        1 => format!(
            "{}",
            (rng.unit() - 0.5) * 10f64.powi(rng.below(12) as i32 - 3)
        ),
        _ => format!("{}", rng.below(100)),
    }
}

/// One of a handful of edits to `text`.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let n = lines.len();
    match rng.below(8) {
        0 => {
            // A field replaced.
            let i = rng.below(n);
            let mut fields: Vec<String> = lines[i].split(',').map(str::to_owned).collect();
            let f = rng.below(fields.len());
            fields[f] = odd_number(rng);
            lines[i] = fields.join(",");
        }
        1 => {
            let i = rng.below(n);
            lines.remove(i);
        }
        2 => {
            let i = rng.below(n);
            let copy = lines[i].clone();
            lines.insert(rng.below(n), copy);
        }
        3 => {
            let (i, j) = (rng.below(n), rng.below(n));
            lines.swap(i, j);
        }
        4 => lines.truncate(rng.below(n + 1)),
        5 => {
            // A byte of a line replaced by one a broken writer might emit.
            const BYTES: &[u8] = b"0123456789.,-+eE \t;\"\r";
            let i = rng.below(n);
            let mut bytes = lines[i].clone().into_bytes();
            if !bytes.is_empty() {
                let at = rng.below(bytes.len());
                bytes[at] = BYTES[rng.below(BYTES.len())];
            }
            lines[i] = String::from_utf8_lossy(&bytes).into_owned();
        }
        6 => {
            // An extra column.
            let i = rng.below(n);
            lines[i].push(',');
            lines[i].push_str(&odd_number(rng));
        }
        _ => {
            // A point moved far away, or onto its neighbour.
            let i = 1 + rng.below(n.saturating_sub(1).max(1));
            if i < n {
                lines[i] = if rng.below(2) == 0 {
                    lines[i - 1].clone()
                } else {
                    lines[i].replace('.', "00.")
                };
            }
        }
    }
    lines.join("\n") + "\n"
}

/// A declaration, usually sane (limits above what the base files ask, a profile below them),
/// sometimes not.
fn spec(rng: &mut Rng, waypoints: bool) -> FileSpec {
    let mut value = |sane: f64, spread: f64| match rng.below(40) {
        0 => f64::NAN,
        1 => -sane,
        2 => 0.0,
        3 => sane * 100.0,
        _ => sane * (1.0 + spread * rng.unit()),
    };
    let limits = PathLimits {
        max_speed_m_s: value(1.0, 1.0),
        max_acceleration_m_s2: value(1.0, 1.0),
        max_curvature_per_m: value(3.0, 1.0),
    };
    let (cruise, accel) = (value(0.6, -0.5), value(0.3, -0.5));
    let time_scale = value(1.0, 2.0);
    let waypoints = waypoints != (rng.below(20) == 0);
    FileSpec {
        path: PathBuf::from("fuzz.csv"),
        cruise_m_s: waypoints.then_some(cruise),
        accel_m_s2: waypoints.then_some(accel),
        time_scale: (rng.below(4) == 0).then_some(time_scale),
        limits,
    }
}

/// A refusal names a line of the file (or the declaration's field) and says something.
fn check_refusal(e: &TargetFileError, text: &str) {
    let message = e.to_string();
    assert!(!message.is_empty());
    assert!(e.field().starts_with("target."), "{message}");
    if let Some(line) = e.line() {
        assert!(
            line >= 1 && line <= text.lines().count().max(1),
            "{message}"
        );
        assert!(message.contains(&format!("line {line}")), "{message}");
    }
}

/// A loaded target: finite everywhere, at rest beyond its ends, within its speed limit.
fn check_loaded(t: &FileTarget, spec: &FileSpec) {
    let knots = t.knot_times_s();
    let (first, last) = (knots[0], knots[knots.len() - 1]);
    let span = last - first;
    for i in 0..=200 {
        let at = first - 1.0 + (span + 2.0) * f64::from(i) / 200.0;
        let d = t.at(at);
        let values = [d.pos_m, d.vel_m_s, d.acc_m_s2];
        assert!(
            values.iter().all(|v| v.iter().all(|x| x.is_finite())),
            "t = {at}: {d:?}"
        );
        if at < first || at > last {
            assert_eq!(d.vel_m_s.norm(), 0.0, "t = {at}");
        }
    }
    for w in knots.windows(2) {
        let mid = t.at(0.5 * (w[0] + w[1]));
        let limit = spec.limits.max_speed_m_s;
        assert!(
            mid.vel_m_s.norm() <= limit * (1.0 + 1e-12),
            "{mid:?} vs {limit}"
        );
    }
}

#[test]
fn random_and_mutated_target_files_are_refused_with_their_line_or_load_finite() {
    let bases = [(AISLE.to_owned(), true), (samples(), false)];
    let mut rng = Rng(16);
    let (mut loaded, mut refused) = (0u32, 0u32);
    let mut kinds = std::collections::BTreeMap::new();
    for case in 0..20_000u32 {
        let (base, waypoints) = &bases[rng.below(2)];
        let mut text = base.clone();
        for _ in 0..=rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        if case % 50 == 0 {
            // Now and then, noise.
            text = (0..rng.below(200))
                .map(|_| b"0123456789.,-e\nxy_mts"[rng.below(21)] as char)
                .collect();
        }
        let spec = spec(&mut rng, *waypoints);
        let result = std::panic::catch_unwind(|| FileTarget::from_text(spec.clone(), &text));
        match result {
            Err(_) => panic!("case {case} panicked on\n{spec:?}\n{text}"),
            Ok(Ok(target)) => {
                check_loaded(&target, &spec);
                loaded += 1;
            }
            Ok(Err(e)) => {
                check_refusal(&e, &text);
                let kind = format!("{e:?}");
                let kind = kind.split([' ', '{']).next().unwrap_or("").to_owned();
                *kinds.entry(kind).or_insert(0u32) += 1;
                refused += 1;
            }
        }
    }
    println!("20 000 target files: {loaded} loaded, {refused} refused: {kinds:?}");
    // Every kind of refusal a file can earn is met.
    for kind in [
        "Header",
        "Width",
        "Number",
        "NonFinite",
        "Time",
        "Repeated",
        "TooFew",
    ] {
        assert!(kinds.contains_key(kind), "no `{kind}` refusal in {kinds:?}");
    }
    // Both outcomes are exercised: the mutations are neither all fatal nor all harmless.
    assert!(
        loaded > 2000 && refused > 2000,
        "{loaded} loaded, {refused} refused"
    );
}
