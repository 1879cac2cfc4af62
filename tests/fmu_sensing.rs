//! The FMU face with sensor models, driven through its instances as an importer drives them
//! (set inputs, get outputs, doStep; FMI 2.0 co-simulation): the robot's raw sensor outputs
//! into the controller's raw inputs reproduce `simulate` of a realistic-sensing scenario bit
//! for bit, so does the controller alone on the native loop's readings, a saved state reruns
//! the rest identically, bad raw inputs are refused, and a control step allocates nothing.
//! (fmu/tests repeats the co-simulation through fmpy and the shipped binary.)

use std::path::{Path, PathBuf};

use wmr::config::Scenario;
use wmr::fmi::identity::{FmiVersion, Interface};
use wmr::fmi::instance::{Callback, Instance, Logger, ModelKind, Status};
use wmr::fmi::variables::{CONTROLLER, ROBOT, Var, raw};
use wmr::laws::LawKind;
use wmr::sensors::LatestSamples;
use wmr::sim::{Sample, simulate};

mod common;
use common::allocations;

const H: f64 = 1e-3;
const STATE_IN: [&str; 8] = [
    "wheel_angle_R",
    "wheel_angle_L",
    "wheel_speed_R",
    "wheel_speed_L",
    "yaw_rate",
    "x",
    "y",
    "theta",
];
const OUT: [&str; 8] = [
    "tau_R",
    "tau_L",
    "ready",
    "estimated_x",
    "estimated_y",
    "estimated_theta",
    "estimated_slip_R",
    "estimated_gyro_bias",
];

fn vr<C>(table: &[Var<C>], name: &str) -> u32 {
    table
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable `{name}`"))
        .vr
}

/// realistic-sensing shortened to `duration_s`, as a file (the FMUs load it by path).
fn short_sensing(name: &str, duration_s: f64) -> (PathBuf, Scenario) {
    short_sensing_with(name, duration_s, "")
}

/// [`short_sensing`] with top-level keys `extra` (TOML lines) overridden.
fn short_sensing_with(name: &str, duration_s: f64, extra: &str) -> (PathBuf, Scenario) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // Under the target's scratch folder (not /tmp): each run rewrites the same files.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fmu-sensing-{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("short.toml");
    let text = format!(
        "base = {:?}\nname = \"short-sensing\"\nduration_s = {duration_s:?}\n{extra}\n[metrics]\n\
         steady_from_s = 0.5\nsteady_to_s = {duration_s:?}\ninitial_to_s = 0.5\n",
        root.join("scenarios/realistic-sensing.toml")
    );
    std::fs::write(&path, text).unwrap();
    let sc = Scenario::load(&path).unwrap();
    (path, sc)
}

fn circle_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/circle.toml")
}

/// An initialized co-simulation instance of `kind` on the scenario file `path`.
fn instance(kind: ModelKind, path: &Path, raw_inputs: bool) -> Instance {
    let mut inst = Instance::new(
        kind,
        (FmiVersion::Fmi2, Interface::CoSimulation),
        None,
        None,
        Logger::new(Callback::None, "test", false),
    );
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization(None).unwrap();
    let table_vr = |name| match kind {
        ModelKind::Controller => vr(CONTROLLER, name),
        ModelKind::Robot => vr(ROBOT, name),
    };
    inst.set_string(table_vr("scenario"), path.to_str().unwrap())
        .unwrap();
    if raw_inputs {
        inst.set_integer(vr(CONTROLLER, "inputs"), 1).unwrap();
    }
    inst.exit_initialization().unwrap();
    inst
}

/// One row of the loop: t, the robot's pose and wheel speeds, the controller's outputs.
type Row = (f64, [f64; 5], [f64; OUT.len()]);

/// The two instances connected as the native loop connects plant and controller: robot
/// outputs at t → controller inputs → controller outputs τ(t) → robot inputs → both step.
struct Pair {
    ctrl: Instance,
    robot: Instance,
    t: f64,
    raw_inputs: bool,
    /// Robot steps per control period (its internal steps, plant_substeps, one by one).
    split: u32,
}

impl Pair {
    fn new(path: &Path, raw_inputs: bool) -> Pair {
        Pair {
            ctrl: instance(ModelKind::Controller, path, raw_inputs),
            robot: instance(ModelKind::Robot, path, false),
            t: 0.0,
            raw_inputs,
            split: 1,
        }
    }

    fn inputs(&self) -> Vec<&'static str> {
        if self.raw_inputs {
            raw::NAMES.to_vec()
        } else {
            STATE_IN.to_vec()
        }
    }

    /// `steps` control periods; `each` sees every row.
    fn run(&mut self, steps: usize, mut each: impl FnMut(Row)) {
        let ins: Vec<(u32, u32)> = self
            .inputs()
            .iter()
            .map(|n| (vr(ROBOT, n), vr(CONTROLLER, n)))
            .collect();
        let outs: Vec<u32> = OUT.iter().map(|n| vr(CONTROLLER, n)).collect();
        let plant: Vec<u32> = ["x", "y", "theta", "wheel_speed_R", "wheel_speed_L"]
            .iter()
            .map(|n| vr(ROBOT, n))
            .collect();
        let taus = [vr(ROBOT, "tau_R"), vr(ROBOT, "tau_L")];
        for _ in 0..steps {
            for (from, to) in &ins {
                let v = self.robot.get_real(*from).unwrap();
                self.ctrl.set_real(*to, v).unwrap();
            }
            let mut y = [0.0; OUT.len()];
            for (k, o) in outs.iter().enumerate() {
                y[k] = self.ctrl.get_real(*o).unwrap();
            }
            let mut p = [0.0; 5];
            for (k, v) in plant.iter().enumerate() {
                p[k] = self.robot.get_real(*v).unwrap();
            }
            self.robot.set_real(taus[0], y[0]).unwrap();
            self.robot.set_real(taus[1], y[1]).unwrap();
            each((self.t, p, y));
            self.ctrl.do_step(self.t, H).unwrap();
            for _ in 0..self.split {
                let t = self.robot.time().unwrap();
                self.robot.do_step(t, H / f64::from(self.split)).unwrap();
            }
            // The controller's clock: the plant's sums (the same bits as the native one).
            self.t = self.ctrl.time().unwrap();
        }
    }
}

/// Every row equals the native sample of its instant, bit for bit: the time, the plant's
/// pose and wheel speeds, the torques, and the estimate once it is ready.
fn assert_rows_are_native(rows: &[Row], native: &[Sample]) {
    assert_eq!(rows.len(), native.len());
    let estimated = native.iter().any(|s| s.estimate.is_some());
    let mut ready = 0;
    for (k, ((t, p, y), s)) in rows.iter().zip(native).enumerate() {
        let expected = [
            s.pose.x_m,
            s.pose.y_m,
            s.pose.theta_rad,
            s.wheel_speed_rad_s[0],
            s.wheel_speed_rad_s[1],
        ];
        assert_eq!(t.to_bits(), s.t_s.to_bits(), "t at step {k}");
        assert_eq!(
            p.map(f64::to_bits),
            expected.map(f64::to_bits),
            "plant at {t}"
        );
        assert_eq!(
            [y[0], y[1]].map(f64::to_bits),
            [s.torque_nm[0], s.torque_nm[1]].map(f64::to_bits),
            "torque at {t}"
        );
        // The law runs once the estimate is ready (at once without an estimator).
        assert_eq!(
            y[2] == 1.0,
            s.estimate.is_some() || !estimated,
            "ready at {t}"
        );
        if let Some(e) = &s.estimate {
            ready += 1;
            let est = [e.pose.x_m, e.pose.y_m, e.pose.theta_rad, e.slip_m_s[0]];
            assert_eq!(
                [y[3], y[4], y[5], y[6], y[7]].map(f64::to_bits),
                [est[0], est[1], est[2], est[3], e.gyro_bias_rad_s].map(f64::to_bits),
                "estimate at {t}"
            );
        }
    }
    if estimated {
        assert!(
            ready > rows.len() / 2,
            "the estimate was compared ({ready} rows)"
        );
    }
}

#[test]
fn the_two_fmus_with_raw_sensors_reproduce_simulate_bit_for_bit() {
    let (path, sc) = short_sensing("pair", 3.0);
    let native = simulate(&sc, LawKind::Ch4).unwrap();
    assert_eq!(native.samples.len(), 3000);
    // The estimator waits for the first pose (10 ms late): zero torque until then.
    assert!(native.samples[0].estimate.is_none() && native.samples[20].estimate.is_some());
    let mut pair = Pair::new(&path, true);
    let mut rows = Vec::new();
    pair.run(sc.steps(), |r| rows.push(r));
    assert_rows_are_native(&rows, &native.samples);
    // The estimator ran: its slip and bias are not the exact sensors' zeros.
    assert!(rows.last().unwrap().2[7] != 0.0);
}

#[test]
fn a_robot_stepped_by_its_substeps_samples_at_the_control_instants_only() {
    // Four RK4 steps per control period, the robot stepped one at a time: its sensors
    // sample after every fourth, as the native loop's do. A 300 Hz gyro samples at the
    // first control instant after each k/300 s (not at the RK4 step after it).
    let (path, sc) = short_sensing_with(
        "substeps",
        1.0,
        "plant_substeps = 4\n[sensors.gyro]\nrate_hz = 300.0\n",
    );
    assert_eq!(sc.plant_substeps, 4);
    assert_eq!(sc.sensors.unwrap().gyro.unwrap().rate_hz, 300.0);
    let native = simulate(&sc, LawKind::Ch4).unwrap();
    let mut pair = Pair::new(&path, true);
    pair.split = 4;
    let mut rows = Vec::new();
    pair.run(sc.steps(), |r| rows.push(r));
    assert_rows_are_native(&rows, &native.samples);
    // A state saved mid-period restores its phase.
    let t = pair.robot.time().unwrap();
    pair.robot.do_step(t, H / 4.0).unwrap();
    let mid = pair.robot.save().unwrap();
    let mut other = instance(ModelKind::Robot, &path, false);
    other.restore(&mid.bytes).unwrap();
    for r in [&mut pair.robot, &mut other] {
        let t = r.time().unwrap();
        r.do_step(t, 3.0 * H / 4.0).unwrap();
    }
    assert_eq!(
        pair.robot.save().unwrap().bytes,
        other.save().unwrap().bytes
    );
}

#[test]
fn raw_inputs_without_sensor_models_are_the_exact_loop() {
    // The circle has no [sensors]: the robot's raw outputs are exact, the controller's
    // frames full, and raw inputs reproduce the state-input run (and the native one).
    let mut sc = Scenario::load(&circle_path()).unwrap();
    sc.duration_s = 2.0;
    let native = simulate(&sc, LawKind::Ch4).unwrap();
    for raw_inputs in [false, true] {
        let mut pair = Pair::new(&circle_path(), raw_inputs);
        let mut rows = Vec::new();
        pair.run(sc.steps(), |r| rows.push(r));
        assert_rows_are_native(&rows, &native.samples);
    }
}

#[test]
fn the_controller_alone_on_the_native_loops_readings_gives_its_torques() {
    let (path, sc) = short_sensing("alone", 2.0);
    // The native loop, recording what the robot's sensors last delivered at each instant.
    let mut plant = sc.plant();
    let mut sensors = sc.sensors();
    let mut controller = sc.controller(LawKind::Ch4, &sc.laws).unwrap();
    let mut latest = LatestSamples::default();
    let mut recorded = Vec::new();
    for _ in 0..sc.steps() {
        let truth = plant.measure();
        let frame = sensors.sample(&truth);
        latest.update(&frame);
        let step = controller.step(&frame, &sc.target.at(truth.t_s)).unwrap();
        recorded.push((raw::to_values(&latest, 0.0), step.torque_nm()));
        for _ in 0..sc.plant_substeps {
            plant.step(sc.plant_step_s(), &step.torque_nm());
        }
    }
    let mut ctrl = instance(ModelKind::Controller, &path, true);
    let ins: Vec<u32> = raw::NAMES.iter().map(|n| vr(CONTROLLER, n)).collect();
    let (tau_r, tau_l) = (vr(CONTROLLER, "tau_R"), vr(CONTROLLER, "tau_L"));
    let mut t = 0.0;
    for (k, (values, tau)) in recorded.iter().enumerate() {
        for (vr, v) in ins.iter().zip(values) {
            ctrl.set_real(*vr, *v).unwrap();
        }
        let got = [ctrl.get_real(tau_r).unwrap(), ctrl.get_real(tau_l).unwrap()];
        assert_eq!(
            got.map(f64::to_bits),
            [tau[0], tau[1]].map(f64::to_bits),
            "step {k}"
        );
        ctrl.do_step(t, H).unwrap();
        t += H;
    }
    assert!(recorded.iter().any(|(_, tau)| tau[0] != 0.0));
}

#[test]
fn a_state_saved_mid_run_reruns_the_rest_identically() {
    let (path, sc) = short_sensing("state", 1.0);
    let rest = sc.steps() - 500;
    let bits = |rows: &[Row]| -> Vec<Vec<u64>> {
        rows.iter()
            .map(|(t, p, y)| {
                let mut b = vec![t.to_bits()];
                b.extend(p.iter().chain(y).map(|v| v.to_bits()));
                b
            })
            .collect()
    };
    let mut pair = Pair::new(&path, true);
    pair.run(500, |_| {});
    let saved = (
        pair.t,
        pair.ctrl.save().unwrap(),
        pair.robot.save().unwrap(),
    );
    let mut first = Vec::new();
    pair.run(rest, |r| first.push(r));
    // The same instances rewound, then a fresh pair, from the saved bytes.
    let fresh = Pair::new(&path, true);
    for mut again in [pair, fresh] {
        again.ctrl.restore(&saved.1.bytes).unwrap();
        again.robot.restore(&saved.2.bytes).unwrap();
        again.t = saved.0;
        let mut rows = Vec::new();
        again.run(rest, |r| rows.push(r));
        assert_eq!(bits(&rows), bits(&first));
    }
    // The controller's state holds its estimator: tens of kilobytes, not the law's few.
    assert!(
        saved.1.bytes.len() > 20_000,
        "{} bytes",
        saved.1.bytes.len()
    );
}

#[test]
fn one_step_of_n_periods_is_n_steps_of_one_with_raw_inputs() {
    let (path, _) = short_sensing("n", 1.0);
    let mut a = Pair::new(&path, true);
    a.run(50, |_| {});
    let (ctrl, robot) = (a.ctrl.save().unwrap(), a.robot.save().unwrap());
    let mut b = Pair::new(&path, true);
    b.ctrl.restore(&ctrl.bytes).unwrap();
    b.robot.restore(&robot.bytes).unwrap();
    let t = a.ctrl.time().unwrap();
    a.ctrl.do_step(t, 25.0 * H).unwrap();
    a.robot.do_step(t, 25.0 * H).unwrap();
    let mut tb = t;
    for _ in 0..25 {
        b.ctrl.do_step(tb, H).unwrap();
        b.robot.do_step(tb, H).unwrap();
        tb += H;
    }
    assert_eq!(a.ctrl.save().unwrap().bytes, b.ctrl.save().unwrap().bytes);
    assert_eq!(a.robot.save().unwrap().bytes, b.robot.save().unwrap().bytes);
}

#[test]
fn bad_raw_inputs_are_refused_and_change_nothing() {
    let (path, _) = short_sensing("bad", 1.0);
    let mut pair = Pair::new(&path, true);
    pair.run(30, |_| {});
    let pose_t = vr(CONTROLLER, "pose_t");
    let gyro = vr(CONTROLLER, "gyro_yaw_rate");
    let tau = vr(CONTROLLER, "tau_R");
    let before = (
        pair.ctrl.get_real(pose_t).unwrap(),
        pair.ctrl.get_real(tau).unwrap(),
    );
    for bad in [f64::NAN, f64::INFINITY] {
        let e = pair.ctrl.set_real(gyro, bad).unwrap_err();
        assert_eq!(e.status, Status::Error);
        assert!(e.message.contains("`gyro_yaw_rate`") && e.message.contains("not finite"));
    }
    // A pose stamped after the controller's time cannot have been measured yet.
    let now = pair.ctrl.time().unwrap();
    let e = pair.ctrl.set_real(pose_t, now + 0.5).unwrap_err();
    assert_eq!(e.status, Status::Error);
    assert!(
        e.message.contains("`pose_t`") && e.message.contains("stamped in the future"),
        "{}",
        e.message
    );
    assert_eq!(
        (
            pair.ctrl.get_real(pose_t).unwrap(),
            pair.ctrl.get_real(tau).unwrap()
        ),
        before
    );
    pair.run(5, |_| {});
}

#[test]
fn model_exchange_refuses_sensor_models_clearly() {
    let (path, _) = short_sensing("me", 1.0);
    let mut inst = Instance::new(
        ModelKind::Robot,
        (FmiVersion::Fmi2, Interface::ModelExchange),
        None,
        None,
        Logger::new(Callback::None, "me", false),
    );
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization(None).unwrap();
    inst.set_string(vr(ROBOT, "scenario"), path.to_str().unwrap())
        .unwrap();
    let e = inst.exit_initialization().unwrap_err();
    assert!(e.message.contains("[sensors]") && e.message.contains("co-simulation"));
}

#[test]
fn a_control_step_with_raw_sensors_allocates_nothing() {
    let (path, sc) = short_sensing("alloc", 1.0);
    let mut pair = Pair::new(&path, true);
    // Past the start (the estimator's first pose) and through a few late poses.
    pair.run(100, |_| {});
    let ins: Vec<(u32, u32)> = raw::NAMES
        .iter()
        .map(|n| (vr(ROBOT, n), vr(CONTROLLER, n)))
        .collect();
    let outs: Vec<u32> = OUT.iter().map(|n| vr(CONTROLLER, n)).collect();
    let taus = [vr(ROBOT, "tau_R"), vr(ROBOT, "tau_L")];
    let (c, r) = (&mut pair.ctrl, &mut pair.robot);
    let mut t = pair.t;
    let before = allocations();
    let mut last = 0.0;
    for _ in 0..sc.steps() - 100 {
        for (from, to) in &ins {
            let v = r.get_real(*from).unwrap();
            c.set_real(*to, v).unwrap();
        }
        for o in &outs {
            last = c.get_real(*o).unwrap();
        }
        let (a, b) = (c.get_real(outs[0]).unwrap(), c.get_real(outs[1]).unwrap());
        r.set_real(taus[0], a).unwrap();
        r.set_real(taus[1], b).unwrap();
        c.do_step(t, H).unwrap();
        r.do_step(t, H).unwrap();
        t += H;
        // Several periods in one step copy into the spare controller, not a new one.
        c.do_step(t, 2.0 * H).unwrap();
        r.do_step(t, 2.0 * H).unwrap();
        t += 2.0 * H;
    }
    let n = allocations() - before;
    std::hint::black_box(last);
    assert_eq!(
        n,
        0,
        "{n} allocations in {} control steps",
        sc.steps() - 100
    );
}

/// An instance as an importer makes one from an unzipped FMU: `resources` its resources folder,
/// `name` the `scenario` parameter (a name in it).
fn instance_in(kind: ModelKind, resources: &Path, name: &str) -> Instance {
    let mut inst = Instance::new(
        kind,
        (FmiVersion::Fmi2, Interface::CoSimulation),
        Some(resources.to_path_buf()),
        None,
        Logger::new(Callback::None, "test", false),
    );
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization(None).unwrap();
    let table_vr = match kind {
        ModelKind::Controller => vr(CONTROLLER, "scenario"),
        ModelKind::Robot => vr(ROBOT, "scenario"),
    };
    inst.set_string(table_vr, name).unwrap();
    inst.exit_initialization().unwrap();
    inst
}

#[test]
fn the_fmus_follow_a_target_file_from_their_resources() {
    use wmr::fmi::scenario::{SHIPPED, SHIPPED_PATHS, bake, baked};
    // The resources folder as `wmr fmu` packs it: every shipped scenario and target file.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fmu-resources-waypoints");
    let _ = std::fs::remove_dir_all(&dir);
    for (name, text) in SHIPPED.iter().chain(SHIPPED_PATHS) {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    let sc =
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/waypoints.toml"))
            .unwrap();
    let native = simulate(&sc, LawKind::Ch4).unwrap();
    let mut pair = Pair {
        ctrl: instance_in(ModelKind::Controller, &dir, "waypoints.toml"),
        robot: instance_in(ModelKind::Robot, &dir, "waypoints.toml"),
        t: 0.0,
        raw_inputs: false,
        split: 1,
    };
    let mut rows = Vec::new();
    pair.run(2000, |r| rows.push(r));
    assert_rows_are_native(&rows, &native.samples[..2000]);
    // Baked (`wmr fmu --scenario scenarios/waypoints.toml`): the file packed beside
    // default.toml, which names it there; loaded back it is the same target.
    let bake_dir = dir.join("baked");
    let (text, file) = bake(&sc).unwrap();
    let (name, bytes) = file.unwrap();
    std::fs::create_dir_all(bake_dir.join(&name).parent().unwrap()).unwrap();
    std::fs::write(bake_dir.join(&name), bytes).unwrap();
    std::fs::write(bake_dir.join("default.toml"), text).unwrap();
    let back = baked(Some(&bake_dir)).unwrap().unwrap();
    for t in [0.0, 7.3, 33.3, 59.9] {
        assert_eq!(back.target.at(t), sc.target.at(t), "t = {t}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
