//! The FMI 3.0 co-simulation API (and the common functions), `extern "C"`, each a thin shell
//! over [`Instance`](crate::fmi::instance::Instance) run through [`guard::call`].
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{CString, c_char};

use super::types::*;
use crate::fmi::guard::{c_str, call, call_free, slice, slice_mut};
use crate::fmi::identity::{FmiVersion, model_of};
use crate::fmi::instance::{Callback, Fail, Instance, Logger, SavedState, Status};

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

fn no_such(type_name: &str, vr: &[u32]) -> Result<(), Fail> {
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
    st(call(instance, "fmi3SetDebugLogging", |inst| {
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
        inst.logger.on = loggingOn;
        inst.logger.categories = names;
        Ok(())
    }))
}

/// Model exchange is not provided: NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    _instanceEnvironment: fmi3InstanceEnvironment,
    _logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    std::ptr::null_mut()
}

/// Returns NULL for a token of neither model or an empty name.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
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
    call_free(std::ptr::null_mut(), || {
        let name = unsafe { c_str(instanceName, "instanceName") }
            .map(str::to_string)
            .unwrap_or_default();
        let logger = Logger {
            callback: Callback::Fmi3 {
                log: logMessage,
                env: instanceEnvironment,
            },
            instance_name: CString::new(name.clone()).unwrap_or_default(),
            on: loggingOn,
            categories: Vec::new(),
        };
        let refuse = |msg: String| {
            logger.log(
                Status::Error,
                "logStatusError",
                &format!("fmi3InstantiateCoSimulation: {msg}"),
            );
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        if eventModeUsed {
            return refuse("event mode is not provided (hasEventMode=false)".into());
        }
        let token = match unsafe { c_str(instantiationToken, "instantiationToken") } {
            Ok(t) => t,
            Err(f) => return refuse(f.message),
        };
        let Some(kind) = model_of(token, FmiVersion::Fmi3) else {
            return refuse(format!(
                "instantiation token {token} is not that of WmrController or WmrRobot (FMI 3.0) of this binary"
            ));
        };
        let inst = Box::new(Instance::new(kind, logger));
        inst.log_event(&format!("instantiated {} (FMI 3.0)", kind.name()));
        Box::into_raw(inst) as fmi3Instance
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    if !instance.is_null() {
        call_free((), || {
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
    _stopTimeDefined: fmi3Boolean,
    _stopTime: fmi3Float64,
) -> fmi3Status {
    st(call(instance, "fmi3EnterInitializationMode", |i| {
        i.enter_initialization(Some(startTime))
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    st(call(instance, "fmi3ExitInitializationMode", |i| {
        i.exit_initialization()
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
    st(call(instance, "fmi3EnterEventMode", |_| {
        Err(Fail::error(
            "event mode is not provided (hasEventMode=false)",
        ))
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

/// VR 0 is the independent variable `time`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3GetFloat64", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        let out = unsafe { slice_mut(values, nValues, "values")? };
        for (r, v) in vr.iter().zip(out) {
            *v = if *r == 0 {
                i.time()
                    .unwrap_or(crate::fmi::instance::with_slot!(&i.model, s => s.start_time))
            } else {
                i.get_real(*r)?
            };
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3SetFloat64", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        let vals = unsafe { slice(values, nValues, "values")? };
        for (r, v) in vr.iter().zip(vals) {
            if *r == 0 {
                return Err(Fail::error("`time` (VR 0) cannot be set"));
            }
            i.set_real(*r, *v)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3GetInt32", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        let out = unsafe { slice_mut(values, nValues, "values")? };
        for (r, v) in vr.iter().zip(out) {
            *v = i.get_integer(*r)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt32(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3SetInt32", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        let vals = unsafe { slice(values, nValues, "values")? };
        for (r, v) in vr.iter().zip(vals) {
            i.set_integer(*r, *v)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3GetBoolean", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        let out = unsafe { slice_mut(values, nValues, "values")? };
        for (r, v) in vr.iter().zip(out) {
            *v = i.get_boolean(*r)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3SetBoolean", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        // Read as bytes: a C caller may pass any byte, which is not a valid Rust bool.
        let vals = unsafe { slice(values as *const u8, nValues, "values")? };
        for (r, v) in vr.iter().zip(vals) {
            i.set_boolean(*r, *v != 0)?;
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetString(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3String,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3GetString", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        let out = unsafe { slice_mut(values, nValues, "values")? };
        i.strings.clear();
        for r in vr {
            let s = i.get_string(*r)?;
            i.strings.push(CString::new(s).unwrap_or_default());
        }
        for (s, v) in i.strings.iter().zip(out) {
            *v = s.as_ptr();
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetString(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3String,
    nValues: usize,
) -> fmi3Status {
    st(call(instance, "fmi3SetString", |i| {
        counts(nValueReferences, nValues)?;
        let vr = unsafe { slice(valueReferences, nValueReferences, "valueReferences")? };
        let vals = unsafe { slice(values, nValues, "values")? };
        for (r, v) in vr.iter().zip(vals) {
            let s = unsafe { c_str(*v, "value")? };
            i.set_string(*r, s)?;
        }
        Ok(())
    }))
}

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
            st(call(instance, stringify!($get), |_| {
                no_such($name, unsafe {
                    slice(valueReferences, nValueReferences, "valueReferences")?
                })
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
            st(call(instance, stringify!($set), |_| {
                no_such($name, unsafe {
                    slice(valueReferences, nValueReferences, "valueReferences")?
                })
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
no_variables_of!(fmi3GetInt64, fmi3SetInt64, fmi3Int64, "Int64");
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
    st(call(instance, "fmi3GetBinary", |_| {
        no_such("Binary", unsafe {
            slice(valueReferences, nValueReferences, "valueReferences")?
        })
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
    st(call(instance, "fmi3SetBinary", |_| {
        no_such("Binary", unsafe {
            slice(valueReferences, nValueReferences, "valueReferences")?
        })
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _values: *mut fmi3Clock,
) -> fmi3Status {
    st(call(instance, "fmi3GetClock", |_| {
        no_such("Clock", unsafe {
            slice(valueReferences, nValueReferences, "valueReferences")?
        })
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _values: *const fmi3Clock,
) -> fmi3Status {
    st(call(instance, "fmi3SetClock", |_| {
        no_such("Clock", unsafe {
            slice(valueReferences, nValueReferences, "valueReferences")?
        })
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
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    instance: fmi3Instance,
    _valueReference: fmi3ValueReference,
    _nDependencies: *mut usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetNumberOfVariableDependencies",
        unsupported("fmi3GetNumberOfVariableDependencies"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    instance: fmi3Instance,
    _dependent: fmi3ValueReference,
    _elementIndicesOfDependent: *mut usize,
    _independents: *mut fmi3ValueReference,
    _elementIndicesOfIndependents: *mut usize,
    _dependencyKinds: *mut fmi3DependencyKind,
    _nDependencies: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetVariableDependencies",
        unsupported("fmi3GetVariableDependencies"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    st(call(instance, "fmi3GetFMUState", |i| {
        if FMUState.is_null() {
            return Err(Fail::error("FMUState is NULL"));
        }
        let saved = i.save()?;
        let slot = unsafe { &mut *FMUState };
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(saved)) as fmi3FMUState;
        } else {
            unsafe { *(*slot as *mut SavedState) = saved };
        }
        i.log_event("FMU state saved");
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
) -> fmi3Status {
    st(call(instance, "fmi3SetFMUState", |i| {
        if FMUState.is_null() {
            return Err(Fail::error("FMUState is NULL"));
        }
        let saved = unsafe { &*(FMUState as *const SavedState) };
        i.restore(&saved.bytes)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    st(call(instance, "fmi3FreeFMUState", |_| {
        if FMUState.is_null() {
            return Err(Fail::error("FMUState is NULL"));
        }
        let p = unsafe { &mut *FMUState };
        if !p.is_null() {
            drop(unsafe { Box::from_raw(*p as *mut SavedState) });
            *p = std::ptr::null_mut();
        }
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    st(call(instance, "fmi3SerializedFMUStateSize", |_| {
        if FMUState.is_null() || size.is_null() {
            return Err(Fail::error("FMUState or size is NULL"));
        }
        unsafe { *size = (*(FMUState as *const SavedState)).bytes.len() };
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    st(call(instance, "fmi3SerializeFMUState", |_| {
        if FMUState.is_null() {
            return Err(Fail::error("FMUState is NULL"));
        }
        let bytes = unsafe { &(*(FMUState as *const SavedState)).bytes };
        if size < bytes.len() {
            return Err(Fail::error(format!(
                "buffer of {size} bytes, the state needs {}",
                bytes.len()
            )));
        }
        let out = unsafe { slice_mut(serializedState, bytes.len(), "serializedState")? };
        out.copy_from_slice(bytes);
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    st(call(instance, "fmi3DeserializeFMUState", |i| {
        if FMUState.is_null() {
            return Err(Fail::error("FMUState is NULL"));
        }
        let bytes = unsafe { slice(serializedState, size, "serializedState")? };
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
        unsafe { *FMUState = Box::into_raw(Box::new(saved)) as fmi3FMUState };
        Ok(())
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    instance: fmi3Instance,
    _unknowns: *const fmi3ValueReference,
    _nUnknowns: usize,
    _knowns: *const fmi3ValueReference,
    _nKnowns: usize,
    _seed: *const fmi3Float64,
    _nSeed: usize,
    _sensitivity: *mut fmi3Float64,
    _nSensitivity: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetDirectionalDerivative",
        unsupported("fmi3GetDirectionalDerivative"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    instance: fmi3Instance,
    _unknowns: *const fmi3ValueReference,
    _nUnknowns: usize,
    _knowns: *const fmi3ValueReference,
    _nKnowns: usize,
    _seed: *const fmi3Float64,
    _nSeed: usize,
    _sensitivity: *mut fmi3Float64,
    _nSensitivity: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetAdjointDerivative",
        unsupported("fmi3GetAdjointDerivative"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    st(call(
        instance,
        "fmi3EnterConfigurationMode",
        unsupported("fmi3EnterConfigurationMode"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    st(call(
        instance,
        "fmi3ExitConfigurationMode",
        unsupported("fmi3ExitConfigurationMode"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetIntervalDecimal(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _intervals: *mut fmi3Float64,
    _qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetIntervalDecimal",
        unsupported("fmi3GetIntervalDecimal"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetIntervalFraction(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _counters: *mut fmi3UInt64,
    _resolutions: *mut fmi3UInt64,
    _qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetIntervalFraction",
        unsupported("fmi3GetIntervalFraction"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetShiftDecimal(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _shifts: *mut fmi3Float64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetShiftDecimal",
        unsupported("fmi3GetShiftDecimal"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetShiftFraction(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _counters: *mut fmi3UInt64,
    _resolutions: *mut fmi3UInt64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetShiftFraction",
        unsupported("fmi3GetShiftFraction"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetIntervalDecimal(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _intervals: *const fmi3Float64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3SetIntervalDecimal",
        unsupported("fmi3SetIntervalDecimal"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetIntervalFraction(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _counters: *const fmi3UInt64,
    _resolutions: *const fmi3UInt64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3SetIntervalFraction",
        unsupported("fmi3SetIntervalFraction"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetShiftDecimal(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _shifts: *const fmi3Float64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3SetShiftDecimal",
        unsupported("fmi3SetShiftDecimal"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetShiftFraction(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _counters: *const fmi3UInt64,
    _resolutions: *const fmi3UInt64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3SetShiftFraction",
        unsupported("fmi3SetShiftFraction"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
    st(call(
        instance,
        "fmi3EvaluateDiscreteStates",
        unsupported("fmi3EvaluateDiscreteStates"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    _discreteStatesNeedUpdate: *mut fmi3Boolean,
    _terminateSimulation: *mut fmi3Boolean,
    _nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    _valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    _nextEventTimeDefined: *mut fmi3Boolean,
    _nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3UpdateDiscreteStates",
        unsupported("fmi3UpdateDiscreteStates (no event mode)"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
    st(call(
        instance,
        "fmi3EnterStepMode",
        unsupported("fmi3EnterStepMode (no event mode)"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    instance: fmi3Instance,
    _valueReferences: *const fmi3ValueReference,
    _nValueReferences: usize,
    _orders: *const fmi3Int32,
    _values: *mut fmi3Float64,
    _nValues: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetOutputDerivatives",
        unsupported("fmi3GetOutputDerivatives"),
    ))
}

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

// Model exchange and scheduled execution are not declared in modelDescription.xml; their
// functions exist because importers load the whole API, and they refuse.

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

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ActivateModelPartition(
    instance: fmi3Instance,
    _clockReference: fmi3ValueReference,
    _activationTime: fmi3Float64,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3ActivateModelPartition",
        unsupported("fmi3ActivateModelPartition"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
    st(call(
        instance,
        "fmi3EnterContinuousTimeMode",
        unsupported("fmi3EnterContinuousTimeMode"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    _enterEventMode: *mut fmi3Boolean,
    _terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3CompletedIntegratorStep",
        unsupported("fmi3CompletedIntegratorStep"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, _time: fmi3Float64) -> fmi3Status {
    st(call(instance, "fmi3SetTime", unsupported("fmi3SetTime")))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    _continuousStates: *const fmi3Float64,
    _nContinuousStates: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3SetContinuousStates",
        unsupported("fmi3SetContinuousStates"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    instance: fmi3Instance,
    _derivatives: *mut fmi3Float64,
    _nContinuousStates: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetContinuousStateDerivatives",
        unsupported("fmi3GetContinuousStateDerivatives"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: fmi3Instance,
    _eventIndicators: *mut fmi3Float64,
    _nEventIndicators: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetEventIndicators",
        unsupported("fmi3GetEventIndicators"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    instance: fmi3Instance,
    _continuousStates: *mut fmi3Float64,
    _nContinuousStates: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetContinuousStates",
        unsupported("fmi3GetContinuousStates"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    instance: fmi3Instance,
    _nominals: *mut fmi3Float64,
    _nContinuousStates: usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetNominalsOfContinuousStates",
        unsupported("fmi3GetNominalsOfContinuousStates"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: fmi3Instance,
    _nEventIndicators: *mut usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetNumberOfEventIndicators",
        unsupported("fmi3GetNumberOfEventIndicators"),
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    instance: fmi3Instance,
    _nContinuousStates: *mut usize,
) -> fmi3Status {
    st(call(
        instance,
        "fmi3GetNumberOfContinuousStates",
        unsupported("fmi3GetNumberOfContinuousStates"),
    ))
}
