//! Logging through the master's callback, by category, honouring fmi2SetDebugLogging.

use std::ffi::{CStr, CString};

use super::types::{Fmi2CallbackLogger, Fmi2ComponentEnvironment, Fmi2Status};

/// The log categories declared in modelDescription.xml, in that order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    StatusError = 0,
    StatusWarning = 1,
    Events = 2,
    All = 3,
}

pub const CATEGORY_NAMES: [&str; 4] = ["logStatusError", "logStatusWarning", "logEvents", "logAll"];

impl Category {
    fn c_name(self) -> &'static CStr {
        match self {
            Category::StatusError => c"logStatusError",
            Category::StatusWarning => c"logStatusWarning",
            Category::Events => c"logEvents",
            Category::All => c"logAll",
        }
    }
}

pub struct Logger {
    callback: Fmi2CallbackLogger,
    environment: Fmi2ComponentEnvironment,
    instance_name: CString,
    /// Per category: forwarded to the callback or not. Errors and warnings are on
    /// from the start (they are not debug output); the others follow loggingOn.
    enabled: [bool; 4],
}

// The environment pointer is the master's; we only hand it back to its callback.
unsafe impl Send for Logger {}

impl Logger {
    pub fn new(callback: Fmi2CallbackLogger, environment: Fmi2ComponentEnvironment, instance_name: CString, logging_on: bool) -> Self {
        Logger { callback, environment, instance_name, enabled: [true, true, logging_on, logging_on] }
    }

    /// fmi2SetDebugLogging: with no categories, all categories follow `on`.
    /// Unknown names are refused with the name in the error.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        if categories.is_empty() {
            self.enabled = [on; 4];
            return Ok(());
        }
        let mut indices = Vec::with_capacity(categories.len());
        for name in categories {
            match CATEGORY_NAMES.iter().position(|c| c == name) {
                Some(i) => indices.push(i),
                None => return Err(format!("unknown log category '{name}'; known: {}", CATEGORY_NAMES.join(", "))),
            }
        }
        for i in indices {
            self.enabled[i] = on;
        }
        Ok(())
    }

    pub fn enabled(&self, category: Category) -> bool {
        self.callback.is_some() && self.enabled[category as usize]
    }

    pub fn log(&self, status: Fmi2Status, category: Category, message: &str) {
        let Some(callback) = self.callback else { return };
        if !self.enabled[category as usize] {
            return;
        }
        // Interior NUL bytes would truncate the message; replace them.
        let text = CString::new(message.replace('\0', "?")).unwrap_or_default();
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            );
        }
    }

    pub fn error(&self, message: &str) {
        self.log(Fmi2Status::Error, Category::StatusError, message);
    }

    pub fn warning(&self, message: &str) {
        self.log(Fmi2Status::Warning, Category::StatusWarning, message);
    }

    pub fn event(&self, message: &str) {
        self.log(Fmi2Status::Ok, Category::Events, message);
    }
}
