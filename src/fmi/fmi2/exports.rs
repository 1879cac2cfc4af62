//! The FMI 2.0 API (co-simulation and model exchange), `extern "C"`, each function a thin
//! shell over [`crate::fmi::instance::Instance`] run through `crate::fmi::guard::call`.
//! Every `unsafe` here relies on the FMI safety contract written in `crate::fmi::guard`.
// Each function is the FMI standard's of its name, documented there (and its shell's
// behaviour in docs/fmu.md): no doc comment of its own.
#![allow(missing_docs)]
#![allow(non_snake_case, non_upper_case_globals, clippy::missing_safety_doc)]

use std::ffi::c_char;

use super::types::*;
use crate::fmi::guard::{c_str, call, call_free, slice, slice_mut};
use crate::fmi::identity::{FmiVersion, Interface};
use crate::fmi::instance::{Call, Callback, Fail, Instance, Status};
use crate::fmi::shared::{self, get_each, get_strings, set_each, unsupported_fns};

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
    // SAFETY: `categories` is NULL or nCategories strings (FMI contract, see guard).
    st(call(c, "fmi2SetDebugLogging", |i| unsafe {
        shared::set_debug_logging(i, loggingOn != fmi2False, categories, nCategories)
    }))
}

/// Returns NULL for a GUID of neither model, model exchange of the controller, an unknown
/// fmuType or missing callbacks.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null: the importer's callbacks struct (FMI contract).
    let f = unsafe { *functions };
    let callback = Callback::Fmi2 {
        logger: f.logger,
        env: f.componentEnvironment,
    };
    let (interface, refusal) = match fmuType {
        fmi2ModelExchange => (Interface::ModelExchange, None),
        fmi2CoSimulation => (Interface::CoSimulation, None),
        _ => (
            Interface::CoSimulation,
            Some("fmuType is neither fmi2ModelExchange nor fmi2CoSimulation"),
        ),
    };
    // SAFETY: the strings are NULL or NUL-terminated (FMI contract).
    unsafe {
        shared::instantiate(
            (FmiVersion::Fmi2, interface),
            instanceName,
            fmuGUID,
            fmuResourceLocation,
            callback,
            loggingOn != fmi2False,
            refusal,
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if !c.is_null() {
        // SAFETY: a non-null instance is one fmi2Instantiate made with Box::into_raw, freed
        // once (FMI contract).
        call_free((), || drop(unsafe { Box::from_raw(c as *mut Instance) }));
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    st(call(c, "fmi2SetupExperiment", |i| {
        i.setup_experiment(
            startTime,
            (stopTimeDefined != fmi2False).then_some(stopTime),
        )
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

/// Generates an array getter from its name, C type and fill (see [`shared::get_each`]).
///
/// `getter!(fmi2GetReal, fmi2Real, get_each(|i, r| i.get_real(r)));` expands to
/// ```text
/// #[unsafe(no_mangle)]
/// pub unsafe extern "C" fn fmi2GetReal(
///     c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real,
/// ) -> fmi2Status {
///     st(call(c, "fmi2GetReal", |i| {
///         let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
///         get_each(|i, r| i.get_real(r))(i, vr, value)
///     }))
/// }
/// ```
macro_rules! getter {
    ($name:ident, $t:ty, $fill:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> fmi2Status {
            st(call(c, stringify!($name), |i| {
                let (vr, value) =
                    // SAFETY: `vr` and `value` are NULL or nvr elements (FMI contract).
                    unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
                $fill(i, vr, value)
            }))
        }
    };
}

/// Generates an array setter from its name, C type and setter of one value (see
/// [`shared::set_each`]).
///
/// `setter!(fmi2SetReal, fmi2Real, |i, r, v| i.set_real(r, v));` expands to
/// ```text
/// #[unsafe(no_mangle)]
/// pub unsafe extern "C" fn fmi2SetReal(
///     c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real,
/// ) -> fmi2Status {
///     st(call(c, "fmi2SetReal", |i| {
///         let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
///         set_each(i, vr, value, |i, r, v| i.set_real(r, v))
///     }))
/// }
/// ```
macro_rules! setter {
    ($name:ident, $t:ty, $set:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> fmi2Status {
            st(call(c, stringify!($name), |i| {
                // SAFETY: `vr` and `value` are NULL or nvr elements (FMI contract).
                let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
                set_each(i, vr, value, $set)
            }))
        }
    };
}

getter!(fmi2GetReal, fmi2Real, get_each(|i, r| i.get_real(r)));
getter!(
    fmi2GetInteger,
    fmi2Integer,
    get_each(|i, r| i.get_integer(r))
);
getter!(
    fmi2GetBoolean,
    fmi2Boolean,
    // bool → int is 1 or 0, i.e. fmi2True or fmi2False.
    get_each(|i, r| i.get_boolean(r).map(fmi2Boolean::from))
);
getter!(fmi2GetString, fmi2String, get_strings);

setter!(fmi2SetReal, fmi2Real, |i, r, v| i.set_real(r, v));
setter!(fmi2SetInteger, fmi2Integer, |i, r, v| i.set_integer(r, v));
setter!(fmi2SetBoolean, fmi2Boolean, |i, r, v| {
    i.set_boolean(r, v != fmi2False)
});
setter!(fmi2SetString, fmi2String, |i, r, v| {
    // SAFETY: each string is NULL or NUL-terminated (FMI contract).
    i.set_string(r, unsafe { c_str(v, "value")? })
});

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the state pointer is NULL or this library's (FMI contract).
    st(call(c, "fmi2GetFMUstate", |i| unsafe {
        shared::get_state(i, FMUstate, "FMUstate")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    // SAFETY: the state pointer is NULL or this library's (FMI contract).
    st(call(c, "fmi2SetFMUstate", |i| unsafe {
        shared::set_state(i, FMUstate, "FMUstate")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the state pointer is NULL or this library's (FMI contract).
    st(call(c, "fmi2FreeFMUstate", |_| unsafe {
        shared::free_state(FMUstate)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: the state is NULL or this library's, `size` NULL or writable (FMI contract).
    st(call(c, "fmi2SerializedFMUstateSize", |_| unsafe {
        shared::state_size(FMUstate, size, "FMUstate")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: the state is NULL or this library's, the buffer `size` bytes (FMI contract).
    st(call(c, "fmi2SerializeFMUstate", |_| unsafe {
        shared::serialize_state(FMUstate, serializedState as *mut u8, size, "FMUstate")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the bytes are NULL or `size` long, the out pointer writable (FMI contract).
    st(call(c, "fmi2DeSerializeFMUstate", |i| unsafe {
        shared::deserialize_state(i, serializedState as *const u8, size, FMUstate, "FMUstate")
    }))
}

unsupported_fns!(fmi2Component => fmi2Status;
    fn fmi2GetDirectionalDerivative(
        _vUnknown_ref: *const fmi2ValueReference,
        _nUnknown: usize,
        _vKnown_ref: *const fmi2ValueReference,
        _nKnown: usize,
        _dvKnown: *const fmi2Real,
        _dvUnknown: *mut fmi2Real,
    );
    fn fmi2SetRealInputDerivatives(
        _vr: *const fmi2ValueReference,
        _nvr: usize,
        _order: *const fmi2Integer,
        _value: *const fmi2Real,
    );
    fn fmi2GetRealOutputDerivatives(
        _vr: *const fmi2ValueReference,
        _nvr: usize,
        _order: *const fmi2Integer,
        _value: *mut fmi2Real,
    );
);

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
    st(call(c, "fmi2GetStatus", |i| {
        i.require(Call::GetStatus)?;
        if value.is_null() || s != fmi2DoStepStatus {
            return Err(Fail {
                status: Status::Discard,
                message: format!("status kind {s} is not provided"),
            });
        }
        // SAFETY: non-null, the importer's writable variable.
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
        _ if i.require(Call::GetStatus).is_err() => i.require(Call::GetStatus),
        (fmi2LastSuccessfulTime, Some(t)) if !value.is_null() => {
            // SAFETY: non-null, the importer's writable variable.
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
    st(call(c, "fmi2GetBooleanStatus", |i| {
        i.require(Call::GetStatus)?;
        if s == fmi2Terminated && !value.is_null() {
            // SAFETY: non-null, the importer's writable variable.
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

// Model exchange (WmrRobot only; a co-simulation instance refuses these through the call
// table).

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    st(call(c, "fmi2EnterEventMode", |i| i.enter_event_mode()))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    eventInfo: *mut fmi2EventInfo,
) -> fmi2Status {
    st(call(c, "fmi2NewDiscreteStates", |i| {
        if eventInfo.is_null() {
            return Err(Fail::error("eventInfo is NULL"));
        }
        let info = i.update_discrete_states()?;
        // SAFETY: non-null, the importer's writable struct (FMI contract).
        unsafe {
            *eventInfo = fmi2EventInfo {
                newDiscreteStatesNeeded: fmi2False,
                terminateSimulation: fmi2False,
                nominalsOfContinuousStatesChanged: fmi2False,
                valuesOfContinuousStatesChanged: fmi2False,
                nextEventTimeDefined: fmi2Boolean::from(info.next_event_time.is_some()),
                nextEventTime: info.next_event_time.unwrap_or(0.0),
            }
        };
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    st(call(c, "fmi2EnterContinuousTimeMode", |i| {
        i.enter_continuous_time_mode()
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    st(call(c, "fmi2CompletedIntegratorStep", |i| {
        i.completed_integrator_step()?;
        // SAFETY: each out pointer is NULL or the importer's writable variable.
        unsafe {
            for p in [enterEventMode, terminateSimulation] {
                if !p.is_null() {
                    *p = fmi2False;
                }
            }
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    st(call(c, "fmi2SetTime", |i| i.set_time(time)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    st(call(c, "fmi2SetContinuousStates", |i| {
        // SAFETY: NULL or nx elements (FMI contract).
        i.set_continuous_states(unsafe { slice(x, nx, "x")? })
    }))
}

/// Generates a model-exchange array getter from its name and the instance's fill.
///
/// `me_getter!(fmi2GetDerivatives, derivatives, get_derivatives);` expands to
/// ```text
/// #[unsafe(no_mangle)]
/// pub unsafe extern "C" fn fmi2GetDerivatives(
///     c: fmi2Component, derivatives: *mut fmi2Real, n: usize,
/// ) -> fmi2Status {
///     st(call(c, "fmi2GetDerivatives", |i| {
///         i.get_derivatives(unsafe { slice_mut(derivatives, n, "derivatives")? })
///     }))
/// }
/// ```
macro_rules! me_getter {
    ($name:ident, $arg:ident, $fill:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi2Component,
            $arg: *mut fmi2Real,
            n: usize,
        ) -> fmi2Status {
            st(call(c, stringify!($name), |i| {
                // SAFETY: NULL or n writable elements (FMI contract).
                i.$fill(unsafe { slice_mut($arg, n, stringify!($arg))? })
            }))
        }
    };
}

me_getter!(fmi2GetDerivatives, derivatives, get_derivatives);
me_getter!(
    fmi2GetEventIndicators,
    eventIndicators,
    get_event_indicators
);
me_getter!(fmi2GetContinuousStates, x, get_continuous_states);
me_getter!(fmi2GetNominalsOfContinuousStates, x_nominal, get_nominals);
