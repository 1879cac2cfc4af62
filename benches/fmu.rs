//! Speed of the FMU face: a controller step through the FMI C ABI (set the 8 measurement
//! inputs, get the 6 outputs, doStep one control period) against the bare law's step on the
//! same recorded inputs. Printed, never asserted. Run: `cargo bench --bench fmu`.

use std::ffi::{CString, c_char, c_void};
use std::hint::black_box;
use std::time::Instant;

use wmr::fmi::fmi2::exports as f2;
use wmr::fmi::fmi2::types as t2;
use wmr::fmi::fmi3::exports as f3;
use wmr::fmi::identity::{FmiVersion, token};
use wmr::fmi::instance::ModelKind;
use wmr::fmi::scenario::builtin;
use wmr::fmi::variables::CONTROLLER;
use wmr::laws::{ControlInput, Law, LawKind};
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
        let v2 = median(repeats, || unsafe { fmi2_run(code as i32, &inputs) });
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
        f3::fmi3SetInt32(c, &law_vr, 1, &law, 1);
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
