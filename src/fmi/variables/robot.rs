//! `WmrRobot`: the plant with slip, torques in, what the sensors read out.

use super::{
    Access, Causality, Depends, ScenarioConfig, Var, Variability, real_param, substeps_param,
};
use crate::config::{Actuator, Scenario};

/// The robot's parameters: a scenario (file or built-in) that individual parameters override.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotConfig {
    /// "" for the built-in circle, else an absolute path.
    pub scenario_path: String,
    /// The scenario the parameters start from.
    pub scenario: Scenario,
}

impl ScenarioConfig for RobotConfig {
    fn from_scenario(scenario_path: String, scenario: Scenario) -> Self {
        RobotConfig {
            scenario_path,
            scenario,
        }
    }

    fn scenario_path(&self) -> &str {
        &self.scenario_path
    }

    fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

/// Inputs: the wheels' torques.
pub mod input {
    /// The index of τ_R [N·m].
    pub const TAU_R: usize = 0;
    /// The index of τ_L [N·m].
    pub const TAU_L: usize = 1;
    /// How many there are.
    pub const COUNT: usize = 2;
}

/// Outputs: the plant's exact readings in the core's measurement layout ([`Reading`] order),
/// then the raw sensor readings ([`raw`](super::raw) layout).
///
/// [`Reading`]: crate::model::Reading
pub mod output {
    use crate::model::Reading;

    /// Where the raw readings start.
    pub const RAW: usize = Reading::COUNT;
    /// How many there are.
    pub const COUNT: usize = RAW + super::super::raw::COUNT;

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
}

/// The continuous states (model exchange), in the order of the plant's state vector
/// ([`Plant::visit_state`](crate::model::Plant::visit_state)).
pub mod state {
    /// The index of x of M \[m\].
    pub const X: usize = 0;
    /// The index of y of M \[m\].
    pub const Y: usize = 1;
    /// The index of θ \[rad\].
    pub const THETA: usize = 2;
    /// The index of φ_R \[rad\].
    pub const WHEEL_ANGLE_R: usize = 3;
    /// The index of φ_L \[rad\].
    pub const WHEEL_ANGLE_L: usize = 4;
    /// The index of φ̇_R [rad/s].
    pub const WHEEL_SPEED_R: usize = 5;
    /// The index of φ̇_L [rad/s].
    pub const WHEEL_SPEED_L: usize = 6;
    /// How many there are.
    pub const COUNT: usize = 7;
}

/// Each continuous state's variable (an output) and its derivative's, in [`state`] order.
pub static ROBOT_STATES: super::States = &[
    ("x", "der(x)"),
    ("y", "der(y)"),
    ("theta", "der(theta)"),
    ("wheel_angle_R", "der(wheel_angle_R)"),
    ("wheel_angle_L", "der(wheel_angle_L)"),
    ("wheel_speed_R", "der(wheel_speed_R)"),
    ("wheel_speed_L", "der(wheel_speed_L)"),
];

/// The inputs' start values: no torque.
pub fn robot_inputs(_config: &RobotConfig) -> Vec<f64> {
    vec![0.0; input::COUNT]
}

/// The torque inputs.
const fn input(
    name: &'static str,
    vr: u32,
    index: usize,
    description: &'static str,
) -> Var<RobotConfig> {
    Var::input(name, vr, index, "N.m", None, description)
}

use super::raw as r;
use input as i;
use output as o;

/// The robot's terminals: what a controller's terminals of the same names plug into.
pub static ROBOT_TERMINALS: &[super::Terminal] = &[
    super::Terminal {
        name: "wheels",
        description: "wheel torques in, encoder readings out",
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
        name: "sensors",
        description: "raw sensor readings with their time stamps (the [sensors] models)",
        members: &super::raw::NAMES,
    },
];

/// A raw sensor output: the latest reading of the `[sensors]` models, sampled at each
/// control instant (without `[sensors]`: the plant read exactly, now).
const fn raw_output(
    name_index: usize,
    vr: u32,
    unit: &'static str,
    display_unit: Option<&'static str>,
    description: &'static str,
) -> Var<RobotConfig> {
    Var::output(
        super::raw::NAMES[name_index],
        vr,
        o::RAW + name_index,
        unit,
        display_unit,
        description,
    )
}

/// What the gyro's reading at the start depends on: the wheel speeds (scenario), the geometry
/// and, at a start time after 0, the slip.
const YAW_RATE_PARAMETERS: &[&str] = &[
    "scenario",
    "wheel_radius",
    "half_track",
    "slip_right",
    "slip_left",
    "slip_rise_time",
];

/// The robot's variables: its table, the single source of the XML, the value references and the
/// C functions' access.
pub static ROBOT: &[Var<RobotConfig>] = &[
    input(
        "tau_R",
        1,
        i::TAU_R,
        "right wheel torque command τ_R (held over the step)",
    ),
    input(
        "tau_L",
        2,
        i::TAU_L,
        "left wheel torque command τ_L (held over the step)",
    ),
    Var::output("x", 101, o::X, "m", None, "x of the axle midpoint M")
        .depends(false, &["scenario", "x0"]),
    Var::output("y", 102, o::Y, "m", None, "y of the axle midpoint M")
        .depends(false, &["scenario", "y0"]),
    Var::output("theta", 103, o::THETA, "rad", Some("deg"), "heading θ")
        .depends(false, &["scenario", "theta0"]),
    Var::output(
        "wheel_angle_R",
        104,
        o::WHEEL_ANGLE_R,
        "rad",
        Some("deg"),
        "right wheel angle φ_R",
    )
    .depends(false, &["scenario"]),
    Var::output(
        "wheel_angle_L",
        105,
        o::WHEEL_ANGLE_L,
        "rad",
        Some("deg"),
        "left wheel angle φ_L",
    )
    .depends(false, &["scenario"]),
    Var::output(
        "wheel_speed_R",
        106,
        o::WHEEL_SPEED_R,
        "rad/s",
        Some("rpm"),
        "right wheel speed φ̇_R",
    )
    .depends(false, &["scenario"]),
    Var::output(
        "wheel_speed_L",
        107,
        o::WHEEL_SPEED_L,
        "rad/s",
        Some("rpm"),
        "left wheel speed φ̇_L",
    )
    .depends(false, &["scenario"]),
    Var::output(
        "yaw_rate",
        108,
        o::YAW_RATE,
        "rad/s",
        Some("deg/s"),
        "yaw rate θ̇ as the gyro reads it (slip included)",
    )
    .depends(true, YAW_RATE_PARAMETERS)
    .knowns(&["wheel_speed_R", "wheel_speed_L"]),
    raw_output(
        r::ENCODER_ANGLE_R,
        109,
        "rad",
        Some("deg"),
        "encoder: the right count as an angle, count·2π/N (sensors.encoders; exact φ_R without)",
    )
    .depends(false, &["scenario"])
    .knowns(&["wheel_angle_R"]),
    raw_output(
        r::ENCODER_ANGLE_L,
        110,
        "rad",
        Some("deg"),
        "encoder: the left count as an angle, count·2π/N (sensors.encoders; exact φ_L without)",
    )
    .depends(false, &["scenario"])
    .knowns(&["wheel_angle_L"]),
    raw_output(
        r::ENCODER_SPEED_R,
        111,
        "rad/s",
        Some("rpm"),
        "the right drive's speed estimate from its count (M method or PLL; exact φ̇_R without)",
    )
    .depends(false, &["scenario"])
    .knowns(&["wheel_speed_R"]),
    raw_output(
        r::ENCODER_SPEED_L,
        112,
        "rad/s",
        Some("rpm"),
        "the left drive's speed estimate from its count (M method or PLL; exact φ̇_L without)",
    )
    .depends(false, &["scenario"])
    .knowns(&["wheel_speed_L"]),
    raw_output(
        r::ENCODER_T,
        113,
        "s",
        None,
        "when the encoder reading was sampled (start − 1 s before the first)",
    )
    .depends(true, &["scenario"])
    .knowns(&[]),
    raw_output(
        r::GYRO_YAW_RATE,
        114,
        "rad/s",
        Some("deg/s"),
        "gyro: yaw rate with bias, bias walk and white noise (sensors.gyro; exact θ̇ without)",
    )
    .depends(true, YAW_RATE_PARAMETERS)
    .knowns(&["wheel_speed_R", "wheel_speed_L"]),
    raw_output(
        r::GYRO_T,
        115,
        "s",
        None,
        "when the gyro reading was sampled (start − 1 s before the first)",
    )
    .depends(true, &["scenario"])
    .knowns(&[]),
    raw_output(
        r::POSE_X,
        116,
        "m",
        None,
        "localization: x of M as last arrived, noisy (sensors.pose; exact x without)",
    )
    .depends(false, &["scenario", "x0"])
    .knowns(&["x"]),
    raw_output(
        r::POSE_Y,
        117,
        "m",
        None,
        "localization: y of M as last arrived, noisy (sensors.pose; exact y without)",
    )
    .depends(false, &["scenario", "y0"])
    .knowns(&["y"]),
    raw_output(
        r::POSE_THETA,
        118,
        "rad",
        Some("deg"),
        "localization: θ as last arrived, noisy, wrapped to (−π, π] (sensors.pose; exact θ without)",
    )
    .depends(false, &["scenario", "theta0"])
    .knowns(&["theta"]),
    raw_output(
        r::POSE_T,
        119,
        "s",
        None,
        "when the pose that last arrived was measured, its time stamp (it arrives sensors.pose.latency_s later; start − 1 s before the first)",
    )
    .depends(true, &["scenario"])
    .knowns(&[]),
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
    substeps_param!(
        202,
        "RK4 steps per control period; the internal step is control_period/plant_substeps"
    ),
    real_param!(
        "control_period",
        203,
        Some("s"),
        Some("ms"),
        [1e-6, 1.0],
        "control period; with plant_substeps it sets the RK4 step, the internal step: every doStep must be a whole number of it (fixedInternalStepSize states the default's; a master that sets these steps by what they give)",
        |c| c.scenario.control_period_s
    ),
    real_param!(
        "mass",
        204,
        Some("kg"),
        None,
        [1e-3, 1e5],
        "true mass m",
        |c| c.scenario.robot.mass_kg
    ),
    real_param!(
        "yaw_inertia",
        205,
        Some("kg.m2"),
        None,
        [1e-6, 1e5],
        "true yaw inertia I_G about G",
        |c| c.scenario.robot.yaw_inertia_kg_m2
    ),
    real_param!(
        "com_offset",
        206,
        Some("m"),
        None,
        [-10.0, 10.0],
        "a: distance from M forward to G",
        |c| c.scenario.robot.com_offset_m
    ),
    real_param!(
        "wheel_radius",
        207,
        Some("m"),
        None,
        [1e-3, 10.0],
        "wheel radius r",
        |c| c.scenario.robot.wheel_radius_m
    ),
    real_param!(
        "half_track",
        208,
        Some("m"),
        None,
        [1e-3, 10.0],
        "half of the axle length b",
        |c| c.scenario.robot.half_track_m
    ),
    real_param!(
        "wheel_inertia",
        209,
        Some("kg.m2"),
        None,
        [1e-9, 1e3],
        "spin inertia I_w of one wheel with its rotor",
        |c| c.scenario.robot.wheel_inertia_kg_m2
    ),
    real_param!(
        "slip_right",
        210,
        Some("m/s"),
        None,
        [-10.0, 10.0],
        "final right longitudinal slip speed γ̇_R",
        |c| c.scenario.slip.right_m_s
    ),
    real_param!(
        "slip_left",
        211,
        Some("m/s"),
        None,
        [-10.0, 10.0],
        "final left longitudinal slip speed γ̇_L",
        |c| c.scenario.slip.left_m_s
    ),
    real_param!(
        "slip_lateral",
        212,
        Some("m/s"),
        None,
        [-10.0, 10.0],
        "final lateral slip speed η̇",
        |c| c.scenario.slip.lateral_m_s
    ),
    real_param!(
        "slip_rise_time",
        213,
        Some("s"),
        None,
        [1e-6, 1e6],
        "time constant τ of the slip's rise amp·(1 − e^(−t/τ))",
        |c| c.scenario.slip.rise_time_s
    ),
    real_param!(
        "disturbance_right_amplitude",
        214,
        Some("N.m"),
        None,
        [-1e4, 1e4],
        "τ_d,R amplitude",
        |c| c.scenario.disturbance.right_amplitude_nm
    ),
    real_param!(
        "disturbance_left_amplitude",
        215,
        Some("N.m"),
        None,
        [-1e4, 1e4],
        "τ_d,L amplitude",
        |c| c.scenario.disturbance.left_amplitude_nm
    ),
    real_param!(
        "disturbance_frequency",
        216,
        Some("rad/s"),
        None,
        [-1e4, 1e4],
        "Ω_d of τ_d = A sin(Ω_d t + φ)",
        |c| c.scenario.disturbance.frequency_rad_s
    ),
    real_param!(
        "disturbance_right_phase",
        217,
        Some("rad"),
        None,
        [-1e3, 1e3],
        "φ_R of τ_d,R",
        |c| c.scenario.disturbance.right_phase_rad
    ),
    real_param!(
        "disturbance_left_phase",
        218,
        Some("rad"),
        None,
        [-1e3, 1e3],
        "φ_L of τ_d,L",
        |c| c.scenario.disturbance.left_phase_rad
    ),
    real_param!(
        "x0",
        219,
        Some("m"),
        None,
        [-1e6, 1e6],
        "initial x of M",
        |c| c.scenario.initial.pose.x_m
    ),
    real_param!(
        "y0",
        220,
        Some("m"),
        None,
        [-1e6, 1e6],
        "initial y of M",
        |c| c.scenario.initial.pose.y_m
    ),
    real_param!(
        "theta0",
        221,
        Some("rad"),
        Some("deg"),
        [-1e3, 1e3],
        "initial heading θ",
        |c| c.scenario.initial.pose.theta_rad
    ),
    Var {
        name: "torque_limit",
        vr: 222,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        unit: Some("N.m"),
        display_unit: None,
        description: "the actuators' torque limit per wheel; 0: none",
        range: Some((0.0, 1e6)),
        depends: Depends::ALL,
        access: Access::Real {
            get: |c| c.scenario.actuator.map_or(0.0, |a| a.torque_limit_nm),
            set: |c, v| {
                c.scenario.actuator = if v == 0.0 {
                    None
                } else {
                    Some(Actuator { torque_limit_nm: v })
                }
            },
        },
    },
    // The state derivatives (model exchange), in the order of ROBOT_STATES: the plant's own
    // right-hand side, Plant::state_derivative.
    Var::derivative(
        "der(x)",
        301,
        state::X,
        "m/s",
        "ẋ of M (1.8), slip included",
        true,
        &["theta", "wheel_speed_R", "wheel_speed_L"],
    ),
    Var::derivative(
        "der(y)",
        302,
        state::Y,
        "m/s",
        "ẏ of M (1.8), slip included",
        true,
        &["theta", "wheel_speed_R", "wheel_speed_L"],
    ),
    Var::derivative(
        "der(theta)",
        303,
        state::THETA,
        "rad/s",
        "θ̇ (1.8), slip included",
        true,
        &["wheel_speed_R", "wheel_speed_L"],
    ),
    Var::derivative(
        "der(wheel_angle_R)",
        304,
        state::WHEEL_ANGLE_R,
        "rad/s",
        "φ̇_R, the right wheel speed",
        false,
        &["wheel_speed_R"],
    ),
    Var::derivative(
        "der(wheel_angle_L)",
        305,
        state::WHEEL_ANGLE_L,
        "rad/s",
        "φ̇_L, the left wheel speed",
        false,
        &["wheel_speed_L"],
    ),
    Var::derivative(
        "der(wheel_speed_R)",
        306,
        state::WHEEL_SPEED_R,
        "rad/s2",
        "φ̈_R from (1.23) with slip and disturbance, the torque after the actuators' limit",
        true,
        &["wheel_speed_R", "wheel_speed_L", "tau_R", "tau_L"],
    ),
    Var::derivative(
        "der(wheel_speed_L)",
        307,
        state::WHEEL_SPEED_L,
        "rad/s2",
        "φ̈_L from (1.23) with slip and disturbance, the torque after the actuators' limit",
        true,
        &["wheel_speed_R", "wheel_speed_L", "tau_R", "tau_L"],
    ),
];
