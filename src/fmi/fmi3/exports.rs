//! The FMI 3.0 API (co-simulation, model exchange and the common functions), `extern "C"`,
//! each a thin shell over [`crate::fmi::instance::Instance`] run through
//! `crate::fmi::guard::call`. Every `unsafe` here relies on the FMI safety contract written in
//! `crate::fmi::guard`.
// Each function is the FMI standard's of its name, documented there (and its shell's
// behaviour in docs/fmu.md): no doc comment of its own.
#![allow(missing_docs)]
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::c_char;

use super::types::*;
use crate::fmi::guard::{c_str, call, call_free, slice, slice_mut};
use crate::fmi::identity::{FmiVersion, Interface};
use crate::fmi::instance::{Callback, Fail, Instance, Status, with_slot};
use crate::fmi::shared::{self, get_each, get_strings, set_each, unsupported_fns};

fn st(s: Status) -> fmi3Status {
    s as fmi3Status
}

fn counts(nvr: usize, n_values: usize) -> Result<(), Fail> {
    if nvr == n_values {
        Ok(())
    } else {
        Err(Fail::error(format!(
            "{nvr} value references but {n_values} values (all variables are scalars)"
        )))
    }
}

/// # Safety
/// As [`slice`].
unsafe fn no_such(
    type_name: &str,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
) -> Result<(), Fail> {
    // SAFETY: NULL or nValueReferences elements (FMI contract).
    let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
    match vr.first() {
        None => Ok(()),
        Some(r) => Err(Fail::error(format!(
            "unknown value reference {r}: this model has no {type_name} variables"
        ))),
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: `categories` is NULL or nCategories strings (FMI contract).
    st(call(instance, "fmi3SetDebugLogging", |i| unsafe {
        shared::set_debug_logging(i, loggingOn, categories, nCategories)
    }))
}

/// Returns NULL for a token of neither model, the controller's (co-simulation only) or an
/// empty name.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    let callback = Callback::Fmi3 {
        log: logMessage,
        env: instanceEnvironment,
    };
    // SAFETY: the strings are NULL or NUL-terminated (FMI contract).
    unsafe {
        shared::instantiate(
            (FmiVersion::Fmi3, Interface::ModelExchange),
            instanceName,
            instantiationToken,
            resourcePath,
            callback,
            loggingOn,
            None,
        )
    }
}

/// Returns NULL for a token of neither model or an empty name.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    _nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let callback = Callback::Fmi3 {
        log: logMessage,
        env: instanceEnvironment,
    };
    let refusal = eventModeUsed.then_some("event mode is not provided (hasEventMode=false)");
    // SAFETY: the strings are NULL or NUL-terminated (FMI contract).
    unsafe {
        shared::instantiate(
            (FmiVersion::Fmi3, Interface::CoSimulation),
            instanceName,
            instantiationToken,
            resourcePath,
            callback,
            loggingOn,
            refusal,
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    if !instance.is_null() {
        call_free((), || {
            // SAFETY: a non-null instance is one fmi3InstantiateCoSimulation made with
            // Box::into_raw, freed once (FMI contract).
            drop(unsafe { Box::from_raw(instance as *mut Instance) })
        });
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    _toleranceDefined: fmi3Boolean,
    _tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    st(call(instance, "fmi3EnterInitializationMode", |i| {
        i.enter_initialization(Some((startTime, stopTimeDefined.then_some(stopTime))))
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    st(call(instance, "fmi3ExitInitializationMode", |i| {
        i.exit_initialization()
    }))
}

/// Model exchange only: co-simulation has no event mode (hasEventMode=false).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
    st(call(instance, "fmi3EnterEventMode", |i| {
        i.enter_event_mode()
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    st(call(instance, "fmi3Terminate", |i| i.terminate()))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    st(call(instance, "fmi3Reset", |i| {
        i.reset();
        Ok(())
    }))
}

/// Generates an array getter from its name, C type and fill (see [`shared::get_each`]).
///
/// `getter!(fmi3GetInt32, fmi3Int32, get_each(|i, r| i.get_integer(r)));` expands to
/// ```text
/// #[unsafe(no_mangle)]
/// pub unsafe extern "C" fn fmi3GetInt32(
///     instance: fmi3Instance,
///     valueReferences: *const fmi3ValueReference,
///     nValueReferences: usize,
///     values: *mut fmi3Int32,
///     nValues: usize,
/// ) -> fmi3Status {
///     st(call(instance, "fmi3GetInt32", |i| {
///         counts(nValueReferences, nValues)?;
///         let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
///         let out = unsafe { slice_mut(values, nValues, "values")? };
///         get_each(|i, r| i.get_integer(r))(i, vr, out)
///     }))
/// }
/// ```
macro_rules! getter {
    ($name:ident, $t:ty, $fill:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut $t,
            nValues: usize,
        ) -> fmi3Status {
            st(call(instance, stringify!($name), |i| {
                counts(nValueReferences, nValues)?;
                // SAFETY: both arrays are NULL or as long as their counts (FMI contract).
                let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
                // SAFETY: as above.
                let out = unsafe { slice_mut(values, nValues, "values")? };
                $fill(i, vr, out)
            }))
        }
    };
}

/// Generates an array setter from its name, C type and setter of one value (see
/// [`shared::set_each`]); `$t as $raw` reads the values as `$raw` instead.
///
/// `setter!(fmi3SetInt32, fmi3Int32, |i, r, v| i.set_integer(r, v));` expands to
/// ```text
/// #[unsafe(no_mangle)]
/// pub unsafe extern "C" fn fmi3SetInt32(
///     instance: fmi3Instance,
///     valueReferences: *const fmi3ValueReference,
///     nValueReferences: usize,
///     values: *const fmi3Int32,
///     nValues: usize,
/// ) -> fmi3Status {
///     st(call(instance, "fmi3SetInt32", |i| {
///         counts(nValueReferences, nValues)?;
///         let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
///         let vals = unsafe { slice(values, nValues, "values")? };
///         set_each(i, vr, vals, |i, r, v| i.set_integer(r, v))
///     }))
/// }
/// ```
macro_rules! setter {
    ($name:ident, $t:ty $(as $raw:ty)?, $set:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const $t,
            nValues: usize,
        ) -> fmi3Status {
            st(call(instance, stringify!($name), |i| {
                counts(nValueReferences, nValues)?;
                // SAFETY: both arrays are NULL or as long as their counts (FMI contract).
                let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
                // SAFETY: as above.
                let vals = unsafe { slice(values $(as *const $raw)?, nValues, "values")? };
                set_each(i, vr, vals, $set)
            }))
        }
    };
}

// VR 0 is the independent variable `time`.
getter!(
    fmi3GetFloat64,
    fmi3Float64,
    get_each(|i, r| if r == 0 {
        Ok(i.time().unwrap_or(with_slot!(&i.model, s => s.start_time)))
    } else {
        i.get_real(r)
    })
);
getter!(fmi3GetInt32, fmi3Int32, get_each(|i, r| i.get_integer(r)));
// Enumerations are read and written as Int64 in FMI 3.0.
getter!(
    fmi3GetInt64,
    fmi3Int64,
    get_each(|i, r| i.get_enumeration(r))
);
getter!(
    fmi3GetBoolean,
    fmi3Boolean,
    get_each(|i, r| i.get_boolean(r))
);
getter!(fmi3GetString, fmi3String, get_strings);

setter!(fmi3SetFloat64, fmi3Float64, |i, r, v| if r == 0 {
    Err(Fail::error("`time` (VR 0) cannot be set"))
} else {
    i.set_real(r, v)
});
setter!(fmi3SetInt32, fmi3Int32, |i, r, v| i.set_integer(r, v));
setter!(fmi3SetInt64, fmi3Int64, |i, r, v| i.set_enumeration(r, v));
// Read as bytes: a C caller may pass any byte, which is not a valid Rust bool.
setter!(fmi3SetBoolean, fmi3Boolean as u8, |i, r, v| {
    i.set_boolean(r, v != 0)
});
setter!(fmi3SetString, fmi3String, |i, r, v| {
    // SAFETY: each string is NULL or NUL-terminated (FMI contract).
    i.set_string(r, unsafe { c_str(v, "value")? })
});

/// The types this model has no variables of: any value reference is unknown.
macro_rules! no_variables_of {
    ($get:ident, $set:ident, $t:ty, $name:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *mut $t,
            _nValues: usize,
        ) -> fmi3Status {
            // SAFETY: the VR array is NULL or nValueReferences long (FMI contract).
            st(call(instance, stringify!($get), |_| unsafe {
                no_such($name, valueReferences, nValueReferences)
            }))
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *const $t,
            _nValues: usize,
        ) -> fmi3Status {
            // SAFETY: as for the getter.
            st(call(instance, stringify!($set), |_| unsafe {
                no_such($name, valueReferences, nValueReferences)
            }))
        }
    };
}

no_variables_of!(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, "Float32");
no_variables_of!(fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8");
no_variables_of!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8");
no_variables_of!(fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16");
no_variables_of!(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, "UInt16");
no_variables_of!(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, "UInt32");
no_variables_of!(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, "UInt64");

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *mut usize,
    _values: *mut fmi3Binary,
    _nValues: usize,
) -> fmi3Status {
    // SAFETY: the VR array is NULL or nValueReferences long (FMI contract).
    st(call(instance, "fmi3GetBinary", |_| unsafe {
        no_such("Binary", valueReferences, nValueReferences)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *const usize,
    _values: *const fmi3Binary,
    _nValues: usize,
) -> fmi3Status {
    // SAFETY: the VR array is NULL or nValueReferences long (FMI contract).
    st(call(instance, "fmi3SetBinary", |_| unsafe {
        no_such("Binary", valueReferences, nValueReferences)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _values: *mut fmi3Clock,
) -> fmi3Status {
    // SAFETY: the VR array is NULL or nValueReferences long (FMI contract).
    st(call(instance, "fmi3GetClock", |_| unsafe {
        no_such("Clock", valueReferences, nValueReferences)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _values: *const fmi3Clock,
) -> fmi3Status {
    // SAFETY: the VR array is NULL or nValueReferences long (FMI contract).
    st(call(instance, "fmi3SetClock", |_| unsafe {
        no_such("Clock", valueReferences, nValueReferences)
    }))
}

unsupported_fns!(fmi3Instance => fmi3Status;
    fn fmi3GetNumberOfVariableDependencies(
        _valueReference: fmi3ValueReference,
        _nDependencies: *mut usize,
    );
    fn fmi3GetVariableDependencies(
        _dependent: fmi3ValueReference,
        _elementIndicesOfDependent: *mut usize,
        _independents: *mut fmi3ValueReference,
        _elementIndicesOfIndependents: *mut usize,
        _dependencyKinds: *mut fmi3DependencyKind,
        _nDependencies: usize,
    );
);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: the state pointer is NULL or this library's (FMI contract).
    st(call(instance, "fmi3GetFMUState", |i| unsafe {
        shared::get_state(i, FMUState, "FMUState")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
) -> fmi3Status {
    // SAFETY: the state pointer is NULL or this library's (FMI contract).
    st(call(instance, "fmi3SetFMUState", |i| unsafe {
        shared::set_state(i, FMUState, "FMUState")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: the state pointer is NULL or this library's (FMI contract).
    st(call(instance, "fmi3FreeFMUState", |_| unsafe {
        shared::free_state(FMUState)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: the state is NULL or this library's, `size` NULL or writable (FMI contract).
    st(call(instance, "fmi3SerializedFMUStateSize", |_| unsafe {
        shared::state_size(FMUState, size, "FMUState")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: the state is NULL or this library's, the buffer `size` bytes (FMI contract).
    st(call(instance, "fmi3SerializeFMUState", |_| unsafe {
        shared::serialize_state(FMUState, serializedState, size, "FMUState")
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: the bytes are NULL or `size` long, the out pointer writable (FMI contract).
    st(call(instance, "fmi3DeserializeFMUState", |i| unsafe {
        shared::deserialize_state(i, serializedState, size, FMUState, "FMUState")
    }))
}

unsupported_fns!(fmi3Instance => fmi3Status;
    fn fmi3GetDirectionalDerivative(
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize,
    );
    fn fmi3GetAdjointDerivative(
        _unknowns: *const fmi3ValueReference,
        _nUnknowns: usize,
        _knowns: *const fmi3ValueReference,
        _nKnowns: usize,
        _seed: *const fmi3Float64,
        _nSeed: usize,
        _sensitivity: *mut fmi3Float64,
        _nSensitivity: usize,
    );
    fn fmi3EnterConfigurationMode();
    fn fmi3ExitConfigurationMode();
    fn fmi3GetIntervalDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _intervals: *mut fmi3Float64,
        _qualifiers: *mut fmi3IntervalQualifier,
    );
    fn fmi3GetIntervalFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64,
        _qualifiers: *mut fmi3IntervalQualifier,
    );
    fn fmi3GetShiftDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _shifts: *mut fmi3Float64,
    );
    fn fmi3GetShiftFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *mut fmi3UInt64,
        _resolutions: *mut fmi3UInt64,
    );
    fn fmi3SetIntervalDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _intervals: *const fmi3Float64,
    );
    fn fmi3SetIntervalFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64,
    );
    fn fmi3SetShiftDecimal(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _shifts: *const fmi3Float64,
    );
    fn fmi3SetShiftFraction(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _counters: *const fmi3UInt64,
        _resolutions: *const fmi3UInt64,
    );
    fn fmi3EvaluateDiscreteStates();
    fn fmi3EnterStepMode() => " (no event mode)";
    fn fmi3GetOutputDerivatives(
        _valueReferences: *const fmi3ValueReference,
        _nValueReferences: usize,
        _orders: *const fmi3Int32,
        _values: *mut fmi3Float64,
        _nValues: usize,
    );
);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    st(call(instance, "fmi3DoStep", |i| {
        let r = i.do_step(currentCommunicationPoint, communicationStepSize);
        // SAFETY: each out pointer is NULL or the importer's writable variable.
        unsafe {
            for p in [eventHandlingNeeded, terminateSimulation, earlyReturn] {
                if !p.is_null() {
                    *p = false;
                }
            }
            if !lastSuccessfulTime.is_null() {
                *lastSuccessfulTime = i.time().unwrap_or(currentCommunicationPoint);
            }
        }
        r
    }))
}

// Scheduled execution is not declared in modelDescription.xml; its functions exist because
// importers load the whole API, and they refuse.

/// Scheduled execution is not provided: NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    _instanceEnvironment: fmi3InstanceEnvironment,
    _logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    std::ptr::null_mut()
}

unsupported_fns!(fmi3Instance => fmi3Status;
    fn fmi3ActivateModelPartition(
        _clockReference: fmi3ValueReference,
        _activationTime: fmi3Float64,
    );
);

// Model exchange (WmrRobot only; a co-simulation instance refuses these through the call
// table).

/// Writes `value` through an out pointer the importer passed; NULL is an error naming it.
///
/// # Safety
/// `p` is NULL or the importer's writable variable (FMI contract).
unsafe fn put<T>(p: *mut T, value: T, what: &str) -> Result<(), Fail> {
    if p.is_null() {
        return Err(Fail::error(format!("{what} is NULL")));
    }
    // SAFETY: non-null and writable (the caller's contract).
    unsafe { *p = value };
    Ok(())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    st(call(instance, "fmi3UpdateDiscreteStates", |i| {
        let info = i.update_discrete_states()?;
        // SAFETY: each is NULL or the importer's writable variable (FMI contract).
        unsafe {
            put(discreteStatesNeedUpdate, false, "discreteStatesNeedUpdate")?;
            put(terminateSimulation, false, "terminateSimulation")?;
            put(
                nominalsOfContinuousStatesChanged,
                false,
                "nominalsOfContinuousStatesChanged",
            )?;
            put(
                valuesOfContinuousStatesChanged,
                false,
                "valuesOfContinuousStatesChanged",
            )?;
            put(
                nextEventTimeDefined,
                info.next_event_time.is_some(),
                "nextEventTimeDefined",
            )?;
            put(
                nextEventTime,
                info.next_event_time.unwrap_or(0.0),
                "nextEventTime",
            )
        }
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
    st(call(instance, "fmi3EnterContinuousTimeMode", |i| {
        i.enter_continuous_time_mode()
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    st(call(instance, "fmi3CompletedIntegratorStep", |i| {
        i.completed_integrator_step()?;
        // SAFETY: each is NULL or the importer's writable variable (FMI contract).
        unsafe {
            put(enterEventMode, false, "enterEventMode")?;
            put(terminateSimulation, false, "terminateSimulation")
        }
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    st(call(instance, "fmi3SetTime", |i| i.set_time(time)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    st(call(instance, "fmi3SetContinuousStates", |i| {
        // SAFETY: NULL or nContinuousStates elements (FMI contract).
        i.set_continuous_states(unsafe {
            slice(continuousStates, nContinuousStates, "continuousStates")?
        })
    }))
}

/// Generates a model-exchange array getter from its name and the instance's fill.
///
/// `me_getter!(fmi3GetContinuousStates, continuousStates, get_continuous_states);` expands to
/// ```text
/// #[unsafe(no_mangle)]
/// pub unsafe extern "C" fn fmi3GetContinuousStates(
///     instance: fmi3Instance, continuousStates: *mut fmi3Float64, n: usize,
/// ) -> fmi3Status {
///     st(call(instance, "fmi3GetContinuousStates", |i| {
///         i.get_continuous_states(unsafe { slice_mut(continuousStates, n, "continuousStates")? })
///     }))
/// }
/// ```
macro_rules! me_getter {
    ($name:ident, $arg:ident, $fill:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            $arg: *mut fmi3Float64,
            n: usize,
        ) -> fmi3Status {
            st(call(instance, stringify!($name), |i| {
                // SAFETY: NULL or n writable elements (FMI contract).
                i.$fill(unsafe { slice_mut($arg, n, stringify!($arg))? })
            }))
        }
    };
}

me_getter!(
    fmi3GetContinuousStateDerivatives,
    derivatives,
    get_derivatives
);
me_getter!(
    fmi3GetEventIndicators,
    eventIndicators,
    get_event_indicators
);
me_getter!(
    fmi3GetContinuousStates,
    continuousStates,
    get_continuous_states
);
me_getter!(fmi3GetNominalsOfContinuousStates, nominals, get_nominals);

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: fmi3Instance,
    nEventIndicators: *mut usize,
) -> fmi3Status {
    st(call(instance, "fmi3GetNumberOfEventIndicators", |i| {
        let (_, n) = i.numbers()?;
        // SAFETY: NULL or the importer's writable variable (FMI contract).
        unsafe { put(nEventIndicators, n, "nEventIndicators") }
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    instance: fmi3Instance,
    nContinuousStates: *mut usize,
) -> fmi3Status {
    st(call(instance, "fmi3GetNumberOfContinuousStates", |i| {
        let (n, _) = i.numbers()?;
        // SAFETY: NULL or the importer's writable variable (FMI contract).
        unsafe { put(nContinuousStates, n, "nContinuousStates") }
    }))
}
