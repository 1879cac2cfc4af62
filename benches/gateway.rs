//! The gateway's own cost, without a kernel: frame in → frame out through the pure core
//! (decode, supervision, the drive profile, the law's step, encode), per drive profile, next
//! to the law's bare step. The frames are those of the 60 s circle, recorded once from the
//! in-process closed loop (tests/common/bus.rs) and replayed into a fresh core; each timed
//! call is the one that completes a drive cycle and so runs the law. Printed, never asserted.
//! Run: `cargo bench --bench gateway`.

use std::hint::black_box;
use std::time::Instant;

use wmr::can::drives::ProfileKind;
use wmr::can::gateway::TxFrames;
use wmr::laws::{Law, LawKind};
use wmr::sim::record_inputs;

#[path = "../tests/common/bus.rs"]
#[allow(dead_code)]
mod bus;

fn quantiles(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[(v.len() * 99) / 100])
}

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    let repeats = if quick { 1 } else { 10 };
    println!(
        "gateway core, frame in -> frame out (the frame that completes a drive cycle; no kernel), \
         circle 60 s, law ch4, {repeats} replays"
    );
    println!(
        "{:<24} {:>12} {:>12} {:>10}",
        "path", "median ns", "p99 ns", "samples"
    );
    let law_row = {
        let l = bus::loaded(ProfileKind::Wmr);
        let sc = &l.scenario;
        let inputs = record_inputs(sc, LawKind::Ch4, sc.steps()).unwrap();
        let mut t = Vec::new();
        for _ in 0..repeats {
            let mut law = sc.build_law(LawKind::Ch4).unwrap();
            for input in &inputs {
                let start = Instant::now();
                black_box(law.step(black_box(input)));
                t.push(start.elapsed().as_nanos() as f64);
            }
        }
        t
    };
    let (m, p) = quantiles(law_row.clone());
    println!(
        "{:<24} {:>12.0} {:>12.0} {:>10}",
        "law ch4, bare step",
        m,
        p,
        law_row.len()
    );
    for profile in [ProfileKind::Wmr, ProfileKind::Odrive, ProfileKind::Cia402] {
        let l = bus::loaded(profile);
        let steps = if quick { 5000 } else { l.scenario.steps() };
        let mut b = bus::Bus::new(&l, 10);
        b.record = true;
        for _ in 0..steps {
            b.cycle();
        }
        let mut times = Vec::new();
        let mut out = TxFrames::default();
        for _ in 0..repeats {
            let mut core = l.core(10, 1).unwrap();
            for input in &b.inputs {
                out.clear();
                match *input {
                    bus::GatewayInput::Tick(t) => core.on_tick(t, &mut out),
                    bus::GatewayInput::Frame(t, f) => {
                        let before = core.steps_run;
                        let start = Instant::now();
                        core.on_frame(t, black_box(&f), &mut out);
                        let ns = start.elapsed().as_nanos() as f64;
                        if core.steps_run != before {
                            times.push(ns);
                        }
                    }
                }
                black_box(out.as_slice());
            }
        }
        let (m, p) = quantiles(times.clone());
        println!(
            "{:<24} {:>12.0} {:>12.0} {:>10}",
            format!("gateway, {}", profile.name()),
            m,
            p,
            times.len()
        );
    }
}
