//! Each sensor model's statistics measured from its own output, against what its declaration
//! says: the gyro's noise density, bias and bias walk (IEEE Std 952-1997's model, read off the
//! Allan deviation as El-Sheimy, Hou & Niu 2008 do: "Analysis and modeling of inertial sensors
//! using Allan variance", IEEE Trans. Instrum. Meas. 57(1)), the encoders' quantization and
//! their drives' speed estimates (PLL and M method), the localization's latency, dropouts and
//! noise, and every sensor's sampling instants on the control grid.

use std::f64::consts::{PI, TAU};

use nalgebra::Vector2;
use wmr::model::{Measurement, Pose};
use wmr::sensors::{
    EncoderConfig, GyroConfig, PoseConfig, SensorFrame, Sensors, SensorsConfig, SpeedEstimate,
};

/// The control period every test samples on [s].
const DT_S: f64 = 1e-3;

fn declared(config: SensorsConfig) -> Sensors {
    config.validate(DT_S).expect("a valid sensor declaration");
    Sensors::new(&config, [0.0, 0.0], DT_S)
}

fn only_gyro(seed: u64, gyro: GyroConfig) -> Sensors {
    declared(SensorsConfig {
        seed,
        encoders: None,
        gyro: Some(gyro),
        pose: None,
    })
}

fn only_encoders(encoders: EncoderConfig) -> Sensors {
    declared(SensorsConfig {
        seed: 0,
        encoders: Some(encoders),
        gyro: None,
        pose: None,
    })
}

fn only_pose(seed: u64, pose: PoseConfig) -> Sensors {
    declared(SensorsConfig {
        seed,
        encoders: None,
        gyro: None,
        pose: Some(pose),
    })
}

/// The control instant k (as the closed loop's clock: k periods).
fn t_of(k: usize) -> f64 {
    k as f64 * DT_S
}

/// The plant at instant k with wheels at `wheel_rad`, turning at `yaw_rad_s`, at `pose`.
fn truth(k: usize, wheel_rad: [f64; 2], yaw_rad_s: f64, pose: Pose) -> Measurement {
    Measurement {
        t_s: t_of(k),
        wheel_angle_rad: Vector2::new(wheel_rad[0], wheel_rad[1]),
        wheel_speed_rad_s: Vector2::zeros(),
        yaw_rate_rad_s: yaw_rad_s,
        pose,
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn std_dev(x: &[f64]) -> f64 {
    let m = mean(x);
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

// ------------------------------------------------------------------------------------- gyro

/// The overlapping Allan deviation of rate samples `y` taken every `dt_s`, at cluster sizes
/// `m` (τ = m·dt): σ²(τ) = Σ_k (Θ_{k+2m} − 2Θ_{k+m} + Θ_k)² / (2τ²(N − 2m)), Θ the integrated
/// rate (El-Sheimy, Hou & Niu 2008, eq. (9); IEEE Std 952-1997, annex C).
fn allan_deviation(y: &[f64], dt_s: f64, m: usize) -> f64 {
    let mut theta = Vec::with_capacity(y.len() + 1);
    theta.push(0.0);
    let mut acc = 0.0;
    for v in y {
        acc += v * dt_s;
        theta.push(acc);
    }
    let n = theta.len();
    let tau = m as f64 * dt_s;
    let sum: f64 = (0..n - 2 * m)
        .map(|k| (theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k]).powi(2))
        .sum();
    (sum / (2.0 * tau * tau * (n - 2 * m) as f64)).sqrt()
}

/// Least-squares slope of ln σ against ln τ.
fn log_log_slope(points: &[(f64, f64)]) -> f64 {
    let xs: Vec<f64> = points.iter().map(|p| p.0.ln()).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1.ln()).collect();
    let (mx, my) = (mean(&xs), mean(&ys));
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// Cluster sizes from `lo` to `hi` samples, eight per decade.
fn log_spaced(lo: usize, hi: usize) -> Vec<usize> {
    let mut m: Vec<usize> = (0..)
        .map(|i| (lo as f64 * 10f64.powf(i as f64 / 8.0)).round() as usize)
        .take_while(|&m| m <= hi)
        .collect();
    m.dedup();
    m
}

/// `seconds` of a still gyro's output (ω = 0), at its every sample, and its true bias then.
fn still_gyro(seed: u64, gyro: GyroConfig, seconds: f64) -> (Vec<f64>, Vec<f64>) {
    let mut s = only_gyro(seed, gyro);
    let steps = (seconds / DT_S).round() as usize;
    let (mut out, mut bias) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    for k in 0..steps {
        let b = s.gyro_bias_rad_s();
        if let Some(g) = s.sample(&truth(k, [0.0; 2], 0.0, Pose::default())).gyro {
            out.push(g.yaw_rate_rad_s);
            bias.push(b);
        }
    }
    (out, bias)
}

/// White rate noise alone: the Allan deviation falls as σ_g/√τ (slope −½) and reads σ_g at
/// τ = 1 s (the angle random walk coefficient, IEEE 952 §C.1).
#[test]
fn gyro_white_noise_density_and_the_minus_half_slope_from_its_allan_deviation() {
    let declared_density = 0.005;
    let gyro = GyroConfig {
        rate_hz: 1000.0,
        noise_density_rad_s_sqrt_hz: declared_density,
        bias_rad_s: 0.01,
        bias_walk_rad_s2_sqrt_hz: 0.0,
    };
    // 1000 s: at τ = 1 s the overlapping estimate has ≈ 1500 degrees of freedom, a relative
    // standard deviation of ≈ 1.8 %: the 10 % tolerance is over 5 of them.
    let (y, _) = still_gyro(21, gyro, 1000.0);
    let dt = 1.0 / gyro.rate_hz;
    let at_1s = allan_deviation(&y, dt, 1000);
    let density_error = at_1s / declared_density - 1.0;
    let points: Vec<(f64, f64)> = log_spaced(10, 10_000)
        .into_iter()
        .map(|m| (m as f64 * dt, allan_deviation(&y, dt, m)))
        .collect();
    let slope = log_log_slope(&points);
    // The PSD's view of the same: the per-sample variance is σ_g²·rate (one-sided density σ_g²
    // up to the Nyquist frequency rate/2, times 2 for the two-sided … = σ_g²/Δt).
    let per_sample = std_dev(&y) * dt.sqrt();
    println!(
        "gyro white noise: declared {declared_density} rad/s/√Hz; Allan deviation at 1 s \
         {at_1s:.5} ({:+.2} %), from the sample variance {per_sample:.5}; slope over τ in \
         [0.01, 10] s {slope:.4}",
        100.0 * density_error
    );
    assert!(density_error.abs() < 0.10, "density off by {density_error}");
    assert!((per_sample / declared_density - 1.0).abs() < 0.01);
    assert!((slope + 0.5).abs() < 0.05, "slope {slope}");
}

/// The bias random walk: where it dominates, the Allan deviation rises as σ_b √(τ/3) (slope
/// +½; the rate random walk coefficient K is its value at τ = 3 s, El-Sheimy et al. 2008,
/// §III-D), and the walk's own increments are σ_b √Δt.
#[test]
fn gyro_bias_walk_gives_the_plus_half_slope_and_its_density() {
    let declared_walk = 1e-3;
    let gyro = GyroConfig {
        rate_hz: 1000.0,
        noise_density_rad_s_sqrt_hz: 1e-4,
        bias_rad_s: 0.0,
        bias_walk_rad_s2_sqrt_hz: declared_walk,
    };
    // White and walk cross at τ = √3 σ_g/σ_b ≈ 0.17 s; the fit takes τ in [2, 50] s, where the
    // white part is below 3 % of the walk's, with at least 80 clusters of 4000 s.
    let (y, bias) = still_gyro(5, gyro, 4000.0);
    let dt = 1.0 / gyro.rate_hz;
    let points: Vec<(f64, f64)> = log_spaced(2000, 50_000)
        .into_iter()
        .map(|m| (m as f64 * dt, allan_deviation(&y, dt, m)))
        .collect();
    let slope = log_log_slope(&points);
    // K from every point of the +½ line: σ(τ)·√(3/τ).
    let k_fit = mean(
        &points
            .iter()
            .map(|(tau, s)| s * (3.0 / tau).sqrt())
            .collect::<Vec<_>>(),
    );
    let increments: Vec<f64> = bias.windows(2).map(|w| w[1] - w[0]).collect();
    let walk_from_increments = std_dev(&increments) / dt.sqrt();
    println!(
        "gyro bias walk: declared {declared_walk} rad/s²/√Hz; slope over τ in [2, 50] s \
         {slope:.3}; K from the +½ line {k_fit:.3e} ({:+.1} %); from the bias's increments \
         {walk_from_increments:.4e}",
        100.0 * (k_fit / declared_walk - 1.0)
    );
    assert!((slope - 0.5).abs() < 0.1, "slope {slope}");
    assert!((k_fit / declared_walk - 1.0).abs() < 0.1, "K {k_fit}");
    assert!((walk_from_increments / declared_walk - 1.0).abs() < 0.01);
}

/// The constant bias: the reading is the true rate plus b₀ (plus zero-mean noise), whatever
/// the rate does; the bias the simulator scores an estimate against is b₀.
#[test]
fn gyro_reading_is_the_rate_plus_the_constant_bias() {
    let bias = -0.02;
    let gyro = GyroConfig {
        rate_hz: 1000.0,
        noise_density_rad_s_sqrt_hz: 0.005,
        bias_rad_s: bias,
        bias_walk_rad_s2_sqrt_hz: 0.0,
    };
    let mut s = only_gyro(3, gyro);
    let steps = 400_000;
    let mut diff = Vec::with_capacity(steps);
    for k in 0..steps {
        let omega = 0.8 * (0.5 * t_of(k)).sin();
        let g = s
            .sample(&truth(k, [0.0; 2], omega, Pose::default()))
            .gyro
            .expect("a reading at every instant at 1 kHz");
        diff.push(g.yaw_rate_rad_s - omega);
        assert_eq!(s.gyro_bias_rad_s(), bias);
    }
    let m = mean(&diff);
    let standard_error = std_dev(&diff) / (steps as f64).sqrt();
    println!("gyro bias: declared {bias}; mean(z − ω) {m:.6} ± {standard_error:.1e}");
    assert!((m - bias).abs() < 5.0 * standard_error, "mean {m}");
}

// ------------------------------------------------------------------------------------ rates

/// The instants a sensor delivered at over `steps` control periods (its sample's stamp must
/// be the instant: a sensor stamps when it actually sampled).
fn delivery_instants(
    sensors: &mut Sensors,
    steps: usize,
    which: impl Fn(&SensorFrame) -> Option<f64>,
) -> Vec<usize> {
    let mut at = Vec::new();
    for k in 0..steps {
        let frame = sensors.sample(&truth(k, [0.0; 2], 0.0, Pose::default()));
        if let Some(stamp) = which(&frame) {
            assert_eq!(stamp, frame.t_s, "stamp of the reading at instant {k}");
            at.push(k);
        }
    }
    at
}

/// Each sensor samples at the first control instant at or after k/rate: exactly every
/// 1000/rate instants when the rate divides the control rate, else jittered by less than one
/// control period around k/rate, with the declared rate on average.
#[test]
fn every_sensor_samples_at_its_rate_on_the_control_grid() {
    let steps = 10_000; // 10 s
    for rate_hz in [1000.0, 500.0, 100.0, 300.0, 30.0, 7.0] {
        let gyro = GyroConfig {
            rate_hz,
            noise_density_rad_s_sqrt_hz: 0.0,
            bias_rad_s: 0.0,
            bias_walk_rad_s2_sqrt_hz: 0.0,
        };
        let encoders = EncoderConfig {
            counts_per_rev: 4096,
            rate_hz,
            speed: SpeedEstimate::Window { window_s: 0.01 },
        };
        let pose = PoseConfig {
            rate_hz,
            latency_s: 0.0,
            noise_xy_m: 0.0,
            noise_theta_rad: 0.0,
            dropout_probability: 0.0,
        };
        let kinds: [(&str, Vec<usize>); 3] = [
            (
                "gyro",
                delivery_instants(&mut only_gyro(1, gyro), steps, |f| f.gyro.map(|g| g.t_s)),
            ),
            (
                "encoders",
                delivery_instants(&mut only_encoders(encoders), steps, |f| {
                    f.encoders.map(|e| e.t_s)
                }),
            ),
            (
                "pose",
                delivery_instants(&mut only_pose(1, pose), steps, |f| {
                    f.pose.map(|p| p.measured_at_s)
                }),
            ),
        ];
        let period_s = 1.0 / rate_hz;
        for (name, at) in kinds {
            // Sample j at the first instant at or after j/rate: within [j/rate, j/rate + dt).
            for (j, &k) in at.iter().enumerate() {
                let lag_s = t_of(k) - j as f64 * period_s;
                assert!(
                    (-1e-9..DT_S - 1e-9).contains(&lag_s),
                    "{name} at {rate_hz} Hz: sample {j} at instant {k}, {lag_s} s after j/rate"
                );
            }
            let expected = (t_of(steps - 1) / period_s + 1e-9).floor() as usize + 1;
            assert_eq!(at.len(), expected, "{name} at {rate_hz} Hz");
            let intervals: Vec<usize> = at.windows(2).map(|w| w[1] - w[0]).collect();
            let (lo, hi) = (
                *intervals.iter().min().unwrap(),
                *intervals.iter().max().unwrap(),
            );
            let nominal = period_s / DT_S;
            if (nominal - nominal.round()).abs() < 1e-9 {
                let nominal = nominal.round() as usize;
                assert!(lo == hi && lo == nominal, "{name} at {rate_hz} Hz");
            } else {
                assert_eq!(
                    (lo, hi),
                    (nominal.floor() as usize, nominal.ceil() as usize),
                    "{name} at {rate_hz} Hz: jitter of one period"
                );
            }
        }
    }
}

// -------------------------------------------------------------------------------- encoders

fn encoder(counts_per_rev: u32, speed: SpeedEstimate) -> EncoderConfig {
    EncoderConfig {
        counts_per_rev,
        rate_hz: 1000.0,
        speed,
    }
}

/// The count is floor(φN/2π), in steps of exactly 2π/N, for either sign of φ.
#[test]
fn encoder_count_is_the_floor_in_steps_of_two_pi_over_n() {
    for n in [4096u32, 1000, 2048 * 4] {
        let c = encoder(n, SpeedEstimate::Window { window_s: 0.001 });
        let q = TAU / f64::from(n);
        let mut s = only_encoders(c);
        // A sweep from −3 to +3 revolutions in steps of q/7.3 (no step a multiple of q).
        let start = -3.0 * TAU + q / 3.0;
        let steps = (6.0 * TAU / (q / 7.3)) as usize;
        let mut distinct: Vec<f64> = Vec::new();
        for k in 0..steps {
            let phi = start + k as f64 * q / 7.3;
            let e = s
                .sample(&truth(k, [phi, -phi], 0.0, Pose::default()))
                .encoders
                .unwrap();
            for (reading, angle) in [(e.angle_rad[0], phi), (e.angle_rad[1], -phi)] {
                let count = reading / q;
                assert!(
                    (count - count.round()).abs() < 1e-9,
                    "N = {n}: {reading} is no whole count"
                );
                // floor: the reading is at or below the angle, less than a count below it.
                assert!(
                    reading <= angle + 1e-12 && angle - reading < q * (1.0 + 1e-9),
                    "N = {n}: φ {angle} read as {reading}"
                );
            }
            if distinct.last() != Some(&e.angle_rad[0]) {
                distinct.push(e.angle_rad[0]);
            }
        }
        let gaps: Vec<f64> = distinct.windows(2).map(|w| w[1] - w[0]).collect();
        let (lo, hi) = gaps
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), g| (lo.min(*g), hi.max(*g)));
        println!(
            "encoder N = {n}: {} distinct counts, steps in [{lo:.6e}, {hi:.6e}], 2π/N = {q:.6e}",
            distinct.len()
        );
        // Every count on the way, none skipped, none twice: six revolutions' worth.
        let span = ((distinct[distinct.len() - 1] - distinct[0]) / q).round() as usize;
        assert_eq!(distinct.len(), span + 1);
        assert!(span + 1 >= 6 * n as usize);
        assert!((lo / q - 1.0).abs() < 1e-9 && (hi / q - 1.0).abs() < 1e-9);
    }
}

/// Speeds the drive reports over `seconds` with the right wheel at φ(t) = `phi(t)`.
fn drive_speeds(c: EncoderConfig, seconds: f64, phi: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let mut s = only_encoders(c);
    (0..(seconds / DT_S).round() as usize)
        .filter_map(|k| {
            let t = t_of(k);
            s.sample(&truth(k, [phi(t), 0.0], 0.0, Pose::default()))
                .encoders
                .map(|e| (t, e.speed_rad_s[0]))
        })
        .collect()
}

/// The PLL (ODrive's: kp = 2·bw, ki = bw²: a double pole at −bw) locks onto a constant speed
/// with a ripple below q·bw, and its response to a speed step is the critically damped
/// loop's of that bandwidth, v(t) = ω(1 − (1 + bw·t)e^(−bw·t)).
#[test]
fn pll_locks_onto_the_speed_with_the_declared_bandwidth() {
    // Locking, 4096 counts, bw = 250 rad/s (realistic-sensing's drive), ω = 6 rad/s.
    let (n, bw, omega) = (4096u32, 250.0, 6.0);
    let q = TAU / f64::from(n);
    let v = drive_speeds(
        encoder(
            n,
            SpeedEstimate::Pll {
                bandwidth_rad_s: bw,
            },
        ),
        2.0,
        |t| omega * t,
    );
    let locked: Vec<f64> = v.iter().filter(|(t, _)| *t >= 0.5).map(|p| p.1).collect();
    let (m, ripple) = (mean(&locked), std_dev(&locked));
    println!(
        "PLL lock: ω {omega}, mean {m:.5} rad/s, ripple rms {ripple:.3} (q·bw = {:.3})",
        q * bw
    );
    assert!((m - omega).abs() < 1e-3 * omega, "mean {m}");
    assert!(ripple < q * bw, "ripple {ripple}");

    // The dynamics: fine counts (2^20, no quantization to speak of), bw·dt = 0.05 (close to
    // the continuous loop), a speed step to 10 rad/s at t0 = 0.1 s.
    let (n, bw, omega, t0) = (1u32 << 20, 50.0, 10.0, 0.1);
    let v = drive_speeds(
        encoder(
            n,
            SpeedEstimate::Pll {
                bandwidth_rad_s: bw,
            },
        ),
        0.5,
        |t| omega * (t - t0).max(0.0),
    );
    let worst = v
        .iter()
        .map(|(t, s)| (s - omega * critically_damped_step(bw * (t - t0).max(0.0))).abs())
        .fold(0.0, f64::max);
    // Half the step: 1 − (1 + x)e^(−x) = ½ at x = 1.6783.
    let t_half = v.iter().find(|(_, s)| *s >= 0.5 * omega).unwrap().0 - t0;
    println!(
        "PLL step: half the step {:.1} ms after it (the continuous loop: {:.1} ms), worst \
         deviation from the continuous loop {:.2} % of ω, overshoot {:.2} %",
        1e3 * t_half,
        1e3 * 1.6783 / bw,
        100.0 * worst / omega,
        100.0 * (v.iter().map(|p| p.1).fold(f64::MIN, f64::max) / omega - 1.0)
    );
    assert!((t_half * bw / 1.6783 - 1.0).abs() < 0.05, "{t_half}");
    assert!(worst < 0.03 * omega, "{worst}");
}

/// The speed the loop reports after a unit speed step, bw·t = x after it: its transfer
/// function from the true speed is ki/(s + bw)² (the position's zero kp·s + ki does not reach
/// the speed), so v = 1 − (1 + x)e^(−x), without overshoot.
fn critically_damped_step(x: f64) -> f64 {
    1.0 - (1.0 + x) * (-x).exp()
}

/// The M method: the count difference over the last W = window·rate samples, so a speed
/// step shows as a ramp over exactly W samples, and at a constant speed the reading is within
/// one count per window, q/(W·Δt), of it.
#[test]
fn m_method_speed_is_the_count_difference_over_its_window() {
    for (window_s, rate_hz) in [(0.010, 1000.0), (0.010, 500.0), (0.004, 1000.0)] {
        let n = 4096u32;
        let q = TAU / f64::from(n);
        let c = EncoderConfig {
            counts_per_rev: n,
            rate_hz,
            speed: SpeedEstimate::Window { window_s },
        };
        let (omega, t0) = (6.0, 0.2);
        let v = drive_speeds(c, 1.0, |t| omega * (t - t0).max(0.0));
        let w = (window_s * rate_hz).round() as usize;
        let resolution = q / window_s;
        let step_at = v.iter().position(|(t, _)| *t > t0 + 1e-9).unwrap();
        for (j, (t, s)) in v.iter().enumerate().skip(step_at) {
            // Expected: the mean speed over the last window, ω·min(t − t0, window)/window.
            let expected = omega * (t - t0).min(window_s) / window_s;
            assert!(
                (s - expected).abs() <= resolution * (1.0 + 1e-9),
                "window {window_s} s at {rate_hz} Hz, sample {j} (t = {t}): {s} vs {expected}"
            );
        }
        let settled: Vec<f64> = v[step_at + w..].iter().map(|p| p.1).collect();
        println!(
            "M method, window {window_s} s at {rate_hz} Hz ({w} samples): settled mean {:.4} \
             rad/s (ω {omega}), worst {:.4}, resolution q/window {resolution:.4}",
            mean(&settled),
            settled
                .iter()
                .map(|s| (s - omega).abs())
                .fold(0.0, f64::max)
        );
        assert!((mean(&settled) - omega).abs() < 0.1 * resolution);
    }
}

// -------------------------------------------------------------------------- localization

/// A robot driving a circle of 2 m at 0.5 rad/s (θ crosses ±π every lap).
fn circling(t_s: f64) -> Pose {
    Pose {
        x_m: 2.0 * (0.5 * t_s).cos(),
        y_m: 2.0 * (0.5 * t_s).sin(),
        theta_rad: 0.5 * t_s + PI / 2.0,
    }
}

/// Latency (arrival − stamp is the latency rounded up to the control grid), the dropout
/// fraction, and the noise: zero-mean, σ as declared on x, y and θ, θ wrapped to (−π, π].
#[test]
fn poses_arrive_late_by_the_latency_with_the_declared_dropouts_and_noise() {
    for (latency_s, dropout) in [(0.010, 0.2), (0.0125, 0.05), (0.035, 0.5)] {
        let config = PoseConfig {
            rate_hz: 100.0,
            latency_s,
            noise_xy_m: 0.002,
            noise_theta_rad: 0.003,
            dropout_probability: dropout,
        };
        let mut s = only_pose(9, config);
        let seconds = 200.0;
        let steps = (seconds / DT_S).round() as usize;
        let (mut ex, mut ey, mut eth, mut late) = (vec![], vec![], vec![], vec![]);
        for k in 0..steps {
            let t = t_of(k);
            if let Some(p) = s.sample(&truth(k, [0.0; 2], 0.0, circling(t))).pose {
                late.push(t - p.measured_at_s);
                let at = circling(p.measured_at_s);
                ex.push(p.pose.x_m - at.x_m);
                ey.push(p.pose.y_m - at.y_m);
                assert!(p.pose.theta_rad > -PI && p.pose.theta_rad <= PI);
                eth.push(wmr::sensors::wrap_angle(p.pose.theta_rad - at.theta_rad));
            }
        }
        let measured = (seconds * config.rate_hz) as usize;
        let lost = 1.0 - late.len() as f64 / measured as f64;
        let lost_sd = (dropout * (1.0 - dropout) / measured as f64).sqrt();
        let grid_latency = (latency_s / DT_S - 1e-9).ceil() * DT_S;
        let (lo, hi) = late
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), l| (lo.min(*l), hi.max(*l)));
        let n = late.len() as f64;
        println!(
            "pose, latency {latency_s} s, dropouts {dropout}: arrival − stamp in [{lo:.4}, \
             {hi:.4}] s; lost {lost:.4} (± {lost_sd:.4}); σ x {:.5} y {:.5} θ {:.5} \
             (declared 0.002, 0.002, 0.003); means {:.1e} {:.1e} {:.1e}",
            std_dev(&ex),
            std_dev(&ey),
            std_dev(&eth),
            mean(&ex),
            mean(&ey),
            mean(&eth)
        );
        assert!((lo - grid_latency).abs() < 1e-9 && (hi - grid_latency).abs() < 1e-9);
        assert!((lost - dropout).abs() < 4.0 * lost_sd, "lost {lost}");
        // σ of a sample standard deviation: σ/√(2n); 4 of them.
        for (e, sigma) in [(&ex, 0.002), (&ey, 0.002), (&eth, 0.003)] {
            assert!((std_dev(e) / sigma - 1.0).abs() < 4.0 / (2.0 * n).sqrt());
            assert!(mean(e).abs() < 4.0 * sigma / n.sqrt());
        }
        // x and y draw independent noise.
        let cov = ex.iter().zip(&ey).map(|(a, b)| a * b).sum::<f64>() / n;
        assert!((cov / (0.002 * 0.002)).abs() < 4.0 / n.sqrt());
    }
}

/// At a rate that does not divide the control rate the count is read at the jittered control
/// instant (3 or 4 ms apart at 300 Hz); the M method divides by the time that really passed
/// between its two readings, so every one-sample speed is the speed, within the count's
/// quantization over that time (dividing by the nominal 1/300 s instead was off by −10 % and
/// +20 %).
#[test]
fn m_method_at_a_jittered_rate_divides_by_the_time_that_passed() {
    let (rate_hz, omega) = (300.0, 6.0);
    let c = EncoderConfig {
        counts_per_rev: 1 << 20,
        rate_hz,
        speed: SpeedEstimate::Window {
            window_s: 1.0 / rate_hz,
        },
    };
    let v: Vec<f64> = drive_speeds(c, 2.0, |t| omega * t)
        .into_iter()
        .skip(1)
        .map(|p| p.1)
        .collect();
    // One count over the shortest interval (3 ms).
    let q_speed = TAU / f64::from(1u32 << 20) / 3e-3;
    let worst = v.iter().map(|s| (s - omega).abs()).fold(0.0, f64::max);
    println!(
        "M method, one sample at {rate_hz} Hz on a 1 kHz grid: worst |speed − ω| {worst:.2e} \
         rad/s (one count over 3 ms: {q_speed:.2e})"
    );
    assert!(worst <= 1.01 * q_speed, "{worst}");
}
