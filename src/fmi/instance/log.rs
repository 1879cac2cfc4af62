//! Logging through the importer's callback, by category, as `loggingOn` and the categories
//! set by `SetDebugLogging` allow. Errors are always reported.

use std::ffi::{CString, c_char, c_void};

use super::Status;
use crate::fmi::fmi2::types as t2;
use crate::fmi::fmi3::types as t3;

/// The log categories declared in both modelDescription.xml versions.
pub(crate) const CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "mode changes, steps, state save and restore"),
    ("logStatusWarning", "calls that return a warning"),
    ("logStatusDiscard", "calls that return discard"),
    (
        "logStatusError",
        "calls that return an error (always logged)",
    ),
    ("logStatusFatal", "calls that return fatal (always logged)"),
    ("logAll", "everything"),
];

/// The importer's logging function, as the FMI version passes it.
pub enum Callback {
    /// None given: nothing is logged.
    None,
    /// FMI 2.0's `logger` of `fmi2CallbackFunctions`.
    Fmi2 {
        /// The function.
        logger: t2::fmi2CallbackLogger,
        /// The importer's `componentEnvironment`, passed back.
        env: *mut c_void,
    },
    /// FMI 3.0's `logMessage`.
    Fmi3 {
        /// The function.
        log: t3::fmi3LogMessageCallback,
        /// The importer's `instanceEnvironment`, passed back.
        env: *mut c_void,
    },
}

/// An instance's logger: the callback, the instance's name and which categories are on.
pub struct Logger {
    /// The importer's function.
    pub callback: Callback,
    /// The instance's name, passed with every message.
    pub instance_name: CString,
    /// Whether logging is on (`loggingOn`).
    pub on: bool,
    /// Enabled categories; empty: all.
    pub categories: Vec<String>,
}

/// The category a status is logged under.
pub(crate) fn status_category(status: Status) -> &'static str {
    match status {
        Status::Ok => "logEvents",
        Status::Warning => "logStatusWarning",
        Status::Discard => "logStatusDiscard",
        Status::Error => "logStatusError",
        Status::Fatal => "logStatusFatal",
    }
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).expect("NULs replaced")
}

impl Logger {
    /// A logger for `instance_name` through `callback`, `loggingOn` as given, all categories.
    pub fn new(callback: Callback, instance_name: &str, on: bool) -> Logger {
        Logger {
            callback,
            instance_name: CString::new(instance_name).unwrap_or_default(),
            on,
            categories: Vec::new(),
        }
    }

    /// Whether a message of `category` is logged.
    pub fn enabled(&self, category: &str) -> bool {
        self.on
            && (self.categories.is_empty()
                || self
                    .categories
                    .iter()
                    .any(|c| c == category || c == "logAll"))
    }

    /// Logs `message` under `category` if enabled (errors always).
    pub fn log(&self, status: Status, category: &str, message: &str) {
        let always = matches!(status, Status::Error | Status::Fatal);
        if !(always || self.enabled(category)) {
            return;
        }
        let cat = c_string(category);
        let msg = c_string(message);
        match self.callback {
            Callback::None => {}
            Callback::Fmi2 {
                logger: Some(f),
                env,
            } => {
                // The logger is printf-like: pass the message as the argument of "%s".
                let fmt = c"%s";
                // SAFETY: the importer's logger (FMI contract), given "%s" and one C string,
                // all three valid for the call.
                unsafe {
                    f(
                        env,
                        self.instance_name.as_ptr(),
                        status as t2::fmi2Status,
                        cat.as_ptr(),
                        fmt.as_ptr() as *const c_char,
                        msg.as_ptr(),
                    )
                };
            }
            // SAFETY: the importer's callback (FMI contract), given C strings valid for the call.
            Callback::Fmi3 { log: Some(f), env } => unsafe {
                f(env, status as t3::fmi3Status, cat.as_ptr(), msg.as_ptr())
            },
            _ => {}
        }
    }
}
