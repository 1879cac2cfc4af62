//! The boundary: every exported function runs its body through [`call`], which catches a
//! panic (it never unwinds into the importer), logs it and every failure through the
//! importer's logger, and turns the outcome into a status.

use std::any::Any;
use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::instance::{Fail, Instance, Status};

pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `body` on the instance behind `c`; a null instance is an error.
pub fn call(
    c: *mut c_void,
    function: &str,
    body: impl FnOnce(&mut Instance) -> Result<(), Fail>,
) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a non-null instance pointer is one `instantiate` returned (FMI contract).
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        body(unsafe { &mut *(c as *mut Instance) })
    }));
    let inst = unsafe { &mut *(c as *mut Instance) };
    match outcome {
        Ok(Ok(())) => Status::Ok,
        Ok(Err(fail)) => inst.report(function, &fail),
        Err(payload) => {
            inst.poisoned = true;
            let fail = Fail::error(format!(
                "internal error (panic caught, instance now unusable until reset): {}",
                panic_message(payload.as_ref())
            ));
            inst.report(function, &fail)
        }
    }
}

/// A catch-all for calls without an instance (instantiate): a panic gives `fallback`.
pub fn call_free<R>(fallback: R, body: impl FnOnce() -> R) -> R {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(fallback)
}

/// A C string argument; NULL is an error naming the argument.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string (FMI contract).
pub unsafe fn c_str<'a>(p: *const c_char, what: &str) -> Result<&'a str, Fail> {
    if p.is_null() {
        return Err(Fail::error(format!("{what} is NULL")));
    }
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| Fail::error(format!("{what} is not UTF-8")))
}

/// The importer's arrays: `(vr, n)` and `(values, n)`; NULL with n > 0 is an error.
///
/// # Safety
/// Non-null pointers point to `n` elements (FMI contract).
pub unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Fail> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Fail::error(format!("{what} is NULL with {n} elements")));
    }
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As [`slice`], for an output array.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Fail> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(Fail::error(format!("{what} is NULL with {n} elements")));
    }
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::instance::{Callback, Logger, Mode, ModelKind};

    #[test]
    fn a_panic_becomes_an_error_status_and_poisons_the_instance() {
        let logger = Logger::new(Callback::None, "t", true);
        let inst = Box::into_raw(Box::new(Instance::new(ModelKind::Controller, logger)));
        let c = inst as *mut c_void;
        // Keep the default hook from printing the expected panic.
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let status = call(c, "f", |_| panic!("boom"));
        std::panic::set_hook(hook);
        assert_eq!(status, Status::Error);
        let inst = unsafe { Box::from_raw(inst) };
        assert!(inst.poisoned);
        assert!(inst.require("g", &[Mode::Instantiated]).is_err());
        assert_eq!(call(std::ptr::null_mut(), "f", |_| Ok(())), Status::Error);
    }
}
