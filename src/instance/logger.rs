//! Logging by category, honouring fmiSetDebugLogging; the version layer's [`LogSink`] calls the
//! master's callback (FMI 2.0 variadic, FMI 3.0 not).

use std::ffi::{CStr, CString};

use super::status::Status;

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

/// Delivers one message to the master (status, category, message).
pub trait LogSink: Send {
    fn emit(&self, status: Status, category: &CStr, message: &CStr);
}

pub struct Logger {
    /// None: the master gave no callback.
    sink: Option<Box<dyn LogSink>>,
    /// Per category: forwarded to the callback or not.
    enabled: [bool; 4],
}

impl Logger {
    /// `enabled`: the categories forwarded from the start, in the order of [`CATEGORY_NAMES`]
    /// (each version says which follow loggingOn).
    pub fn new(sink: Option<Box<dyn LogSink>>, enabled: [bool; 4]) -> Self {
        Logger { sink, enabled }
    }

    /// fmiSetDebugLogging: with no categories, all categories follow `on`.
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

    pub fn log(&self, status: Status, category: Category, message: &str) {
        let Some(sink) = &self.sink else { return };
        if !self.enabled[category as usize] {
            return;
        }
        // Interior NUL bytes would truncate the message; replace them.
        let text = CString::new(message.replace('\0', "?")).unwrap_or_default();
        sink.emit(status, category.c_name(), &text);
    }

    pub fn error(&self, message: &str) {
        self.log(Status::Error, Category::StatusError, message);
    }

    pub fn warning(&self, message: &str) {
        self.log(Status::Warning, Category::StatusWarning, message);
    }

    pub fn event(&self, message: &str) {
        self.log(Status::Ok, Category::Events, message);
    }
}
