//! The FMI 2.0 logger callback as a log sink of the core.

use std::ffi::{CStr, CString};

use super::types::{Fmi2CallbackLogger, Fmi2ComponentEnvironment, Fmi2LoggerFunction};
use crate::instance::logger::{LogSink, Logger};
use crate::instance::status::Status;

struct Fmi2Sink {
    callback: Fmi2LoggerFunction,
    environment: Fmi2ComponentEnvironment,
    instance_name: CString,
}

// The environment pointer is the master's; we only hand it back to its callback.
unsafe impl Send for Fmi2Sink {}

impl LogSink for Fmi2Sink {
    fn emit(&self, status: Status, category: &CStr, message: &CStr) {
        // The logger is variadic: the format "%s" and the message, so that a '%' in a message
        // is never read as a format code.
        unsafe {
            (self.callback)(self.environment, self.instance_name.as_ptr(), status.into(), category.as_ptr(), c"%s".as_ptr(), message.as_ptr());
        }
    }
}

/// Errors and warnings are forwarded from the start (they are not debug output); events and
/// debug messages follow loggingOn (FMI 2.0.4, 2.1.5).
pub fn logger(callback: Fmi2CallbackLogger, environment: Fmi2ComponentEnvironment, instance_name: CString, logging_on: bool) -> Logger {
    let sink = callback.map(|callback| Box::new(Fmi2Sink { callback, environment, instance_name }) as Box<dyn LogSink>);
    Logger::new(sink, [true, true, logging_on, logging_on])
}
