//! Gains, network sizes and options of every law, as the scenario file spells them.
//!
//! A comparison between laws uses the same values for the gains they share, as the
//! dissertation does: `common` is shared by all, `backstepping` by ch. 3 and ch. 4.

use serde::{Deserialize, Serialize};

use super::LawError;
use crate::nets::{GwnConfig, MlpConfig, RbfConfig};
use crate::rule::{Fields, Rule};

/// Shared by every law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommonGains {
    /// C: desired distance of the target ahead of M, ζ_d = [C, 0]ᵀ (2.9) \[m\]; must be > 0.
    pub desired_distance_m: f64,
    /// Guard of h⁻¹: |ζ1| is never taken below this \[m\] (Remark 2.2).
    pub zeta1_min_m: f64,
    /// Λ: diagonal error gain of (2.10) and (3.9) [1/s].
    pub lambda_per_s: [f64; 2],
}

/// Fierro–Lewis baseline \[8\] (spec §3.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineGains {
    /// K4: velocity-error gain [N·m·s/rad].
    pub k_nm_s_per_rad: [f64; 2],
    /// K_Z: robust gain of γ = −K_Z(‖Ẑ‖_F + Z_M) e_c [N·m·s/rad].
    pub robust_kz: f64,
    /// Z_M: bound on the ideal weights' norm [-].
    pub weight_bound: f64,
    /// The three-layer network.
    pub net: MlpConfig,
}

/// Chapter 2: adaptive computed torque with a three-layer network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2Gains {
    /// K of (2.19): diagonal gain on the filtered error φ [1/s].
    pub k_per_s: [f64; 2],
    /// The three-layer network.
    pub net: MlpConfig,
}

/// Shared by the backstepping laws of chapters 3 and 4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BacksteppingGains {
    /// Λ_I: integral gain of (3.9) [1/s²].
    pub lambda_i_per_s2: [f64; 2],
    /// K of (3.14) [N·m·s/rad] and of (4.12) [N·m/(rad/s)^ρ].
    pub k: [f64; 2],
    /// δ_e: boundary layer of the kinematic unit vector e/(‖e‖ + δ_e) in (3.10), (4.7) \[m\];
    /// at least Γ·dt (`laws::sampled_layer`).
    pub kinematic_layer_m: f64,
    /// Add −hᵀe to τ, the cross term strict backstepping needs (not shown in the summary).
    pub cross_term: bool,
}

/// Chapter 3: robust adaptive backstepping with a Gaussian wavelet network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch3Gains {
    /// Γ ≥ ‖χ‖: kinematic robust gain of (3.10) [m/s].
    pub gamma_m_s: f64,
    /// ϒ: dynamic robust gain of (3.25) [N·m].
    pub upsilon_nm: f64,
    /// δ_s of the anti-chattering variant `ch3-bl`: ϒ s/(‖s‖ + δ_s) [rad/s], at least
    /// ϒ·dt/λ_min(M̂) (`laws::sampled_layer`). Plain `ch3` uses 0.
    pub anti_chattering_layer_rad_s: f64,
    /// The Gaussian wavelet network.
    pub net: GwnConfig,
}

/// Chapter 4: backstepping with finite-time convergence at the dynamic level, RBF network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4Gains {
    /// ρ of sig^ρ (4.12), 0 < ρ < 1.
    pub rho: f64,
    /// H of Γ̂̇ = H‖e‖ (4.8) [1/s]; no adaptation while ‖e‖ is inside the kinematic layer.
    pub gamma_rate: f64,
    /// Γ̂(0) [m/s].
    pub gamma_init_m_s: f64,
    /// Ψ of ϒ̂̇ = Ψ‖s‖ (4.17) [N·m/rad]; no adaptation while ‖s‖ is inside `layer_rad_s`.
    pub upsilon_rate: f64,
    /// ϒ̂(0) [N·m].
    pub upsilon_init_nm: f64,
    /// W_M ≥ ‖W‖ of (4.16) [-].
    pub weight_bound: f64,
    /// δ_s: boundary layer of the robust unit vector in (4.16) [rad/s], at least
    /// (ϒ̂ + βW_M)·dt/λ_min(M̂) (`laws::sampled_layer`).
    pub layer_rad_s: f64,
    /// The RBF network; its e-modification gain `e_mod` is the β of (4.16) as well.
    pub net: RbfConfig,
}

/// Everything the laws need besides the nominal robot and the control period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawsConfig {
    /// The gains every law shares (`[laws.common]`).
    pub common: CommonGains,
    /// The baseline's (`[laws.baseline]`).
    pub baseline: BaselineGains,
    /// Chapter 2's (`[laws.ch2]`).
    pub ch2: Ch2Gains,
    /// The kinematic level of the backstepping laws ch3, ch3-bl and ch4 (`[laws.backstepping]`).
    pub backstepping: BacksteppingGains,
    /// Chapter 3's (`[laws.ch3]`).
    pub ch3: Ch3Gains,
    /// Chapter 4's (`[laws.ch4]`).
    pub ch4: Ch4Gains,
}

impl LawsConfig {
    /// Rejects non-finite or out-of-range gains, naming the field (`laws.ch4.rho`, …).
    pub fn validate(&self) -> Result<(), LawError> {
        let c = Fields {
            prefix: "laws.common",
        };
        c.check(
            "desired_distance_m",
            self.common.desired_distance_m,
            Rule::Positive,
        )?;
        c.check("zeta1_min_m", self.common.zeta1_min_m, Rule::Positive)?;
        c.check2("lambda_per_s", self.common.lambda_per_s, Rule::Positive)?;
        let c = Fields {
            prefix: "laws.baseline",
        };
        let b = &self.baseline;
        c.check2("k_nm_s_per_rad", b.k_nm_s_per_rad, Rule::Positive)?;
        c.check("robust_kz", b.robust_kz, Rule::NonNegative)?;
        c.check("weight_bound", b.weight_bound, Rule::NonNegative)?;
        let c = Fields { prefix: "laws.ch2" };
        c.check2("k_per_s", self.ch2.k_per_s, Rule::Positive)?;
        let c = Fields {
            prefix: "laws.backstepping",
        };
        let bs = &self.backstepping;
        c.check2("lambda_i_per_s2", bs.lambda_i_per_s2, Rule::NonNegative)?;
        c.check2("k", bs.k, Rule::Positive)?;
        c.check("kinematic_layer_m", bs.kinematic_layer_m, Rule::NonNegative)?;
        let c = Fields { prefix: "laws.ch3" };
        c.check("gamma_m_s", self.ch3.gamma_m_s, Rule::NonNegative)?;
        c.check("upsilon_nm", self.ch3.upsilon_nm, Rule::NonNegative)?;
        c.check(
            "anti_chattering_layer_rad_s",
            self.ch3.anti_chattering_layer_rad_s,
            Rule::NonNegative,
        )?;
        let c = Fields { prefix: "laws.ch4" };
        let g = &self.ch4;
        c.check("rho", g.rho, Rule::OpenUnit)?;
        c.check("gamma_rate", g.gamma_rate, Rule::NonNegative)?;
        c.check("gamma_init_m_s", g.gamma_init_m_s, Rule::NonNegative)?;
        c.check("upsilon_rate", g.upsilon_rate, Rule::NonNegative)?;
        c.check("upsilon_init_nm", g.upsilon_init_nm, Rule::NonNegative)?;
        c.check("weight_bound", g.weight_bound, Rule::NonNegative)?;
        c.check("layer_rad_s", g.layer_rad_s, Rule::NonNegative)?;
        Ok(())
    }
}

impl LawsConfig {
    /// The same gains with every network's learning switched off (its weights stay at their
    /// initial values, so its output stays 0): the ablation `wmr compare` runs beside each law.
    /// The adaptive robust gains of ch. 4 still adapt; they are not a network.
    pub fn without_learning(&self) -> LawsConfig {
        let mut c = *self;
        for net in [&mut c.baseline.net, &mut c.ch2.net] {
            net.gain_w = 0.0;
            net.gain_v = 0.0;
        }
        c.ch3.net.gain_w = 0.0;
        c.ch3.net.gain_dilation = 0.0;
        c.ch3.net.gain_translation = 0.0;
        c.ch4.net.gain_w = 0.0;
        c
    }
}
