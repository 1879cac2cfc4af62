//! Speed of the FMU face: a controller step through the FMI C ABI (set the 8 measurement
//! inputs, get the 6 outputs, doStep one control period) against the bare law's step on the
//! same recorded inputs; then, with raw sensors (realistic-sensing, `inputs` = raw_sensors:
//! set the 11 raw inputs, get the 6 outputs, doStep), against the bare core controller
//! (estimator and law) on the same recorded frames. Printed, never asserted. Run:
//! `cargo bench --bench fmu`.

use std::ffi::{CString, c_char, c_void};
use std::hint::black_box;
use std::time::Instant;

use wmr::config::Scenario;
use wmr::fmi::fmi2::exports as f2;
use wmr::fmi::fmi2::types as t2;
use wmr::fmi::fmi3::exports as f3;
use wmr::fmi::identity::{FmiVersion, token};
use wmr::fmi::instance::ModelKind;
use wmr::fmi::scenario::builtin;
use wmr::fmi::variables::{CONTROLLER, raw};
use wmr::laws::{ControlInput, Law, LawKind};
use wmr::model::TargetState;
use wmr::sensors::{LatestSamples, SensorFrame};
use wmr::sim::record_inputs;

/// The measurement inputs, in the order of [`measurement`]'s values, and the outputs.
const MEAS: [&str; 8] = [
    "wheel_angle_R",
    "wheel_angle_L",
    "wheel_speed_R",
    "wheel_speed_L",
    "yaw_rate",
    "x",
    "y",
    "theta",
];
const OUT: [&str; 6] = ["tau_R", "tau_L", "e1", "e2", "s1", "s2"];

/// A WmrController value reference, looked up by name in its variable table.
fn vr(name: &str) -> u32 {
    CONTROLLER
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("WmrController has no variable `{name}`"))
        .vr
}

fn main() {
    let scenario = builtin();
    let quick = !std::env::args().any(|a| a == "--bench");
    let repeats = if quick { 1 } else { 7 };
    let steps = if quick { 2000 } else { scenario.steps() };
    println!(
        "{:<9} {:>12} {:>14} {:>14} {:>14} {:>14}",
        "law", "bare ns/step", "FMI 2.0 ns", "overhead ns", "FMI 3.0 ns", "overhead ns"
    );
    for (code, law) in LawKind::ALL.into_iter().enumerate() {
        let inputs = record_inputs(builtin(), law, steps).unwrap();
        let bare = median(repeats, || {
            let mut c = scenario.build_law(law).unwrap();
            let start = Instant::now();
            for input in &inputs {
                black_box(c.step(black_box(input)));
            }
            start.elapsed().as_nanos() as f64 / inputs.len() as f64
        });
        // SAFETY: the FMU functions are this crate's own exports, linked in; the runs pass them
        // the pointers and lengths of live buffers only.
        let v2 = median(repeats, || unsafe { fmi2_run(code as i32, &inputs) });
        // SAFETY: as above.
        let v3 = median(repeats, || unsafe { fmi3_run(code as i32, &inputs) });
        println!(
            "{:<9} {:>12.0} {:>14.0} {:>14.0} {:>14.0} {:>14.0}",
            law.name(),
            bare,
            v2,
            v2 - bare,
            v3,
            v3 - bare
        );
    }
    sensing_rows(repeats, if quick { 2000 } else { 60_000 });
}

/// One instant of the native loop with sensors: the frame and target the controller was
/// given, and the latest readings as an FMU's raw inputs hold them.
struct Recorded {
    frame: SensorFrame,
    target: TargetState,
    raw: [f64; raw::COUNT],
}

fn record_sensing(sc: &Scenario, law: LawKind, steps: usize) -> Vec<Recorded> {
    let mut plant = sc.plant();
    let mut sensors = sc.sensors();
    let mut controller = sc.controller(law, &sc.laws).unwrap();
    let mut latest = LatestSamples::default();
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let truth = plant.measure();
        let frame = sensors.sample(&truth);
        latest.update(&frame);
        let target = sc.target.at(truth.t_s);
        let tau = controller.step(&frame, &target).unwrap().torque_nm();
        out.push(Recorded {
            frame,
            target,
            raw: raw::to_values(&latest, 0.0),
        });
        for _ in 0..sc.plant_substeps {
            plant.step(sc.plant_step_s(), &tau);
        }
    }
    out
}

/// The raw-sensor rows: realistic-sensing with each law.
fn sensing_rows(repeats: usize, steps: usize) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/realistic-sensing.toml");
    let sc = Scenario::load(&path).unwrap();
    println!(
        "raw sensors (realistic-sensing, estimator inside; {} instants):",
        steps
    );
    println!(
        "{:<9} {:>12} {:>14} {:>14}",
        "law", "bare ns/step", "FMI 2.0 ns", "overhead ns"
    );
    for (code, law) in LawKind::ALL.into_iter().enumerate() {
        let recorded = record_sensing(&sc, law, steps);
        let bare = median(repeats, || {
            let mut c = sc.controller(law, &sc.laws).unwrap();
            let start = Instant::now();
            for r in &recorded {
                let _ = black_box(c.step(black_box(&r.frame), &r.target));
            }
            start.elapsed().as_nanos() as f64 / recorded.len() as f64
        });
        // SAFETY: as in the state-input bench: own exports, live buffers only.
        let v2 = median(repeats, || unsafe {
            fmi2_raw_run(code as i32, &path, &recorded)
        });
        println!(
            "{:<9} {:>12.0} {:>14.0} {:>14.0}",
            law.name(),
            bare,
            v2,
            v2 - bare
        );
    }
}

/// ns per control step with raw sensor inputs through the FMI 2.0 functions.
unsafe fn fmi2_raw_run(law: i32, scenario: &std::path::Path, recorded: &[Recorded]) -> f64 {
    let raw_vrs = raw::NAMES.map(vr);
    let out_vrs = OUT.map(vr);
    let (law_vr, inputs_vr, scenario_vr) = (vr("law"), vr("inputs"), vr("scenario"));
    let name = CString::new("bench-raw").unwrap();
    let guid = CString::new(token(ModelKind::Controller, FmiVersion::Fmi2)).unwrap();
    let path = CString::new(scenario.to_str().unwrap()).unwrap();
    let callbacks = t2::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // SAFETY: the instance is created, used and freed here; every pointer passed is to a live
    // CString, array or callback struct of this frame, and `c` is checked before use.
    unsafe {
        let c = f2::fmi2Instantiate(
            name.as_ptr(),
            t2::fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        f2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        let p = path.as_ptr();
        assert_eq!(f2::fmi2SetString(c, &scenario_vr, 1, &p), 0);
        f2::fmi2SetInteger(c, &law_vr, 1, &law);
        f2::fmi2SetInteger(c, &inputs_vr, 1, &1);
        f2::fmi2EnterInitializationMode(c);
        assert_eq!(f2::fmi2ExitInitializationMode(c), 0);
        let h = 0.001;
        let mut out = [0.0; 6];
        let mut t = 0.0;
        let start = Instant::now();
        for r in recorded {
            f2::fmi2SetReal(c, raw_vrs.as_ptr(), raw::COUNT, r.raw.as_ptr());
            f2::fmi2GetReal(c, out_vrs.as_ptr(), 6, out.as_mut_ptr());
            black_box(&out);
            f2::fmi2DoStep(c, t, h, 1);
            t += h;
        }
        let ns = start.elapsed().as_nanos() as f64 / recorded.len() as f64;
        f2::fmi2FreeInstance(c);
        ns
    }
}

fn median(n: usize, mut f: impl FnMut() -> f64) -> f64 {
    let mut v: Vec<f64> = (0..n).map(|_| f()).collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn measurement(i: &ControlInput) -> [f64; 8] {
    let m = &i.measurement;
    [
        m.wheel_angle_rad[0],
        m.wheel_angle_rad[1],
        m.wheel_speed_rad_s[0],
        m.wheel_speed_rad_s[1],
        m.yaw_rate_rad_s,
        m.pose.x_m,
        m.pose.y_m,
        m.pose.theta_rad,
    ]
}

unsafe extern "C" fn quiet3(_: *mut c_void, _: u32, _: *const c_char, _: *const c_char) {}

/// ns per control step through the FMI 2.0 functions.
unsafe fn fmi2_run(law: i32, inputs: &[ControlInput]) -> f64 {
    let (meas_vrs, out_vrs, law_vr) = (MEAS.map(vr), OUT.map(vr), vr("law"));
    let name = CString::new("bench").unwrap();
    let guid = CString::new(token(ModelKind::Controller, FmiVersion::Fmi2)).unwrap();
    let callbacks = t2::fmi2CallbackFunctions {
        logger: None, // (a variadic Rust logger cannot be defined on stable)
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // SAFETY: the instance is created, used and freed here; every pointer passed is to a live
    // CString, array or callback struct of this frame, and `c` is checked before use.
    unsafe {
        let c = f2::fmi2Instantiate(
            name.as_ptr(),
            t2::fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        f2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        f2::fmi2SetInteger(c, &law_vr, 1, &law);
        f2::fmi2EnterInitializationMode(c);
        assert_eq!(f2::fmi2ExitInitializationMode(c), 0);
        let h = 0.001;
        let mut out = [0.0; 6];
        let mut t = 0.0;
        let start = Instant::now();
        for input in inputs {
            let u = measurement(input);
            f2::fmi2SetReal(c, meas_vrs.as_ptr(), 8, u.as_ptr());
            f2::fmi2GetReal(c, out_vrs.as_ptr(), 6, out.as_mut_ptr());
            black_box(&out);
            f2::fmi2DoStep(c, t, h, 1);
            t += h;
        }
        let ns = start.elapsed().as_nanos() as f64 / inputs.len() as f64;
        f2::fmi2FreeInstance(c);
        ns
    }
}

/// ns per control step through the FMI 3.0 functions.
unsafe fn fmi3_run(law: i32, inputs: &[ControlInput]) -> f64 {
    let (meas_vrs, out_vrs, law_vr) = (MEAS.map(vr), OUT.map(vr), vr("law"));
    let name = CString::new("bench").unwrap();
    let token = CString::new(token(ModelKind::Controller, FmiVersion::Fmi3)).unwrap();
    // SAFETY: the instance is created, used and freed here; every pointer passed is to a live
    // CString, array or callback struct of this frame, and `c` is checked before use.
    unsafe {
        let c = f3::fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(quiet3),
            None,
        );
        assert!(!c.is_null());
        // Enumerations are Int64 in FMI 3.0 (SetInt32 on one is refused: every law was ch4).
        let law64 = i64::from(law);
        assert_eq!(f3::fmi3SetInt64(c, &law_vr, 1, &law64, 1), 0);
        f3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0);
        assert_eq!(f3::fmi3ExitInitializationMode(c), 0);
        let h = 0.001;
        let mut out = [0.0; 6];
        let mut t = 0.0;
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        let start = Instant::now();
        for input in inputs {
            let u = measurement(input);
            f3::fmi3SetFloat64(c, meas_vrs.as_ptr(), 8, u.as_ptr(), 8);
            f3::fmi3GetFloat64(c, out_vrs.as_ptr(), 6, out.as_mut_ptr(), 6);
            black_box(&out);
            f3::fmi3DoStep(c, t, h, true, &mut ev, &mut term, &mut early, &mut last);
            t += h;
        }
        let ns = start.elapsed().as_nanos() as f64 / inputs.len() as f64;
        f3::fmi3FreeInstance(c);
        ns
    }
}
