//! `WmrController`: what the robot measures in, wheel torques and diagnostics out.

use super::{
    Access, Causality, Depends, EnumType, ScenarioConfig, Var, Variability, real_param,
    substeps_param,
};
use crate::config::{Actuator, Scenario};
use crate::laws::{ControlInput, LawKind};
use crate::model::RobotParams;

/// The controller's parameters: a scenario (file or built-in) that individual parameters
/// override, the law, and where the target's motion comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// "" for the built-in circle, else an absolute path.
    pub scenario_path: String,
    /// The scenario the parameters start from.
    pub scenario: Scenario,
    /// The robot the law believes in (the scenario's robot scaled by its uncertainty).
    pub nominal: RobotParams,
    /// -1: the scenario's `default_law`; 0..4: baseline, ch2, ch3, ch3-bl, ch4.
    pub law: i32,
    /// Take the target's position, velocity and acceleration from the inputs; else from the
    /// scenario's trajectory at the controller's time.
    pub target_from_inputs: bool,
    /// What the law is fed from: [`INPUTS_STATE`] or [`INPUTS_RAW`].
    pub inputs: i32,
}

/// `inputs` = state: the state inputs (the Measurement layout) feed the law directly.
pub const INPUTS_STATE: i32 = 0;
/// `inputs` = raw_sensors: the raw sensor inputs feed the scenario's estimator.
pub const INPUTS_RAW: i32 = 1;

impl ScenarioConfig for ControllerConfig {
    fn from_scenario(scenario_path: String, scenario: Scenario) -> Self {
        ControllerConfig {
            scenario_path,
            nominal: scenario.nominal_robot(),
            scenario,
            law: -1,
            target_from_inputs: false,
            inputs: INPUTS_STATE,
        }
    }

    fn scenario_path(&self) -> &str {
        &self.scenario_path
    }

    fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

impl ControllerConfig {
    /// The law the `law` parameter names.
    pub fn law_kind(&self) -> LawKind {
        usize::try_from(self.law)
            .ok()
            .and_then(|i| LawKind::ALL.get(i).copied())
            .unwrap_or(self.scenario.default_law)
    }

    /// The raw sensor inputs feed the law, through the scenario's estimator.
    pub fn raw_inputs(&self) -> bool {
        self.inputs == INPUTS_RAW
    }
}

/// Inputs, in the order of [`Access::Input`] indices: the core's flat layout of a
/// [`ControlInput`] (the measurement's readings, then the target's components).
pub mod input {
    use crate::laws::ControlInput;
    use crate::model::{Reading, TargetComponent};

    /// The index of φ_R \[rad\].
    pub const WHEEL_ANGLE_R: usize = Reading::WheelAngleR.index();
    /// The index of φ_L \[rad\].
    pub const WHEEL_ANGLE_L: usize = Reading::WheelAngleL.index();
    /// The index of φ̇_R [rad/s].
    pub const WHEEL_SPEED_R: usize = Reading::WheelSpeedR.index();
    /// The index of φ̇_L [rad/s].
    pub const WHEEL_SPEED_L: usize = Reading::WheelSpeedL.index();
    /// The index of θ̇ [rad/s].
    pub const YAW_RATE: usize = Reading::YawRate.index();
    /// The index of x of M \[m\].
    pub const X: usize = Reading::X.index();
    /// The index of y of M \[m\].
    pub const Y: usize = Reading::Y.index();
    /// The index of θ \[rad\].
    pub const THETA: usize = Reading::Theta.index();
    /// The index of x_D \[m\].
    pub const TARGET_X: usize = ControlInput::target_index(TargetComponent::X);
    /// The index of y_D \[m\].
    pub const TARGET_Y: usize = ControlInput::target_index(TargetComponent::Y);
    /// The index of ẋ_D [m/s].
    pub const TARGET_VX: usize = ControlInput::target_index(TargetComponent::Vx);
    /// The index of ẏ_D [m/s].
    pub const TARGET_VY: usize = ControlInput::target_index(TargetComponent::Vy);
    /// The index of ẍ_D [m/s²].
    pub const TARGET_AX: usize = ControlInput::target_index(TargetComponent::Ax);
    /// The index of ÿ_D [m/s²].
    pub const TARGET_AY: usize = ControlInput::target_index(TargetComponent::Ay);
    /// Where the raw sensor readings start ([`raw`](super::super::raw) layout).
    pub const RAW: usize = ControlInput::COUNT;
    /// How many there are.
    pub const COUNT: usize = RAW + super::super::raw::COUNT;
}

/// Outputs, in the order of [`Access::Output`] indices.
pub mod output {
    /// The index of τ_R [N·m].
    pub const TAU_R: usize = 0;
    /// The index of τ_L [N·m].
    pub const TAU_L: usize = 1;
    /// The index of e1, the tracking error along the robot's axis \[m\].
    pub const E1: usize = 2;
    /// The index of e2, across it \[m\].
    pub const E2: usize = 3;
    /// The index of s1 = v1 − v_c1 [rad/s].
    pub const S1: usize = 4;
    /// The index of s2 [rad/s].
    pub const S2: usize = 5;
    /// The index of whether the estimator has its first pose.
    pub const READY: usize = 6;
    /// The index of the estimated x \[m\].
    pub const EST_X: usize = 7;
    /// The index of the estimated y \[m\].
    pub const EST_Y: usize = 8;
    /// The index of the estimated θ \[rad\].
    pub const EST_THETA: usize = 9;
    /// The index of the estimated φ̇_R [rad/s].
    pub const EST_WHEEL_SPEED_R: usize = 10;
    /// The index of the estimated φ̇_L [rad/s].
    pub const EST_WHEEL_SPEED_L: usize = 11;
    /// The index of the estimated γ̇_R [m/s].
    pub const EST_SLIP_R: usize = 12;
    /// The index of the estimated γ̇_L [m/s].
    pub const EST_SLIP_L: usize = 13;
    /// The index of the estimated η̇ [m/s].
    pub const EST_SLIP_LATERAL: usize = 14;
    /// The index of the estimated gyro bias [rad/s].
    pub const EST_GYRO_BIAS: usize = 15;
    /// How many there are.
    pub const COUNT: usize = 16;
}

/// The inputs' start values: the plant's exact readings at t = 0 and the target at t = 0;
/// the raw readings: the exact ones, stamped as not read yet (a robot FMU shows its own
/// first samples; the start values need no sensor model, so they exist for any parameters).
pub fn controller_inputs(config: &ControllerConfig) -> Vec<f64> {
    let sc = &config.scenario;
    let measurement = sc.plant().measure();
    let input = ControlInput {
        target: sc.target.at(measurement.t_s),
        measurement,
        pose_rate: None,
        noise: None,
        slip_m_s: None,
    };
    let mut raw = super::raw::exact_values(&measurement);
    for k in super::raw::STAMPS {
        raw[k] = measurement.t_s - super::raw::NO_READING_BEFORE_S;
    }
    let mut values = input.to_array().to_vec();
    values.extend(raw);
    values
}

/// The controller's outputs change only at communication points.
const fn output(
    name: &'static str,
    vr: u32,
    index: usize,
    unit: &'static str,
    description: &'static str,
) -> Var<ControllerConfig> {
    Var::output(name, vr, index, unit, None, description).discrete()
}

/// The controller's terminals: `wheels` and `pose` plug into the robot's.
pub static CONTROLLER_TERMINALS: &[super::Terminal] = &[
    super::Terminal {
        name: "wheels",
        description: "wheel torques out, encoder readings in",
        members: &[
            "tau_R",
            "tau_L",
            "wheel_angle_R",
            "wheel_angle_L",
            "wheel_speed_R",
            "wheel_speed_L",
        ],
    },
    super::Terminal {
        name: "pose",
        description: "localization and gyro",
        members: &["x", "y", "theta", "yaw_rate"],
    },
    super::Terminal {
        name: "target",
        description: "the target's motion (used when target_from_inputs)",
        members: &[
            "target_x",
            "target_y",
            "target_vx",
            "target_vy",
            "target_ax",
            "target_ay",
        ],
    },
    super::Terminal {
        name: "errors",
        description: "tracking errors e and velocity errors s",
        members: &["e1", "e2", "s1", "s2"],
    },
    super::Terminal {
        name: "sensors",
        description: "raw sensor readings with their time stamps (used when inputs = raw_sensors)",
        members: &super::raw::NAMES,
    },
];

/// The `inputs` parameter's enumeration type.
pub static INPUTS: EnumType = EnumType {
    name: "Inputs",
    description: "what feeds the law",
    items: &[
        (
            "state",
            INPUTS_STATE,
            "the state inputs (wheel_angle_R … theta: the plant's state or an external estimate), fed to the law directly",
        ),
        (
            "raw_sensors",
            INPUTS_RAW,
            "the raw sensor inputs (encoder_*, gyro_*, pose_* with their time stamps), through the scenario's estimator ([sensors], [estimator])",
        ),
    ],
};

/// A raw sensor input (used when `inputs` = raw_sensors).
const fn raw_input(
    name_index: usize,
    vr: u32,
    unit: &'static str,
    display_unit: Option<&'static str>,
    description: &'static str,
) -> Var<ControllerConfig> {
    Var::input(
        super::raw::NAMES[name_index],
        vr,
        i::RAW + name_index,
        unit,
        display_unit,
        description,
    )
}

/// An output without a unit.
const fn plain_output(
    name: &'static str,
    vr: u32,
    index: usize,
    description: &'static str,
) -> Var<ControllerConfig> {
    Var {
        unit: None,
        ..output(name, vr, index, "1", description)
    }
}

/// The largest `law` code: an index into [`LawKind::ALL`] (-1 is the scenario's default).
pub const LAW_CODE_MAX: i32 = LawKind::ALL.len() as i32 - 1;

/// The `law` parameter's enumeration type: -1 the scenario's default, then [`LawKind::ALL`]
/// in order (a unit test checks the names against it).
pub static LAW: EnumType = EnumType {
    name: "Law",
    description: "control law of the dissertation",
    items: &[
        ("scenario_default", -1, "the scenario's default_law"),
        (
            "baseline",
            0,
            "Fierro-Lewis backstepping (the comparison baseline)",
        ),
        (
            "ch2",
            1,
            "ch. 2: adaptive computed torque with a three-layer network",
        ),
        (
            "ch3",
            2,
            "ch. 3: robust adaptive backstepping with a wavelet network",
        ),
        (
            "ch3-bl",
            3,
            "ch. 3 with a boundary layer against chattering",
        ),
        (
            "ch4",
            4,
            "ch. 4: finite-time backstepping with an RBF network",
        ),
    ],
};

/// 0 N·m means "no saturation".
fn limit_get(limit: Option<f64>) -> f64 {
    limit.unwrap_or(0.0)
}
fn limit_set(v: f64) -> Option<f64> {
    if v == 0.0 { None } else { Some(v) }
}

use super::raw as r;
use input as i;
use output as o;

/// The controller's variables: its table, the single source of the XML, the value references and
/// the C functions' access.
pub static CONTROLLER: &[Var<ControllerConfig>] = &[
    Var::input(
        "wheel_angle_R",
        1,
        i::WHEEL_ANGLE_R,
        "rad",
        Some("deg"),
        "encoder: right wheel angle φ_R",
    ),
    Var::input(
        "wheel_angle_L",
        2,
        i::WHEEL_ANGLE_L,
        "rad",
        Some("deg"),
        "encoder: left wheel angle φ_L",
    ),
    Var::input(
        "wheel_speed_R",
        3,
        i::WHEEL_SPEED_R,
        "rad/s",
        Some("rpm"),
        "encoder: right wheel speed φ̇_R",
    ),
    Var::input(
        "wheel_speed_L",
        4,
        i::WHEEL_SPEED_L,
        "rad/s",
        Some("rpm"),
        "encoder: left wheel speed φ̇_L",
    ),
    Var::input(
        "yaw_rate",
        5,
        i::YAW_RATE,
        "rad/s",
        Some("deg/s"),
        "gyro: yaw rate θ̇ (slip included)",
    ),
    Var::input(
        "x",
        6,
        i::X,
        "m",
        None,
        "localization: x of the axle midpoint M",
    ),
    Var::input(
        "y",
        7,
        i::Y,
        "m",
        None,
        "localization: y of the axle midpoint M",
    ),
    Var::input(
        "theta",
        8,
        i::THETA,
        "rad",
        Some("deg"),
        "localization: heading θ",
    ),
    Var::input(
        "target_x",
        9,
        i::TARGET_X,
        "m",
        None,
        "target D: x (used when target_from_inputs)",
    ),
    Var::input(
        "target_y",
        10,
        i::TARGET_Y,
        "m",
        None,
        "target D: y (used when target_from_inputs)",
    ),
    Var::input(
        "target_vx",
        11,
        i::TARGET_VX,
        "m/s",
        None,
        "target D: ẋ (used when target_from_inputs)",
    ),
    Var::input(
        "target_vy",
        12,
        i::TARGET_VY,
        "m/s",
        None,
        "target D: ẏ (used when target_from_inputs)",
    ),
    Var::input(
        "target_ax",
        13,
        i::TARGET_AX,
        "m/s2",
        None,
        "target D: ẍ (used when target_from_inputs)",
    ),
    Var::input(
        "target_ay",
        14,
        i::TARGET_AY,
        "m/s2",
        None,
        "target D: ÿ (used when target_from_inputs)",
    ),
    raw_input(
        r::ENCODER_ANGLE_R,
        15,
        "rad",
        Some("deg"),
        "raw: right encoder count as an angle, count·2π/N, as the drive reports it",
    ),
    raw_input(
        r::ENCODER_ANGLE_L,
        16,
        "rad",
        Some("deg"),
        "raw: left encoder count as an angle, count·2π/N, as the drive reports it",
    ),
    raw_input(
        r::ENCODER_SPEED_R,
        17,
        "rad/s",
        Some("rpm"),
        "raw: the right drive's speed estimate",
    ),
    raw_input(
        r::ENCODER_SPEED_L,
        18,
        "rad/s",
        Some("rpm"),
        "raw: the left drive's speed estimate",
    ),
    raw_input(
        r::ENCODER_T,
        19,
        "s",
        None,
        "raw: when the encoders were sampled (new when later than the last; before the start time: none yet; not after the controller's time)",
    ),
    raw_input(
        r::GYRO_YAW_RATE,
        20,
        "rad/s",
        Some("deg/s"),
        "raw: the gyro's yaw rate (bias and noise included)",
    ),
    raw_input(
        r::GYRO_T,
        21,
        "s",
        None,
        "raw: when the gyro was sampled (new when later than the last; before the start time: none yet; not after the controller's time)",
    ),
    raw_input(
        r::POSE_X,
        22,
        "m",
        None,
        "raw: localization x of M as last arrived",
    ),
    raw_input(
        r::POSE_Y,
        23,
        "m",
        None,
        "raw: localization y of M as last arrived",
    ),
    raw_input(
        r::POSE_THETA,
        24,
        "rad",
        Some("deg"),
        "raw: localization θ as last arrived (wrapped or not)",
    ),
    raw_input(
        r::POSE_T,
        25,
        "s",
        None,
        "raw: when the last pose was measured, its time stamp (it may arrive late; new when later than the last; before the start time: none yet; not after the controller's time)",
    ),
    output(
        "tau_R",
        101,
        o::TAU_R,
        "N.m",
        "right wheel torque command τ_R",
    ),
    output(
        "tau_L",
        102,
        o::TAU_L,
        "N.m",
        "left wheel torque command τ_L",
    ),
    output("e1", 103, o::E1, "m", "tracking error e1 = ζ1 − C"),
    output("e2", 104, o::E2, "m", "tracking error e2 = ζ2"),
    output(
        "s1",
        105,
        o::S1,
        "rad/s",
        "velocity error s1 = v1 − v_c1 (0 for ch2, which has none)",
    ),
    output(
        "s2",
        106,
        o::S2,
        "rad/s",
        "velocity error s2 = v2 − v_c2 (0 for ch2, which has none)",
    ),
    plain_output(
        "ready",
        107,
        o::READY,
        "1: the law ran at this instant; 0: the estimator waits for its first pose (τ, e, s are 0)",
    ),
    output(
        "estimated_x",
        108,
        o::EST_X,
        "m",
        "x of M as the law was given it: the estimate (raw_sensors with an estimator), else the input",
    ),
    output(
        "estimated_y",
        109,
        o::EST_Y,
        "m",
        "y of M as the law was given it: the estimate (raw_sensors with an estimator), else the input",
    ),
    Var {
        display_unit: Some("deg"),
        ..output(
            "estimated_theta",
            110,
            o::EST_THETA,
            "rad",
            "θ as the law was given it (the estimate's is continuous, unwrapped)",
        )
    },
    output(
        "estimated_wheel_speed_R",
        111,
        o::EST_WHEEL_SPEED_R,
        "rad/s",
        "φ̇_R as the law was given it: the wheel filter's (raw_sensors with an estimator), else the input",
    ),
    output(
        "estimated_wheel_speed_L",
        112,
        o::EST_WHEEL_SPEED_L,
        "rad/s",
        "φ̇_L as the law was given it: the wheel filter's (raw_sensors with an estimator), else the input",
    ),
    output(
        "estimated_slip_R",
        113,
        o::EST_SLIP_R,
        "m/s",
        "the estimator's right longitudinal slip velocity γ̇_R (0 without an estimator)",
    ),
    output(
        "estimated_slip_L",
        114,
        o::EST_SLIP_L,
        "m/s",
        "the estimator's left longitudinal slip velocity γ̇_L (0 without an estimator)",
    ),
    output(
        "estimated_slip_lateral",
        115,
        o::EST_SLIP_LATERAL,
        "m/s",
        "the estimator's lateral slip velocity η̇ (0 without an estimator)",
    ),
    output(
        "estimated_gyro_bias",
        116,
        o::EST_GYRO_BIAS,
        "rad/s",
        "the estimator's gyro bias (0 without an estimator)",
    ),
    Var {
        name: "scenario",
        vr: 201,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        unit: None,
        display_unit: None,
        description: "scenario file (TOML): a name in the FMU's resources folder (e.g. wet-patch.toml) or an absolute path; empty: the built-in circle. The parameters below override it only where set",
        range: None,
        depends: Depends::ALL,
        access: Access::Scenario,
    },
    Var {
        name: "law",
        vr: 202,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        unit: None,
        display_unit: None,
        description: "the control law; scenario_default: the scenario's default_law",
        range: Some((-1.0, LAW_CODE_MAX as f64)),
        depends: Depends::ALL,
        access: Access::Integer {
            get: |c| c.law,
            set: |c, v| c.law = v,
            enumeration: Some(&LAW),
        },
    },
    Var {
        name: "target_from_inputs",
        vr: 203,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        unit: None,
        display_unit: None,
        description: "true: the target's motion comes from the target_* inputs; false: from the scenario's trajectory at the controller's time",
        range: None,
        depends: Depends::ALL,
        access: Access::Boolean {
            get: |c| c.target_from_inputs,
            set: |c, v| c.target_from_inputs = v,
        },
    },
    substeps_param!(
        204,
        "the controller's clock advances like the robot's: plant_substeps additions of control_period/plant_substeps per period"
    ),
    real_param!(
        "control_period",
        205,
        Some("s"),
        Some("ms"),
        [1e-6, 1.0],
        "control period: the law runs once per period (zero-order hold). It is the internal step: every doStep must be a whole number of periods (fixedInternalStepSize states the default's; a master that sets this steps by the value it set)",
        |c| c.scenario.control_period_s
    ),
    real_param!(
        "C",
        206,
        Some("m"),
        None,
        [1e-3, 1e3],
        "desired distance of the target ahead of M (ζ_d = [C, 0])",
        |c| c.scenario.laws.common.desired_distance_m
    ),
    real_param!(
        "zeta1_min",
        207,
        Some("m"),
        None,
        [1e-9, 1e3],
        "guard of h⁻¹: |ζ1| is never taken below this",
        |c| c.scenario.laws.common.zeta1_min_m
    ),
    real_param!(
        "lambda_1",
        208,
        Some("1/s"),
        None,
        [1e-9, 1e6],
        "Λ1, error gain of (2.10)/(3.9)",
        |c| c.scenario.laws.common.lambda_per_s[0]
    ),
    real_param!(
        "lambda_2",
        209,
        Some("1/s"),
        None,
        [1e-9, 1e6],
        "Λ2, error gain of (2.10)/(3.9)",
        |c| c.scenario.laws.common.lambda_per_s[1]
    ),
    Var {
        name: "torque_limit",
        vr: 210,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        unit: Some("N.m"),
        display_unit: None,
        description: "the actuators' torque limit per wheel, which the law saturates its command at (and stops winding up at); 0: none",
        range: Some((0.0, 1e6)),
        depends: Depends::ALL,
        access: Access::Real {
            get: |c| limit_get(c.scenario.actuator.map(|a| a.torque_limit_nm)),
            set: |c, v| {
                c.scenario.actuator =
                    limit_set(v).map(|torque_limit_nm| Actuator { torque_limit_nm })
            },
        },
    },
    real_param!(
        "baseline_k_1",
        211,
        Some("N.m.s/rad"),
        None,
        [1e-9, 1e6],
        "baseline: K4 velocity-error gain, right",
        |c| c.scenario.laws.baseline.k_nm_s_per_rad[0]
    ),
    real_param!(
        "baseline_k_2",
        212,
        Some("N.m.s/rad"),
        None,
        [1e-9, 1e6],
        "baseline: K4 velocity-error gain, left",
        |c| c.scenario.laws.baseline.k_nm_s_per_rad[1]
    ),
    real_param!(
        "ch2_k_1",
        213,
        Some("1/s"),
        None,
        [1e-9, 1e6],
        "ch2: K of (2.19), first",
        |c| c.scenario.laws.ch2.k_per_s[0]
    ),
    real_param!(
        "ch2_k_2",
        214,
        Some("1/s"),
        None,
        [1e-9, 1e6],
        "ch2: K of (2.19), second",
        |c| c.scenario.laws.ch2.k_per_s[1]
    ),
    real_param!(
        "lambda_i_1",
        215,
        Some("1/s2"),
        None,
        [0.0, 1e6],
        "ch3/ch4: Λ_I integral gain of (3.9), first",
        |c| c.scenario.laws.backstepping.lambda_i_per_s2[0]
    ),
    real_param!(
        "lambda_i_2",
        216,
        Some("1/s2"),
        None,
        [0.0, 1e6],
        "ch3/ch4: Λ_I integral gain of (3.9), second",
        |c| c.scenario.laws.backstepping.lambda_i_per_s2[1]
    ),
    real_param!(
        "k_1",
        217,
        None,
        None,
        [1e-9, 1e6],
        "ch3/ch4: K of (3.14)/(4.12), first",
        |c| c.scenario.laws.backstepping.k[0]
    ),
    real_param!(
        "k_2",
        218,
        None,
        None,
        [1e-9, 1e6],
        "ch3/ch4: K of (3.14)/(4.12), second",
        |c| c.scenario.laws.backstepping.k[1]
    ),
    real_param!(
        "kinematic_layer",
        219,
        Some("m"),
        None,
        [0.0, 1e3],
        "ch3/ch4: boundary layer δ_e of the kinematic unit vector",
        |c| c.scenario.laws.backstepping.kinematic_layer_m
    ),
    real_param!(
        "ch3_gamma",
        220,
        Some("m/s"),
        None,
        [0.0, 1e3],
        "ch3: Γ ≥ ‖χ‖ of (3.10)",
        |c| c.scenario.laws.ch3.gamma_m_s
    ),
    real_param!(
        "ch3_upsilon",
        221,
        Some("N.m"),
        None,
        [0.0, 1e6],
        "ch3: ϒ of (3.25)",
        |c| c.scenario.laws.ch3.upsilon_nm
    ),
    real_param!(
        "ch3_boundary_layer",
        222,
        Some("rad/s"),
        None,
        [0.0, 1e3],
        "ch3-bl: anti-chattering boundary layer δ_s",
        |c| c.scenario.laws.ch3.anti_chattering_layer_rad_s
    ),
    real_param!(
        "ch4_rho",
        223,
        None,
        None,
        [1e-6, 1.0],
        "ch4: ρ of sig^ρ (4.12), in (0, 1)",
        |c| c.scenario.laws.ch4.rho
    ),
    real_param!(
        "ch4_boundary_layer",
        224,
        Some("rad/s"),
        None,
        [0.0, 1e3],
        "ch4: boundary layer δ_s of the robust unit vector",
        |c| c.scenario.laws.ch4.layer_rad_s
    ),
    real_param!(
        "nominal_mass",
        225,
        Some("kg"),
        None,
        [1e-3, 1e5],
        "the law's belief: mass m̂",
        |c| c.nominal.mass_kg
    ),
    real_param!(
        "nominal_yaw_inertia",
        226,
        Some("kg.m2"),
        None,
        [1e-6, 1e5],
        "the law's belief: yaw inertia Î about G",
        |c| c.nominal.yaw_inertia_kg_m2
    ),
    real_param!(
        "nominal_com_offset",
        227,
        Some("m"),
        None,
        [-10.0, 10.0],
        "the law's belief: a, M to G",
        |c| c.nominal.com_offset_m
    ),
    real_param!(
        "nominal_wheel_radius",
        228,
        Some("m"),
        None,
        [1e-3, 10.0],
        "the law's belief: wheel radius r",
        |c| c.nominal.wheel_radius_m
    ),
    real_param!(
        "nominal_half_track",
        229,
        Some("m"),
        None,
        [1e-3, 10.0],
        "the law's belief: half track b",
        |c| c.nominal.half_track_m
    ),
    real_param!(
        "nominal_wheel_inertia",
        230,
        Some("kg.m2"),
        None,
        [1e-9, 1e3],
        "the law's belief: wheel inertia I_w",
        |c| c.nominal.wheel_inertia_kg_m2
    ),
    Var {
        name: "inputs",
        vr: 231,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        unit: None,
        display_unit: None,
        description: "what feeds the law: state (the state inputs, directly) or raw_sensors (the raw sensor inputs through the scenario's estimator)",
        range: Some((INPUTS_STATE as f64, INPUTS_RAW as f64)),
        depends: Depends::ALL,
        access: Access::Integer {
            get: |c| c.inputs,
            set: |c, v| c.inputs = v,
            enumeration: Some(&INPUTS),
        },
    },
];
