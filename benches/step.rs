//! Speed figures: ns per control step for each law, and the wall time of the 60 s circle
//! scenario, on one core. Printed, never asserted. Run: `cargo bench --bench step`.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use wmr::config::Scenario;
use wmr::laws::{Law, LawKind};
use wmr::sim::{record_frames, record_inputs, simulate};

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/circle.toml");
    let scenario = Scenario::load(&path).expect("circle scenario");
    // `cargo test --benches` passes no `--bench`: keep that run short.
    let quick = !std::env::args().any(|a| a == "--bench");
    let repeats = if quick { 1 } else { 15 };

    println!(
        "machine: {} logical CPUs; {}",
        available_cpus(),
        cpu_model()
    );
    println!(
        "{:<9} {:>14} {:>14} {:>18} {:>16}",
        "law", "median ns/step", "p99 ns/step", "60 s scenario [ms]", "× real time"
    );
    for law in LawKind::ALL {
        // Record the closed loop's inputs once, then time the bare law on them.
        let inputs = record_inputs(&scenario, law, scenario.steps()).unwrap();
        let mut per_step = Vec::new();
        for _ in 0..repeats {
            let mut controller = scenario.build_law(law).unwrap();
            for chunk in inputs.chunks(1000) {
                let start = Instant::now();
                for input in chunk {
                    black_box(controller.step(black_box(input)));
                }
                per_step.push(start.elapsed().as_nanos() as f64 / chunk.len() as f64);
            }
        }
        per_step.sort_by(f64::total_cmp);
        let median = per_step[per_step.len() / 2];
        let p99 = per_step[(per_step.len() * 99) / 100];

        let mut walls = Vec::new();
        for _ in 0..repeats.min(5) {
            let start = Instant::now();
            black_box(simulate(&scenario, law).unwrap());
            walls.push(start.elapsed().as_secs_f64());
        }
        walls.sort_by(f64::total_cmp);
        let wall = walls[walls.len() / 2];
        println!(
            "{:<9} {:>14.0} {:>14.0} {:>18.1} {:>16.0}",
            law.name(),
            median,
            p99,
            wall * 1e3,
            scenario.duration_s / wall
        );
    }
    realistic_sensing(repeats);
}

/// The controller on realistic sensing: the estimator (wheel filter, EKF, late poses
/// re-filtered) and the law per step, beside the bare law on the inputs the estimator gave it.
fn realistic_sensing(repeats: usize) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/realistic-sensing.toml");
    let mut scenario = Scenario::load(&path).expect("realistic-sensing scenario");
    scenario.duration_s = 60.0;
    scenario.metrics.steady_to_s = 60.0;
    println!(
        "\nrealistic-sensing (60 s): {:<9} {:>22} {:>22} {:>14}",
        "law", "estimator + law ns/step", "bare law ns/step", "p99 ns/step"
    );
    for law in LawKind::ALL {
        let frames = record_frames(&scenario, law, scenario.steps()).unwrap();
        let inputs = record_inputs(&scenario, law, scenario.steps()).unwrap();
        let mut with_estimator = Vec::new();
        let mut bare = Vec::new();
        for _ in 0..repeats {
            let mut controller = scenario.controller(law, &scenario.laws).unwrap();
            for chunk in frames.chunks(1000) {
                let start = Instant::now();
                for (frame, target) in chunk {
                    let _ = black_box(controller.step(black_box(frame), black_box(target)));
                }
                with_estimator.push(start.elapsed().as_nanos() as f64 / chunk.len() as f64);
            }
            let mut l = scenario.build_law(law).unwrap();
            for chunk in inputs.chunks(1000) {
                let start = Instant::now();
                for input in chunk {
                    black_box(l.step(black_box(input)));
                }
                bare.push(start.elapsed().as_nanos() as f64 / chunk.len() as f64);
            }
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let p99 = {
            let mut v = with_estimator.clone();
            v.sort_by(f64::total_cmp);
            v[(v.len() * 99) / 100]
        };
        println!(
            "{:<26}{:<9} {:>22.0} {:>22.0} {:>14.0}",
            "",
            law.name(),
            median(&mut with_estimator),
            median(&mut bare),
            p99
        );
    }
}

fn available_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}
