//! The FMI 3.0 logMessage callback as a log sink of the core.

use std::ffi::CStr;

use super::types::{Fmi3InstanceEnvironment, Fmi3LogMessageCallback, Fmi3LogMessageFunction};
use crate::instance::logger::{LogSink, Logger};
use crate::instance::status::Status;

struct Fmi3Sink {
    callback: Fmi3LogMessageFunction,
    environment: Fmi3InstanceEnvironment,
}

// The environment pointer is the master's; we only hand it back to its callback.
unsafe impl Send for Fmi3Sink {}

impl LogSink for Fmi3Sink {
    fn emit(&self, status: Status, category: &CStr, message: &CStr) {
        unsafe { (self.callback)(self.environment, status.into(), category.as_ptr(), message.as_ptr()) }
    }
}

/// With loggingOn = false only errors are logged; with true, every category (FMI 3.0, 2.3.1).
pub fn logger(callback: Fmi3LogMessageCallback, environment: Fmi3InstanceEnvironment, logging_on: bool) -> Logger {
    let sink = callback.map(|callback| Box::new(Fmi3Sink { callback, environment }) as Box<dyn LogSink>);
    Logger::new(sink, [true, logging_on, logging_on, logging_on])
}
