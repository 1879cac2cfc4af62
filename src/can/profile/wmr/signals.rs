//! The `wmr` drives' signals in `wmr.dbc`: each drive's encoder frame, the torque command of
//! both, looked up by name once. The gateway's master and the robot node's emulated drives both
//! use them.

use crate::can::protocol::{MAX_SIGNALS, Plan, PlanError, Values, lookup, single_turn};
use crate::model::Measurement;

/// A wheel encoder message of the `wmr` drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderSignals {
    /// The message's index in the plan.
    pub msg: usize,
    /// The speed signal's index.
    pub speed: usize,
    /// The angle signal's index.
    pub angle: usize,
}

/// The `wmr` drives' torque command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TorqueSignals {
    /// The message's index in the plan.
    pub msg: usize,
    /// The mode signal's index.
    pub mode: usize,
    /// The right torque's index.
    pub right: usize,
    /// The left torque's index.
    pub left: usize,
}

/// The `wmr` drives' messages, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WmrDriveSignals {
    /// Right, left.
    pub enc: [EncoderSignals; 2],
    /// The torque command.
    pub torque: TorqueSignals,
}

impl WmrDriveSignals {
    /// The messages' and signals' indices in `plan`.
    pub fn new(plan: &Plan) -> Result<WmrDriveSignals, PlanError> {
        let enc = |name: &str, p: &str| -> Result<EncoderSignals, PlanError> {
            let (msg, [speed, angle]) =
                lookup(plan, name, [&format!("{p}_Speed"), &format!("{p}_Angle")])?;
            Ok(EncoderSignals { msg, speed, angle })
        };
        let (msg, [mode, right, left]) = lookup(
            plan,
            "WMR_TorqueCmd",
            ["Torque_Mode", "Torque_R", "Torque_L"],
        )?;
        let torque = TorqueSignals {
            msg,
            mode,
            right,
            left,
        };
        Ok(WmrDriveSignals {
            enc: [enc("WMR_EncR", "EncR")?, enc("WMR_EncL", "EncL")?],
            torque,
        })
    }

    /// The right and left encoder messages' values for a measurement (the drives' side).
    pub fn encoder_values(&self, plan: &Plan, m: &Measurement) -> [Values; 2] {
        let mut v = [[0.0; MAX_SIGNALS]; 2];
        for (w, (vals, e)) in v.iter_mut().zip(self.enc).enumerate() {
            vals[e.speed] = m.wheel_speed_rad_s[w];
            vals[e.angle] = single_turn(&plan.messages[e.msg], e.angle, m.wheel_angle_rad[w]);
        }
        v
    }

    /// The torque command's values: run with these torques [N·m], or mode 0 (zero torque).
    pub fn torque_values(&self, torque_nm: Option<[f64; 2]>) -> Values {
        let t = self.torque;
        let mut v = [0.0; MAX_SIGNALS];
        if let Some([r, l]) = torque_nm {
            v[t.mode] = 1.0;
            v[t.right] = r;
            v[t.left] = l;
        }
        v
    }
}
