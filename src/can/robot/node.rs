//! The robot node's loop: on absolute deadlines every control period it integrates the plant
//! over the period just past with the last valid torque command (zero-order hold, as the native
//! simulator), then sends what the sensors read: pose, IMU (at its DBC cycle), both encoders.
//! Like a real drive it applies zero torque when no valid command came within the torque
//! frame's timeout (`WmrTimeoutUs`).

use std::path::PathBuf;

use nalgebra::Vector2;

use super::faults::{FaultKind, FaultPlan};
use crate::can::gateway::FeedbackMap;
use crate::can::log::{Direction, LogWriter};
use crate::can::protocol::{CounterState, MAX_SIGNALS, Plan};
use crate::can::socket::{Bus, Rx, now_us};
use crate::config::Scenario;
use crate::model::Reading;

#[derive(Debug, Clone, Default)]
pub struct RobotOptions {
    pub iface: String,
    pub faults: Vec<String>,
    /// Stop after this long of simulated time [s] (default: the scenario's duration).
    pub duration_s: Option<f64>,
    pub log: Option<PathBuf>,
    /// Write the true trajectory (t, x, y, θ, applied τ) as CSV here.
    pub trace: Option<PathBuf>,
    /// Wall-clock slow-down of the bus (1 = real time).
    pub time_scale: u32,
    /// Step the plant as soon as the command answering the last sensor frames arrives (or
    /// its timeout passes) instead of on the wall clock: a closed loop whose result does not
    /// depend on how fast the machine is (tests in an emulator).
    pub lockstep: bool,
}

pub fn run_robot(scenario: &Scenario, plan: &Plan, opts: &RobotOptions) -> Result<String, String> {
    let map = FeedbackMap::new(plan).map_err(|e| e.to_string())?;
    let control_period_us = plan.control_period_us();
    let dt_s = plan.control_period_s();
    let scale = u64::from(opts.time_scale.max(1));
    let period_us = control_period_us * scale;
    let faults = opts
        .faults
        .iter()
        .map(|f| FaultPlan::parse(f, control_period_us))
        .collect::<Result<Vec<_>, _>>()?;
    let bus = Bus::open(&opts.iface).map_err(|e| format!("cannot open `{}`: {e}", opts.iface))?;
    let mut log = match &opts.log {
        Some(p) => Some(LogWriter::create(p, &opts.iface).map_err(|e| e.to_string())?),
        None => None,
    };
    let mut plant = scenario.plant();
    let substeps = scenario.plant_substeps;
    let h_s = scenario.plant_step_s();
    let duration = opts.duration_s.unwrap_or(scenario.duration_s);
    let steps = (duration / dt_s).round() as u64;
    let torque_msg = &plan.messages[map.torque.message];
    let cmd_timeout = u64::from(torque_msg.timeout_us.max(control_period_us as u32)) * scale;
    let sensors = map.sensor_messages();
    let imu_every = u64::from(
        plan.messages[map.reading(Reading::YawRate).message]
            .cycle_us
            .max(control_period_us as u32),
    ) / control_period_us;
    let mut counters = [0u8; 4];
    let mut cmd = Vector2::zeros();
    let mut last_cmd_us = 0u64;
    let mut cmd_counter = CounterState::default();
    let mut values = [0.0; MAX_SIGNALS];
    let (mut accepted, mut rejected, mut watchdog) = (0u64, 0u64, 0u64);
    let mut trace = String::new();
    let t0 = now_us() + 20_000;
    if !opts.lockstep {
        crate::can::socket::sleep_until_us(t0);
    }
    for k in 0..=steps {
        if k > 0 {
            let applied = if now_us().saturating_sub(last_cmd_us) > cmd_timeout {
                watchdog += 1;
                Vector2::zeros()
            } else {
                cmd
            };
            for _ in 0..substeps {
                plant.step(h_s, &applied);
            }
            if opts.trace.is_some() {
                let s = plant.state();
                trace.push_str(&format!(
                    "{:.3},{},{},{},{},{}\n",
                    plant.t_s(),
                    s.pose.x_m,
                    s.pose.y_m,
                    s.pose.theta_rad,
                    applied[0],
                    applied[1]
                ));
            }
        }
        if k == steps {
            break;
        }
        let m = plant.measure();
        let vals = map.sensor_values(plan, &m);
        let on = |kind: FaultKind| faults.iter().any(|f| f.kind == kind && f.active(k));
        let silent = on(FaultKind::Silence);
        if opts.lockstep {
            // Whatever torque frames are queued answer earlier cycles: read them past (the
            // counter still sees them), so the next one is the answer to this cycle.
            while let Ok(Rx::Frame(_, f)) = bus.recv_until(0) {
                if f.id == torque_msg.id
                    && let Ok(c) = torque_msg.decode_checked(f.bytes(), &mut values)
                {
                    cmd_counter.check(c);
                }
            }
        }
        // Pose, IMU, left, right: the right encoder closes the cycle.
        for idx in [2usize, 3, 1, 0] {
            if silent || (idx == 3 && !k.is_multiple_of(imu_every)) {
                continue;
            }
            let is_enc = idx < 2;
            if is_enc && on(FaultKind::DropEnc) {
                counters[idx] = (counters[idx] + 1) & 0x0F;
                continue;
            }
            let msg = &plan.messages[sensors[idx]];
            let stale = on(FaultKind::StaleCounter);
            let mut v = vals[idx];
            if is_enc && on(FaultKind::OutOfRange) {
                let speed = [Reading::WheelSpeedR, Reading::WheelSpeedL][idx];
                v[map.reading(speed).signal] = 51.0; // beyond the DBC's ±50 rad/s, still encodable
            }
            let counter = if stale && counters[idx] > 0 {
                counters[idx].wrapping_sub(1) & 0x0F
            } else {
                counters[idx]
            };
            msg.saturate(&mut v);
            let mut f = msg
                .encode(&v, counter)
                .map_err(|e| format!("{}: {e} at t = {} s", msg.name, m.t_s))?;
            if !stale {
                counters[idx] = (counters[idx] + 1) & 0x0F;
            }
            if is_enc && on(FaultKind::BadCrc) {
                f.data[0] ^= 0x5A;
            }
            if is_enc && on(FaultKind::BadLength) {
                f.len -= 1;
            }
            if bus.send(&f).is_ok()
                && let Some(l) = &mut log
            {
                let _ = l.frame(now_us(), &f, Direction::Tx);
            }
        }
        // Collect commands until the next deadline.
        let deadline = if opts.lockstep {
            now_us() + 1_000_000
        } else {
            t0 + (k + 1) * period_us
        };
        let accepted_before = accepted;
        loop {
            if opts.lockstep && accepted > accepted_before {
                last_cmd_us = now_us();
                break;
            }
            match bus.recv_until(deadline) {
                Ok(Rx::Frame(t, f)) => {
                    if let Some(l) = &mut log {
                        let _ = l.frame(t, &f, Direction::Rx);
                    }
                    if f.id != torque_msg.id {
                        continue;
                    }
                    let ok = torque_msg
                        .decode_checked(f.bytes(), &mut values)
                        .ok()
                        .map(|c| cmd_counter.check(c))
                        .is_some_and(|c| c.accepted());
                    let run = values[map.torque.mode] == 1.0;
                    if ok {
                        accepted += 1;
                        last_cmd_us = t;
                        cmd = if run {
                            Vector2::new(values[map.torque.right], values[map.torque.left])
                        } else {
                            Vector2::zeros()
                        };
                    } else {
                        rejected += 1;
                    }
                }
                Ok(Rx::Error(..)) => {}
                Ok(Rx::Deadline) => break,
                Err(_) => {
                    // Link down: keep time; the drives apply zero torque by their watchdog.
                    crate::can::socket::sleep_until_us(deadline);
                    break;
                }
            }
        }
    }
    if let Some(l) = &mut log {
        let _ = l.flush();
    }
    if let Some(p) = &opts.trace {
        std::fs::write(
            p,
            format!("t_s,x_m,y_m,theta_rad,tau_r_nm,tau_l_nm\n{trace}"),
        )
        .map_err(|e| e.to_string())?;
    }
    let s = plant.state();
    Ok(format!(
        "robot: {steps} cycles, commands accepted {accepted}, rejected {rejected}, \
         watchdog zero-torque cycles {watchdog}, final pose ({:.4}, {:.4}, {:.4})",
        s.pose.x_m, s.pose.y_m, s.pose.theta_rad
    ))
}
