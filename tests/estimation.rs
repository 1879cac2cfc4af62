//! The estimator over many seeds, and the whole CSV's determinism under noise.
//!
//! Consistency in the sense of Bar-Shalom, Li & Kirubarajan 2001, "Estimation with
//! Applications to Tracking and Navigation", §5.4.2: over N independent runs, at each instant
//! k the average NEES ε̄_k = (1/N) Σ (x − x̂)ᵀP⁻¹(x − x̂) of an honest filter with n states has
//! N·ε̄_k ~ χ²(nN), so ε̄_k lies in [χ²_{0.025}(nN), χ²_{0.975}(nN)]/N at 95 % of the instants.
//! The instants of one run are strongly correlated (errors and NEES move over seconds), so a
//! window's K instants are not K independent samples: the test is the per-instant one, and the
//! window's time-average is reported beside it. Per state, the normalized error (x_i − x̂_i)/σ_i
//! says which states are optimistic (mean square above 1) or pessimistic (below 1).

use std::path::{Path, PathBuf};
use std::process::Command;

use wmr::config::Scenario;
use wmr::estimation::{Estimator, EstimatorConfig};
use wmr::laws::LawKind;
use wmr::sensors::wrap_angle;
use wmr::sim::{Run, RunStatus, simulate};

const REFERENCE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/realistic-sensing.toml"
);

/// Runs per Monte Carlo set (N ≥ 10).
const RUNS: u64 = 12;

/// The 97.5 % standard normal quantile.
const Z_975: f64 = 1.959_963_984_540_054;

/// χ²(k) quantile at the standard normal quantile z, by the Wilson–Hilferty approximation
/// ("The distribution of chi-square", PNAS 17, 1931): k(1 − 2/(9k) + z√(2/(9k)))³, within
/// 0.01 % of the exact quantile at the k = 7N used here.
fn chi2_quantile(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

/// What one instant of one run says: the NEES, and per state the normalized error.
struct Instant {
    nees: f64,
    z: [f64; STATES],
}

const STATES: usize = 9;
const STATE_NAMES: [&str; STATES] = ["x", "y", "θ", "γ̇_R", "γ̇_L", "η̇", "b_g", "φ̇_R", "φ̇_L"];

/// realistic-sensing for `duration_s` with the sensors' seed `seed` and, if given, another
/// estimator tuning.
fn realistic(seed: u64, duration_s: f64, estimator: Option<EstimatorConfig>) -> Scenario {
    let mut s = Scenario::load(Path::new(REFERENCE)).expect("the reference scenario");
    s.duration_s = duration_s;
    s.metrics.steady_from_s = 0.5 * duration_s;
    s.metrics.steady_to_s = duration_s;
    s.metrics.initial_to_s = 1.0;
    s.sensors
        .as_mut()
        .expect("realistic-sensing declares sensors")
        .seed = seed;
    if estimator.is_some() {
        s.estimator = estimator;
    }
    s.validate(Path::new(REFERENCE)).expect("a valid variant");
    s
}

/// The instants of `run` in [from_s, to_s).
fn window(run: &Run, from_s: f64, to_s: f64) -> Vec<Instant> {
    run.samples
        .iter()
        .filter(|s| s.t_s >= from_s - 1e-9 && s.t_s < to_s - 1e-9)
        .map(|s| {
            let e = s.estimate.expect("the estimator has started");
            let normalized = |truth: f64, estimate: f64, sd: f64| (truth - estimate) / sd;
            Instant {
                nees: e.nees,
                z: [
                    normalized(s.pose.x_m, e.pose.x_m, e.std.pose[0]),
                    normalized(s.pose.y_m, e.pose.y_m, e.std.pose[1]),
                    wrap_angle(s.pose.theta_rad - e.pose.theta_rad) / e.std.pose[2],
                    normalized(e.true_slip_m_s[0], e.slip_m_s[0], e.std.slip_m_s[0]),
                    normalized(e.true_slip_m_s[1], e.slip_m_s[1], e.std.slip_m_s[1]),
                    normalized(e.true_slip_m_s[2], e.slip_m_s[2], e.std.slip_m_s[2]),
                    normalized(
                        e.true_gyro_bias_rad_s,
                        e.gyro_bias_rad_s,
                        e.std.gyro_bias_rad_s,
                    ),
                    normalized(
                        s.wheel_speed_rad_s[0],
                        e.wheel_speed_rad_s[0],
                        e.std.wheel_speed_rad_s[0],
                    ),
                    normalized(
                        s.wheel_speed_rad_s[1],
                        e.wheel_speed_rad_s[1],
                        e.std.wheel_speed_rad_s[1],
                    ),
                ],
            }
        })
        .collect()
}

/// The Monte Carlo figures of one window.
#[derive(Debug)]
struct Consistency {
    runs: usize,
    instants: usize,
    /// The two-sided 95 % interval of ε̄_k.
    interval: (f64, f64),
    /// Fractions of the instants with ε̄_k inside, above and below it.
    inside: f64,
    above: f64,
    below: f64,
    /// ε̄ averaged over the window, and its extremes.
    time_average: f64,
    max: f64,
    /// Per state, the mean and the mean square of the normalized error over runs and window.
    z_mean: [f64; STATES],
    z2_mean: [f64; STATES],
}

impl Consistency {
    fn of(runs: &[Vec<Instant>]) -> Consistency {
        let n = runs.len();
        let k = runs[0].len();
        assert!(runs.iter().all(|r| r.len() == k) && k > 0);
        let dof = (Estimator::NEES_DOF * n) as f64;
        let interval = (
            chi2_quantile(dof, -Z_975) / n as f64,
            chi2_quantile(dof, Z_975) / n as f64,
        );
        let (mut inside, mut above, mut below, mut sum, mut max) = (0, 0, 0, 0.0, 0.0f64);
        let (mut z_mean, mut z2_mean) = ([0.0; STATES], [0.0; STATES]);
        for i in 0..k {
            let eps = runs.iter().map(|r| r[i].nees).sum::<f64>() / n as f64;
            assert!(eps.is_finite(), "NEES at instant {i}");
            if eps < interval.0 {
                below += 1;
            } else if eps > interval.1 {
                above += 1;
            } else {
                inside += 1;
            }
            sum += eps;
            max = max.max(eps);
            for r in runs {
                for s in 0..STATES {
                    z_mean[s] += r[i].z[s];
                    z2_mean[s] += r[i].z[s] * r[i].z[s];
                }
            }
        }
        let samples = (n * k) as f64;
        Consistency {
            runs: n,
            instants: k,
            interval,
            inside: inside as f64 / k as f64,
            above: above as f64 / k as f64,
            below: below as f64 / k as f64,
            time_average: sum / k as f64,
            max,
            z_mean: z_mean.map(|v| v / samples),
            z2_mean: z2_mean.map(|v| v / samples),
        }
    }

    fn print(&self, what: &str) {
        println!(
            "{what}: {} runs × {} instants; ε̄ interval [{:.2}, {:.2}] (7 states); inside {:.1} %, \
             above {:.1} %, below {:.1} %; time-average ε̄ {:.2} (max {:.2})",
            self.runs,
            self.instants,
            self.interval.0,
            self.interval.1,
            100.0 * self.inside,
            100.0 * self.above,
            100.0 * self.below,
            self.time_average,
            self.max
        );
        for (s, name) in STATE_NAMES.iter().enumerate() {
            let verdict = match self.z2_mean[s] {
                v if v > 1.5 => "optimistic",
                v if v < 0.67 => "pessimistic",
                _ => "about right",
            };
            println!(
                "  {:5} mean z {:+.2}, mean z² {:7.2} ({verdict})",
                name, self.z_mean[s], self.z2_mean[s]
            );
        }
    }
}

/// Runs the seeds 1..=RUNS (the reference itself uses 7: a seed of its own) and takes the
/// instants of each window.
fn monte_carlo(
    duration_s: f64,
    estimator: Option<EstimatorConfig>,
    windows: &[(f64, f64)],
) -> Vec<Consistency> {
    let mut per_window: Vec<Vec<Vec<Instant>>> = windows.iter().map(|_| Vec::new()).collect();
    for seed in 1..=RUNS {
        let scenario = realistic(seed, duration_s, estimator);
        let run = simulate(&scenario, LawKind::Ch4).expect("ch4 builds");
        assert_eq!(run.status, RunStatus::Completed, "seed {seed} diverged");
        for (w, &(from, to)) in windows.iter().enumerate() {
            per_window[w].push(window(&run, from, to));
        }
    }
    per_window
        .iter()
        .map(|runs| Consistency::of(runs))
        .collect()
}

#[test]
fn wilson_hilferty_gives_the_chi_square_quantiles() {
    // Exact quantiles (scipy.stats.chi2.ppf): χ²(84) and χ²(140) at 2.5 % and 97.5 %.
    for (k, lo, hi) in [
        (84.0, 60.539_811, 111.242_259),
        (140.0, 109.136_868, 174.647_832),
    ] {
        assert!((chi2_quantile(k, -Z_975) / lo - 1.0).abs() < 2e-4);
        assert!((chi2_quantile(k, Z_975) / hi - 1.0).abs() < 2e-4);
    }
}

/// The shipped estimator on realistic-sensing over 12 seeds: during the slip's rise and long
/// after (see the module's documentation for the test). What it guarantees, asserted: once the
/// slip has settled it is not optimistic (ε̄_k above the interval at no more than 5 % of the
/// instants, 2.5 % for an honest filter; the window's mean at most the 7 the states allow) and
/// errs on the safe side by at most a factor 2 in variance; pose and slip are not optimistic
/// by more than that factor in variance; the gyro bias still carries the error the rise left in
/// it 100 s on (its mean normalized error +0.5 to +0.8 over two sets of seeds), within a factor
/// 2 in σ. Not asserted, only reported: the rise, where the filter is far from consistent.
#[test]
fn nees_of_the_shipped_estimator_over_seeds() {
    let figures = monte_carlo(120.0, None, &[(10.0, 20.0), (100.0, 120.0)]);
    figures[0].print("realistic-sensing, shipped tuning, t in [10, 20) s (after the rise)");
    figures[1].print("realistic-sensing, shipped tuning, t in [100, 120) s (settled)");
    let settled = &figures[1];
    assert!(settled.above <= 0.05, "{settled:?}");
    assert!(
        (0.5 * 7.0..=7.0).contains(&settled.time_average),
        "{settled:?}"
    );
    for (z2, name) in settled.z2_mean.iter().zip(STATE_NAMES).take(6) {
        assert!(*z2 <= 2.0, "{name}: {settled:?}");
    }
    assert!(settled.z2_mean[6] <= 4.0, "b_g: {settled:?}");
}

/// The same filter with random walks that cover what the plant does (slip rising at up to
/// 0.4 m/s² in the first seconds: slip walk 1e-2 m/s²/√Hz instead of 1e-4; the wheels'
/// unmodelled acceleration following the disturbance torque: 3 rad/s³/√Hz instead of 0.3):
/// from 5 s on it is never optimistic, which says the covariance bookkeeping (Jacobians,
/// process noise, re-filtering of late poses) is sound and the shipped figures are a matter
/// of tuning.
#[test]
fn with_walks_that_cover_the_plant_the_filter_is_not_optimistic_after_the_rise() {
    let tuned = EstimatorConfig {
        slip_walk_m_s2_sqrt_hz: 1e-2,
        wheel_acceleration_walk_rad_s3_sqrt_hz: 3.0,
        ..EstimatorConfig::default()
    };
    let figures = monte_carlo(40.0, Some(tuned), &[(5.0, 40.0)]);
    figures[0].print("realistic-sensing, slip walk 1e-2, wheel walk 3, t in [5, 40) s");
    let f = &figures[0];
    assert!(f.above <= 0.05 && f.time_average <= 7.0, "{f:?}");
    for (z2, name) in f.z2_mean.iter().zip(STATE_NAMES).take(Estimator::NEES_DOF) {
        assert!(*z2 <= 2.0, "{name}: {f:?}");
    }
}

// ----------------------------------------------------------------------------- determinism

/// `wmr simulate` of a 2 s realistic-sensing variant with sensor seed `seed`: the CSV's bytes.
fn csv_of_seed(seed: u64, tag: &str) -> Vec<u8> {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("wmr-est-det-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scenario: PathBuf = dir.join("det.toml");
    std::fs::write(
        &scenario,
        format!(
            "base = \"{REFERENCE}\"\nname = \"det\"\nduration_s = 2.0\n\
             [metrics]\nsteady_from_s = 1.0\nsteady_to_s = 2.0\ninitial_to_s = 1.0\n\
             [sensors]\nseed = {seed}\n[sensors.pose]\ndropout_probability = 0.1\n"
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wmr"))
        .args(["simulate", "--scenario"])
        .arg(&scenario)
        .args(["--law", "ch4", "--out"])
        .arg(&dir)
        .output()
        .expect("run wmr");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read(dir.join("det-ch4.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    csv
}

/// With noise on every sensor, the same seed gives the same bits of the whole CSV (two
/// processes), and another seed other bits: in the sensor frames from the first instant on
/// and, through the estimator and the law, in the trajectory.
#[test]
fn the_same_seed_gives_the_same_csv_and_another_seed_another() {
    let (a, b, c) = (
        csv_of_seed(7, "a"),
        csv_of_seed(7, "b"),
        csv_of_seed(8, "c"),
    );
    assert!(a.len() > 100_000, "{} bytes", a.len());
    assert!(a == b, "same seed, different CSV");
    assert!(a != c, "another seed, the same CSV");
    let rows = |csv: &[u8]| -> Vec<Vec<String>> {
        String::from_utf8(csv.to_vec())
            .unwrap()
            .lines()
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect()
    };
    let (ra, rc) = (rows(&a), rows(&c));
    assert_eq!(ra.len(), rc.len());
    assert_eq!(ra[0], rc[0], "header");
    let col = |name: &str| ra[0].iter().position(|h| h == name).unwrap();
    // The gyro's reading at t = 0 is noise of the seed; the plant has not moved yet.
    assert_ne!(ra[1][col("gyro_rad_s")], rc[1][col("gyro_rad_s")]);
    assert_eq!(ra[1][col("x_m")], rc[1][col("x_m")]);
    // By the end the trajectory differs too.
    let last = ra.len() - 1;
    assert_ne!(ra[last][col("x_m")], rc[last][col("x_m")]);
}
