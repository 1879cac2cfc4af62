//! The bodies the FMI 2.0 and FMI 3.0 exports share: the `extern "C"` functions in `fmi2/`
//! and `fmi3/` keep their own signatures and names and call these with their arguments.
//! `what` is the version's spelling of the state argument in messages (`FMUstate`,
//! `FMUState`).

use std::ffi::{CString, c_char, c_void};
use std::path::PathBuf;

use super::guard::{c_str, call_free, slice, slice_mut};
use super::identity::{FmiVersion, Interface, model_of};
use super::instance::{AnyModel, Callback, Fail, Instance, Logger, ModelKind, SavedState, Status};

/// Generates `extern "C"` functions that only refuse, each from its name and its arguments
/// after the instance (ignored); an optional `=> " (why)"` adds to the name in the message.
///
/// `unsupported_fns!(fmi3Instance => fmi3Status; fn fmi3SetTime(_time: fmi3Float64);)`
/// expands to
/// ```text
/// #[unsafe(no_mangle)]
/// pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, _time: fmi3Float64) -> fmi3Status {
///     call(instance, "fmi3SetTime", unsupported("fmi3SetTime")) as fmi3Status
/// }
/// ```
#[cfg(feature = "fmi")]
macro_rules! unsupported_fns {
    ($instance:ty => $status:ty; $(fn $name:ident($($arg:ident: $t:ty),* $(,)?) $(=> $why:literal)?;)*) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: $instance, $($arg: $t),*) -> $status {
            $crate::fmi::guard::call(
                instance,
                stringify!($name),
                $crate::fmi::shared::unsupported(concat!(stringify!($name) $(, $why)?)),
            ) as $status
        }
    )*};
}
#[cfg(feature = "fmi")]
pub(crate) use unsupported_fns;

/// The `resources` folder from FMI 2.0's `fmuResourceLocation` (a `file:` URI, RFC 3986,
/// percent-encoded) or FMI 3.0's `resourcePath` (a path); `None` for NULL or another scheme.
pub(crate) fn resource_dir(version: FmiVersion, location: &str) -> Option<PathBuf> {
    match version {
        FmiVersion::Fmi3 => Some(PathBuf::from(location)),
        FmiVersion::Fmi2 => {
            let rest = location.strip_prefix("file:")?;
            // file:///p, file://localhost/p and file:/p
            let path = match rest.strip_prefix("//") {
                Some(auth) => &auth[auth.find('/')?..],
                None => rest,
            };
            Some(PathBuf::from(percent_decode(path)?))
        }
    }
}

fn percent_decode(s: &str) -> Option<String> {
    let mut out = Vec::with_capacity(s.len());
    let mut bytes = s.bytes();
    while let Some(b) = bytes.next() {
        if b == b'%' {
            let hex = [bytes.next()?, bytes.next()?];
            out.push(u8::from_str_radix(std::str::from_utf8(&hex).ok()?, 16).ok()?);
        } else {
            out.push(b);
        }
    }
    String::from_utf8(out).ok()
}

/// `fmi2Instantiate` / `fmi3InstantiateCoSimulation` / `fmi3InstantiateModelExchange` once
/// the version's own arguments are read: a new instance of the model `token` names (a GUID
/// in 2.0) for `interface`, or NULL with the reason logged through `callback` (model
/// exchange is the robot's only). `refusal` is why the version's own arguments are refused,
/// if they are (checked after the name, before the token).
///
/// # Safety
/// As [`c_str`], for `instance_name`, `token` and `resources` (which may be NULL).
pub(crate) unsafe fn instantiate(
    (version, interface): (FmiVersion, Interface),
    instance_name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    callback: Callback,
    logging_on: bool,
    refusal: Option<&str>,
) -> *mut c_void {
    let (function, token_arg, token_noun) = match (version, interface) {
        (FmiVersion::Fmi2, _) => ("fmi2Instantiate", "fmuGUID", "GUID"),
        (FmiVersion::Fmi3, Interface::CoSimulation) => (
            "fmi3InstantiateCoSimulation",
            "instantiationToken",
            "instantiation token",
        ),
        (FmiVersion::Fmi3, Interface::ModelExchange) => (
            "fmi3InstantiateModelExchange",
            "instantiationToken",
            "instantiation token",
        ),
    };
    call_free(std::ptr::null_mut(), || {
        // SAFETY: NULL or NUL-terminated (FMI contract), as for `token` and `resources`.
        let name = unsafe { c_str(instance_name, "instanceName") }.unwrap_or_default();
        let logger = Logger::new(callback, name, logging_on);
        let refuse = |msg: &str| {
            logger.log(
                Status::Error,
                "logStatusError",
                &format!("{function}: {msg}"),
            );
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return refuse("instanceName is NULL or empty");
        }
        if let Some(why) = refusal {
            return refuse(why);
        }
        // SAFETY: as for the name.
        let token = match unsafe { c_str(token, token_arg) } {
            Ok(t) => t,
            Err(f) => return refuse(&f.message),
        };
        let Some(kind) = model_of(token, version) else {
            return refuse(&format!(
                "{token_noun} {token} is not that of WmrController or WmrRobot (FMI {}) of this binary",
                version.name()
            ));
        };
        if interface == Interface::ModelExchange && kind != ModelKind::Robot {
            return refuse(&format!(
                "{} is co-simulation only (model exchange is WmrRobot's)",
                kind.name()
            ));
        }
        // SAFETY: as for the name; NULL means "no resources".
        let resources = unsafe { c_str(resources, "resource location") }
            .ok()
            .and_then(|l| resource_dir(version, l));
        let baked = match crate::fmi::scenario::baked(resources.as_deref()) {
            Ok(b) => b,
            Err(e) => return refuse(&format!("the FMU's baked scenario: {e}")),
        };
        let inst = Box::new(Instance::new(
            kind,
            (version, interface),
            resources,
            baked,
            logger,
        ));
        inst.log_event(&format!(
            "instantiated {} (FMI {}, {})",
            kind.name(),
            version.name(),
            interface.name()
        ));
        Box::into_raw(inst) as *mut c_void
    })
}

pub(crate) fn unsupported(
    function: &'static str,
) -> impl FnOnce(&mut Instance) -> Result<(), Fail> {
    move |_| {
        Err(Fail::error(format!(
            "{function} is not supported (not declared in modelDescription.xml)"
        )))
    }
}

/// `fmiXSetDebugLogging`: every category must be one of
/// [`CATEGORIES`](crate::fmi::instance::log::CATEGORIES).
///
/// # Safety
/// As [`slice()`] and [`c_str`].
pub(crate) unsafe fn set_debug_logging(
    inst: &mut Instance,
    on: bool,
    categories: *const *const c_char,
    n_categories: usize,
) -> Result<(), Fail> {
    // SAFETY: NULL or n_categories strings (FMI contract).
    let cats = unsafe { slice(categories, n_categories, "categories")? };
    let mut names = Vec::with_capacity(cats.len());
    for p in cats {
        // SAFETY: each is NULL or NUL-terminated.
        let name = unsafe { c_str(*p, "category")? };
        if !crate::fmi::instance::log::CATEGORIES
            .iter()
            .any(|(c, _)| *c == name)
        {
            return Err(Fail::error(format!("unknown log category `{name}`")));
        }
        names.push(name.to_string());
    }
    inst.logger.on = on;
    inst.logger.categories = names;
    Ok(())
}

/// A getter's fill from a getter of one value: `out[k] = get(inst, vr[k])`, stopping at the
/// first failure.
pub(crate) fn get_each<T>(
    mut get: impl FnMut(&mut Instance, u32) -> Result<T, Fail>,
) -> impl FnOnce(&mut Instance, &[u32], &mut [T]) -> Result<(), Fail> {
    move |inst, vr, out| {
        for (r, v) in vr.iter().zip(out) {
            *v = get(inst, *r)?;
        }
        Ok(())
    }
}

/// The string getter's fill: the strings live in `inst.strings` until the next call.
pub(crate) fn get_strings(
    inst: &mut Instance,
    vr: &[u32],
    out: &mut [*const c_char],
) -> Result<(), Fail> {
    inst.strings.clear();
    for r in vr {
        let s = inst.get_string(*r)?;
        inst.strings.push(CString::new(s).unwrap_or_default());
    }
    for (s, v) in inst.strings.iter().zip(out) {
        *v = s.as_ptr();
    }
    Ok(())
}

/// `set(inst, vr[k], values[k])` in order, stopping at the first failure.
pub(crate) fn set_each<T: Copy>(
    inst: &mut Instance,
    vr: &[u32],
    values: &[T],
    mut set: impl FnMut(&mut Instance, u32, T) -> Result<(), Fail>,
) -> Result<(), Fail> {
    for (r, v) in vr.iter().zip(values) {
        set(inst, *r, *v)?;
    }
    Ok(())
}

/// `fmiXGetFMUState`: a new state object, or the importer's one overwritten.
///
/// # Safety
/// `state` is NULL or points to NULL or to a state this library handed out.
pub(crate) unsafe fn get_state(
    inst: &mut Instance,
    state: *mut *mut c_void,
    what: &str,
) -> Result<(), Fail> {
    if state.is_null() {
        return Err(Fail::error(format!("{what} is NULL")));
    }
    let saved = inst.save()?;
    // SAFETY: non-null, and the importer's variable for the state pointer is writable.
    let slot = unsafe { &mut *state };
    if slot.is_null() {
        *slot = Box::into_raw(Box::new(saved)) as *mut c_void;
    } else {
        // Reuse the importer's state object (FMI 2.0 §2.1.8).
        // SAFETY: a non-null state is one this library handed out (FMI contract).
        unsafe { *(*slot as *mut SavedState) = saved };
    }
    inst.log_event("FMU state saved");
    Ok(())
}

/// `fmiXSetFMUState`.
///
/// # Safety
/// `state` is NULL or a state this library handed out.
pub(crate) unsafe fn set_state(
    inst: &mut Instance,
    state: *mut c_void,
    what: &str,
) -> Result<(), Fail> {
    if state.is_null() {
        return Err(Fail::error(format!("{what} is NULL")));
    }
    // SAFETY: a non-null state is one this library handed out and has not freed.
    let saved = unsafe { &*(state as *const SavedState) };
    inst.restore(&saved.bytes)
}

/// `fmiXFreeFMUState`: frees the state and sets the importer's pointer to NULL. A NULL
/// pointer, or a pointer to NULL, is ignored (FMI 2.0.4 §2.1.8, FMI 3.0.2 §2.2.6.4).
///
/// # Safety
/// As [`get_state`].
pub(crate) unsafe fn free_state(state: *mut *mut c_void) -> Result<(), Fail> {
    if state.is_null() {
        return Ok(());
    }
    // SAFETY: non-null: the importer's writable variable holding a state pointer.
    let p = unsafe { &mut *state };
    if !p.is_null() {
        // SAFETY: a state this library handed out with Box::into_raw and not freed yet.
        drop(unsafe { Box::from_raw(*p as *mut SavedState) });
        *p = std::ptr::null_mut();
    }
    Ok(())
}

/// `fmiXSerializedFMUStateSize`.
///
/// # Safety
/// As [`set_state`]; `size` is NULL or writable.
pub(crate) unsafe fn state_size(
    state: *mut c_void,
    size: *mut usize,
    what: &str,
) -> Result<(), Fail> {
    if state.is_null() || size.is_null() {
        return Err(Fail::error(format!("{what} or size is NULL")));
    }
    // SAFETY: both non-null; the state is one this library handed out, `size` writable.
    unsafe { *size = (*(state as *const SavedState)).bytes.len() };
    Ok(())
}

/// `fmiXSerializeFMUState`: the state's bytes into the importer's buffer of `size` bytes.
///
/// # Safety
/// As [`set_state`]; `out` is NULL or `size` writable bytes.
pub(crate) unsafe fn serialize_state(
    state: *mut c_void,
    out: *mut u8,
    size: usize,
    what: &str,
) -> Result<(), Fail> {
    if state.is_null() {
        return Err(Fail::error(format!("{what} is NULL")));
    }
    // SAFETY: a non-null state this library handed out.
    let bytes = unsafe { &(*(state as *const SavedState)).bytes };
    if size < bytes.len() {
        return Err(Fail::error(format!(
            "buffer of {size} bytes, the state needs {}",
            bytes.len()
        )));
    }
    // SAFETY: `out` holds `size` ≥ bytes.len() writable bytes (FMI contract).
    let out = unsafe { slice_mut(out, bytes.len(), "serializedState")? };
    out.copy_from_slice(bytes);
    Ok(())
}

/// `fmiXDeserializeFMUState`: a new state object from `size` bytes, once they restore.
///
/// # Safety
/// `state` is NULL or writable; `bytes` is NULL or `size` readable bytes.
pub(crate) unsafe fn deserialize_state(
    inst: &mut Instance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
    what: &str,
) -> Result<(), Fail> {
    if state.is_null() {
        return Err(Fail::error(format!("{what} is NULL")));
    }
    // SAFETY: NULL or `size` readable bytes (FMI contract).
    let bytes = unsafe { slice(bytes, size, "serializedState")? };
    // Check it restores (header, model, lengths) before handing it out.
    AnyModel::deserialize(inst.model.kind(), bytes)?;
    let saved = SavedState {
        bytes: bytes.to_vec(),
    };
    // SAFETY: non-null and writable (checked above, FMI contract).
    unsafe { *state = Box::into_raw(Box::new(saved)) as *mut c_void };
    Ok(())
}
