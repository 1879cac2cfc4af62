//! The C boundary and its safety contract, written once for every `extern "C"` function in
//! `fmi2/` and `fmi3/`.
//!
//! # The FMI safety contract
//! The importer promises (FMI 2.0.4 §2.1, FMI 3.0.2 §2.2): an instance pointer is NULL or
//! one that instantiate returned and freeInstance has not freed; calls on one instance are
//! not concurrent; every array argument with `n > 0` elements points to `n` valid elements;
//! strings are NUL-terminated; an FMU-state pointer is NULL or one this library handed out
//! and has not freed. Within that contract this module turns what can still go wrong into
//! an error status with a log line: NULL where a value is needed, a string that is not UTF-8,
//! and a panic, which is caught here (`panic = "unwind"`, see Cargo.toml) and never unwinds
//! into the importer. Its message goes to the importer's logger, not to stderr: a panic hook
//! keeps the default hook quiet while an FMI call runs.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Once;

use super::instance::{Fail, Instance, Status};

thread_local! {
    /// Set while this thread runs an FMI call: the hook then records instead of printing.
    static IN_CALL: Cell<bool> = const { Cell::new(false) };
    /// Where the last panic of an FMI call happened (file:line:column).
    static PANIC_AT: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs (once per process) a panic hook that, during an FMI call, records the panic's
/// location instead of printing it; outside FMI calls it defers to the previous hook.
fn quiet_panics() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_CALL.with(Cell::get) {
                let at = info.location().map(|l| l.to_string());
                PANIC_AT.with(|p| *p.borrow_mut() = at);
            } else {
                previous(info);
            }
        }));
    });
}

/// A panic caught at the C boundary: its message and, when the hook saw it, its location.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
struct Panicked {
    message: String,
}

/// Runs `body` with panics caught and kept off stderr.
fn caught<R>(body: impl FnOnce() -> R) -> Result<R, Panicked> {
    quiet_panics();
    let outer = IN_CALL.with(|c| c.replace(true));
    let outcome = catch_unwind(AssertUnwindSafe(body));
    IN_CALL.with(|c| c.set(outer));
    outcome.map_err(|payload| {
        let at = PANIC_AT.with(|p| p.borrow_mut().take());
        let message = match at {
            Some(at) => format!("{} (at {at})", panic_message(payload.as_ref())),
            None => panic_message(payload.as_ref()),
        };
        Panicked { message }
    })
}

pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `body` on the instance behind `c`; a null instance is an error.
pub(crate) fn call(
    c: *mut c_void,
    function: &str,
    body: impl FnOnce(&mut Instance) -> Result<(), Fail>,
) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a non-null instance pointer is one `instantiate` returned, not yet freed, and
    // not used by another thread meanwhile (the FMI contract above): a unique reference.
    let outcome = caught(|| body(unsafe { &mut *(c as *mut Instance) }));
    // SAFETY: as above; the reference `body` had has ended.
    let inst = unsafe { &mut *(c as *mut Instance) };
    match outcome {
        Ok(Ok(())) => Status::Ok,
        Ok(Err(fail)) => inst.report(function, &fail),
        Err(message) => {
            inst.poisoned = true;
            let fail = Fail::error(format!(
                "internal error (panic caught, instance now unusable until reset): {message}"
            ));
            inst.report(function, &fail)
        }
    }
}

/// A catch-all for calls without an instance (instantiate, free): a panic gives `fallback`.
pub(crate) fn call_free<R>(fallback: R, body: impl FnOnce() -> R) -> R {
    caught(body).unwrap_or(fallback)
}

/// A C string argument; NULL is an error naming the argument.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string (FMI contract).
pub(crate) unsafe fn c_str<'a>(p: *const c_char, what: &str) -> Result<&'a str, Fail> {
    if p.is_null() {
        return Err(Fail::error(format!("{what} is NULL")));
    }
    // SAFETY: non-null and NUL-terminated (the caller's contract).
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| Fail::error(format!("{what} is not UTF-8")))
}

/// The importer's arrays: `(vr, n)` and `(values, n)`; NULL with n > 0 is an error.
///
/// # Safety
/// Non-null pointers point to `n` elements (FMI contract).
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Fail> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Fail::error(format!("{what} is NULL with {n} elements")));
    }
    // SAFETY: non-null with n > 0 valid elements (the caller's contract).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As [`slice()`], for an output array.
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], Fail> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(Fail::error(format!("{what} is NULL with {n} elements")));
    }
    // SAFETY: non-null with n > 0 writable elements the importer owns for this call.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::identity::{FmiVersion, Interface};
    use crate::fmi::instance::{Call, Callback, Logger, ModelKind};

    #[test]
    fn a_panic_becomes_an_error_status_and_poisons_the_instance() {
        let logger = Logger::new(Callback::None, "t", true);
        let inst = Box::into_raw(Box::new(Instance::new(
            ModelKind::Controller,
            (FmiVersion::Fmi2, Interface::CoSimulation),
            None,
            None,
            logger,
        )));
        let c = inst as *mut c_void;
        let status = call(c, "f", |_| panic!("boom"));
        assert_eq!(status, Status::Error);
        // SAFETY: `inst` came from Box::into_raw above and is not used after this.
        let inst = unsafe { Box::from_raw(inst) };
        assert!(inst.poisoned);
        assert!(inst.require(Call::SetupExperiment).is_err());
        assert_eq!(call(std::ptr::null_mut(), "f", |_| Ok(())), Status::Error);
    }

    #[test]
    fn a_caught_panic_reports_its_message_and_location() {
        let err = caught(|| panic!("boom")).unwrap_err();
        assert!(
            err.message.starts_with("boom (at src/fmi/guard.rs:"),
            "{err}"
        );
        assert!(!IN_CALL.with(Cell::get));
    }
}
