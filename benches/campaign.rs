//! Speed of `wmr campaign`: samples per second of `campaigns/robustness.toml` (every law on
//! each sample, 60 s each) on 1 thread and on all cores, and what 200 samples would take.
//! Printed, never asserted. Run: `cargo bench --bench campaign`.

use std::path::Path;
use std::time::Instant;

use wmr::campaign::{Campaign, Known, Options, run};

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/robustness.toml");
    let campaign = Campaign::load(&path).expect("the shipped campaign");
    // `cargo test --benches` passes no `--bench`: keep that run short.
    let quick = !std::env::args().any(|a| a == "--bench");
    let samples = if quick { 2 } else { 40 };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "campaign {}: {samples} samples × 5 laws, {} s each; {cores} logical CPUs",
        campaign.name(),
        campaign.base().duration_s
    );
    // CPU time beside wall time: on a machine shared with other jobs, wall time alone hides
    // whether the threads got their cores.
    println!(
        "{:>8} {:>10} {:>10} {:>12} {:>10} {:>24}",
        "threads", "wall [s]", "cpu [s]", "samples/s", "runs/s", "200 samples wall [s]"
    );
    let mut thread_counts = vec![1];
    if cores > 1 {
        thread_counts.push(cores);
    }
    for threads in thread_counts {
        let options = Options {
            samples,
            seed: campaign.distribution().seed,
            threads,
        };
        let (started, cpu0) = (Instant::now(), cpu_s());
        let lines = run(
            &campaign,
            &options,
            &Known::default(),
            &mut std::io::sink(),
            &mut |_| {},
        )
        .expect("the campaign runs");
        let (wall, cpu) = (started.elapsed().as_secs_f64(), cpu_s() - cpu0);
        let rate = samples as f64 / wall;
        println!(
            "{threads:>8} {wall:>10.2} {cpu:>10.2} {rate:>12.2} {:>10.1} {:>24.1}",
            lines.len() as f64 / wall,
            200.0 / rate
        );
    }
}

/// CPU time of this process, all threads [s].
fn cpu_s() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec for the call to fill.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_PROCESS_CPUTIME_ID)");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}
