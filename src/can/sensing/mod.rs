//! What a scenario's sensor models ask of the bus, checked before a gateway or a robot node runs
//! them: the sensors sample on the bus's control instants, each sensor frame comes often enough
//! for its timeout, a pose's age fits its signal, and the drives report their positions finely
//! enough for the gateway to read the encoder counts back. A model the bus cannot carry is
//! refused with the field at fault.

mod error;

use crate::can::drives::ProfileKind;
use crate::can::profile::Wheels;
use crate::can::protocol::{Plan, PlanError};
use crate::sensors::{EncoderConfig, SensorsConfig};

pub(crate) use error::SensingError;

fn invalid(field: &'static str, reason: String) -> SensingError {
    SensingError::Invalid { field, reason }
}

/// A message's receive timeout \[µs\] (0 when it has none).
fn timeout_us(plan: &Plan, name: &str) -> Result<u64, PlanError> {
    Ok(u64::from(plan.messages[plan.message(name)?].timeout_us))
}

/// The checks both sides of the bus make: the scenario's control period is the DBC's, the
/// encoders are read every drive cycle, the gyro and the localization send within their
/// frames' timeouts, and a pose's age (in bus time: `scale` times the model's) fits
/// `PoseAge_Age`.
pub(crate) fn check_timing(
    sensors: &SensorsConfig,
    control_period_s: f64,
    plan: &Plan,
    scale: u32,
) -> Result<(), SensingError> {
    let period_s = plan.control_period_s();
    if (control_period_s - period_s).abs() > 1e-12 {
        return Err(invalid(
            "control_period_s",
            format!(
                "({control_period_s} s) must be the DBC's control period ({period_s} s): the \
                 sensors sample on the bus's control instants"
            ),
        ));
    }
    if let Some(e) = &sensors.encoders
        && (e.rate_hz * period_s - 1.0).abs() > 1e-9
    {
        return Err(invalid(
            "sensors.encoders.rate_hz",
            format!(
                "({} Hz) must be the control rate ({} Hz): the drives report one reading per cycle",
                e.rate_hz, plan.control_rate_hz
            ),
        ));
    }
    let slower_than =
        |rate_hz: f64, timeout_us: u64| 1e6 / rate_hz + 1e6 * period_s > timeout_us as f64;
    if let Some(g) = &sensors.gyro {
        let t = timeout_us(plan, "WMR_Imu")?;
        if slower_than(g.rate_hz, t) {
            return Err(invalid(
                "sensors.gyro.rate_hz",
                format!(
                    "({} Hz) is too slow for WMR_Imu's timeout ({t} µs): the gateway would stop \
                     between two readings",
                    g.rate_hz
                ),
            ));
        }
    }
    if let Some(p) = &sensors.pose {
        let t = timeout_us(plan, "WMR_Pose")?.min(timeout_us(plan, "WMR_PoseAge")?);
        if slower_than(p.rate_hz, t) {
            return Err(invalid(
                "sensors.pose.rate_hz",
                format!(
                    "({} Hz) is too slow for WMR_Pose's timeout ({t} µs): the gateway would stop \
                     between two poses",
                    p.rate_hz
                ),
            ));
        }
        let m = &plan.messages[plan.message("WMR_PoseAge")?];
        let max_us = m.signals[m.signal("PoseAge_Age")?].max;
        let age_us = (p.latency_s + period_s) * 1e6 * f64::from(scale.max(1));
        if age_us > max_us {
            return Err(invalid(
                "sensors.pose.latency_s",
                format!(
                    "({} s) does not fit PoseAge_Age (at most {max_us} µs of bus time, the bus \
                     slowed {scale}×)",
                    p.latency_s
                ),
            ));
        }
    }
    Ok(())
}

/// The gateway reads the encoder count back from the position the drives report: it needs a
/// position finer than one count at the wheel (the `wmr` angle signal; the CiA 402 and ODrive
/// drives' increments per motor turn through the gear, when the config gives them; ODrive's
/// float32 turns lose precision only after thousands of motor turns).
pub(crate) fn check_counts(
    encoders: &EncoderConfig,
    profile: ProfileKind,
    plan: &Plan,
    wheels: &Wheels,
) -> Result<(), SensingError> {
    let count_rad = encoders.count_rad();
    let coarse = |what: String, lsb_rad: f64| {
        if lsb_rad < count_rad {
            return Ok(());
        }
        Err(invalid(
            "sensors.encoders.counts_per_rev",
            format!(
                "({}) is finer than {what} ({lsb_rad:.3e} rad at the wheel): the gateway cannot \
                 read the count back",
                encoders.counts_per_rev
            ),
        ))
    };
    for lsb in profile.position_lsb(plan, wheels)?.into_iter().flatten() {
        coarse(lsb.source, lsb.lsb_rad)?;
    }
    Ok(())
}
