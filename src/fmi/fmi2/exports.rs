//! The FMI 2.0 co-simulation API, `extern "C"`, each function a thin shell over
//! [`Instance`](crate::fmi::instance::Instance) run through [`guard::call`].
#![allow(non_snake_case, non_upper_case_globals, clippy::missing_safety_doc)]

use std::ffi::{CString, c_char};

use super::types::*;
use crate::fmi::guard::{c_str, call, call_free, slice, slice_mut};
use crate::fmi::identity::{FmiVersion, model_of};
use crate::fmi::instance::{Callback, Fail, Instance, Logger, SavedState, Status};

fn st(s: Status) -> fmi2Status {
    s as fmi2Status
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    st(call(c, "fmi2SetDebugLogging", |inst| {
        let cats = unsafe { slice(categories, nCategories, "categories")? };
        let mut names = Vec::with_capacity(cats.len());
        for p in cats {
            let name = unsafe { c_str(*p, "category")? };
            if !crate::fmi::instance::log::CATEGORIES
                .iter()
                .any(|(c, _)| *c == name)
            {
                return Err(Fail::error(format!("unknown log category `{name}`")));
            }
            names.push(name.to_string());
        }
        inst.logger.on = loggingOn != fmi2False;
        inst.logger.categories = names;
        Ok(())
    }))
}

/// Returns NULL for a GUID of neither model, a model-exchange request or missing callbacks.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    call_free(std::ptr::null_mut(), || {
        let callbacks = if functions.is_null() {
            None
        } else {
            Some(unsafe { *functions })
        };
        let name = unsafe { c_str(instanceName, "instanceName") }
            .map(str::to_string)
            .unwrap_or_default();
        let logger = Logger {
            callback: match callbacks {
                Some(f) => Callback::Fmi2 {
                    logger: f.logger,
                    env: f.componentEnvironment,
                },
                None => Callback::None,
            },
            instance_name: CString::new(name.clone()).unwrap_or_default(),
            on: loggingOn != fmi2False,
            categories: Vec::new(),
        };
        let refuse = |msg: String| {
            logger.log(
                Status::Error,
                "logStatusError",
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        if callbacks.is_none() {
            return std::ptr::null_mut();
        }
        if name.is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        if fmuType != fmi2CoSimulation {
            return refuse("only co-simulation is supported".into());
        }
        let guid = match unsafe { c_str(fmuGUID, "fmuGUID") } {
            Ok(g) => g,
            Err(f) => return refuse(f.message),
        };
        let Some(kind) = model_of(guid, FmiVersion::Fmi2) else {
            return refuse(format!(
                "GUID {guid} is not that of WmrController or WmrRobot (FMI 2.0) of this binary"
            ));
        };
        let inst = Box::new(Instance::new(kind, logger));
        inst.log_event(&format!("instantiated {} (FMI 2.0)", kind.name()));
        Box::into_raw(inst) as fmi2Component
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if !c.is_null() {
        call_free((), || drop(unsafe { Box::from_raw(c as *mut Instance) }));
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: fmi2Real,
) -> fmi2Status {
    st(call(c, "fmi2SetupExperiment", |i| {
        i.setup_experiment(startTime)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    st(call(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization(None)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    st(call(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization()
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    st(call(c, "fmi2Terminate", |i| i.terminate()))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    st(call(c, "fmi2Reset", |i| {
        i.reset();
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    st(call(c, "fmi2GetReal", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        for (r, v) in vr.iter().zip(value) {
            *v = i.get_real(*r)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    st(call(c, "fmi2GetInteger", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        for (r, v) in vr.iter().zip(value) {
            *v = i.get_integer(*r)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    st(call(c, "fmi2GetBoolean", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        for (r, v) in vr.iter().zip(value) {
            *v = if i.get_boolean(*r)? {
                fmi2True
            } else {
                fmi2False
            };
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    st(call(c, "fmi2GetString", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        i.strings.clear();
        for r in vr {
            let s = i.get_string(*r)?;
            i.strings.push(CString::new(s).unwrap_or_default());
        }
        for (s, v) in i.strings.iter().zip(value) {
            *v = s.as_ptr();
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    st(call(c, "fmi2SetReal", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        for (r, v) in vr.iter().zip(value) {
            i.set_real(*r, *v)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    st(call(c, "fmi2SetInteger", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        for (r, v) in vr.iter().zip(value) {
            i.set_integer(*r, *v)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    st(call(c, "fmi2SetBoolean", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        for (r, v) in vr.iter().zip(value) {
            i.set_boolean(*r, *v != fmi2False)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    st(call(c, "fmi2SetString", |i| {
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        for (r, v) in vr.iter().zip(value) {
            let s = unsafe { c_str(*v, "value")? };
            i.set_string(*r, s)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    st(call(c, "fmi2GetFMUstate", |i| {
        if FMUstate.is_null() {
            return Err(Fail::error("FMUstate is NULL"));
        }
        let saved = i.save()?;
        let slot = unsafe { &mut *FMUstate };
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(saved)) as fmi2FMUstate;
        } else {
            // Reuse the importer's state object (FMI 2.0 §2.1.8).
            unsafe { *(*slot as *mut SavedState) = saved };
        }
        i.log_event("FMU state saved");
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    st(call(c, "fmi2SetFMUstate", |i| {
        if FMUstate.is_null() {
            return Err(Fail::error("FMUstate is NULL"));
        }
        let saved = unsafe { &*(FMUstate as *const SavedState) };
        i.restore(&saved.bytes)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    st(call(c, "fmi2FreeFMUstate", |_| {
        if FMUstate.is_null() {
            return Err(Fail::error("FMUstate is NULL"));
        }
        let p = unsafe { &mut *FMUstate };
        if !p.is_null() {
            drop(unsafe { Box::from_raw(*p as *mut SavedState) });
            *p = std::ptr::null_mut();
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    st(call(c, "fmi2SerializedFMUstateSize", |_| {
        if FMUstate.is_null() || size.is_null() {
            return Err(Fail::error("FMUstate or size is NULL"));
        }
        unsafe { *size = (*(FMUstate as *const SavedState)).bytes.len() };
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    st(call(c, "fmi2SerializeFMUstate", |_| {
        if FMUstate.is_null() {
            return Err(Fail::error("FMUstate is NULL"));
        }
        let bytes = unsafe { &(*(FMUstate as *const SavedState)).bytes };
        if size < bytes.len() {
            return Err(Fail::error(format!(
                "buffer of {size} bytes, the state needs {}",
                bytes.len()
            )));
        }
        let out = unsafe { slice_mut(serializedState as *mut u8, bytes.len(), "serializedState")? };
        out.copy_from_slice(bytes);
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    st(call(c, "fmi2DeSerializeFMUstate", |i| {
        if FMUstate.is_null() {
            return Err(Fail::error("FMUstate is NULL"));
        }
        let bytes = unsafe { slice(serializedState as *const u8, size, "serializedState")? };
        // Check it restores (header, model, lengths) before handing it out.
        let mut probe = Instance::new(
            i.model.kind(),
            Logger {
                callback: Callback::None,
                instance_name: CString::default(),
                on: false,
                categories: Vec::new(),
            },
        );
        probe.restore(bytes)?;
        let saved = SavedState {
            kind: i.model.kind(),
            bytes: bytes.to_vec(),
        };
        unsafe { *FMUstate = Box::into_raw(Box::new(saved)) as fmi2FMUstate };
        Ok(())
    }))
}

fn unsupported(function: &'static str) -> impl FnOnce(&mut Instance) -> Result<(), Fail> {
    move |_| {
        Err(Fail::error(format!(
            "{function} is not supported (not declared in modelDescription.xml)"
        )))
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    st(call(
        c,
        "fmi2GetDirectionalDerivative",
        unsupported("fmi2GetDirectionalDerivative"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    st(call(
        c,
        "fmi2SetRealInputDerivatives",
        unsupported("fmi2SetRealInputDerivatives"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    st(call(
        c,
        "fmi2GetRealOutputDerivatives",
        unsupported("fmi2GetRealOutputDerivatives"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    st(call(c, "fmi2DoStep", |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    st(call(c, "fmi2CancelStep", |_| {
        Err(Fail::error(
            "fmi2CancelStep: doStep never returns pending, there is nothing to cancel",
        ))
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    st(call(c, "fmi2GetStatus", |_| {
        if value.is_null() || s != fmi2DoStepStatus {
            return Err(Fail {
                status: Status::Discard,
                message: format!("status kind {s} is not provided"),
            });
        }
        unsafe { *value = fmi2OK };
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    st(call(c, "fmi2GetRealStatus", |i| match (s, i.time()) {
        (fmi2LastSuccessfulTime, Some(t)) if !value.is_null() => {
            unsafe { *value = t };
            Ok(())
        }
        _ => Err(Fail {
            status: Status::Discard,
            message: format!("real status kind {s} is not available"),
        }),
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    st(call(c, "fmi2GetIntegerStatus", |_| {
        Err(Fail {
            status: Status::Discard,
            message: format!("integer status kind {s} is not provided"),
        })
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    st(call(c, "fmi2GetBooleanStatus", |_| {
        if s == fmi2Terminated && !value.is_null() {
            unsafe { *value = fmi2False };
            return Ok(());
        }
        Err(Fail {
            status: Status::Discard,
            message: format!("boolean status kind {s} is not provided"),
        })
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    st(call(c, "fmi2GetStringStatus", |_| {
        Err(Fail {
            status: Status::Discard,
            message: format!("string status kind {s} is not provided"),
        })
    }))
}
