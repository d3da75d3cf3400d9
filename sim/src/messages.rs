//! What the FMUs log, kept per instance.
//!
//! The `fmi` crate hands every FMU message to the `log` crate: FMI 2.0 through its C logger (the
//! variadic message formatted, module path "logger"), FMI 3.0 through its logMessage callback
//! (module path "fmu"). FMI 3.0 passes no instance name, so the master says whose call is running
//! (`calling`) and a message is filed under that instance: every message arrives inside the call
//! that logged it, on the calling thread.

use std::cell::{Cell, RefCell};

/// The status of an FMU message, as far as the `fmi` crate's log levels tell it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// fmiOK
    Info,
    /// fmiWarning, fmiDiscard (FMI 2.0 Discard arrives as the log crate's Trace level)
    Warning,
    /// fmiError, fmiFatal
    Error,
}

#[derive(Clone, Debug)]
pub struct Message {
    pub who: usize,
    pub severity: Severity,
    pub text: String,
}

thread_local! {
    static CALLING: Cell<usize> = const { Cell::new(usize::MAX) };
    static MESSAGES: RefCell<Vec<Message>> = const { RefCell::new(Vec::new()) };
}

/// Files the messages of the calls that follow under instance `who`.
#[inline]
pub fn calling(who: usize) {
    CALLING.with(|c| c.set(who));
}

/// The messages logged since the last `take`, and forgets them.
pub fn take() -> Vec<Message> {
    MESSAGES.with(|m| std::mem::take(&mut *m.borrow_mut()))
}

/// Texts of instance `who` at or above `min`, in the order logged.
pub fn texts(messages: &[Message], who: usize, min: Severity) -> Vec<String> {
    messages.iter().filter(|m| m.who == who && m.severity >= min).map(|m| m.text.clone()).collect()
}

/// `texts` of the messages logged since the last `take`, which stay.
pub fn peek(who: usize, min: Severity) -> Vec<String> {
    MESSAGES.with(|m| texts(&m.borrow(), who, min))
}

struct Collector;

impl log::Log for Collector {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }

    fn log(&self, record: &log::Record) {
        // Only the FMUs' own messages; the crate's diagnostics (log::trace! etc.) are dropped.
        let from_fmu = matches!(record.module_path(), Some("logger") | Some("fmu"));
        if !from_fmu {
            return;
        }
        let severity = match record.level() {
            log::Level::Error => Severity::Error,
            log::Level::Warn | log::Level::Trace => Severity::Warning,
            _ => Severity::Info,
        };
        let who = CALLING.with(|c| c.get());
        let text = record.args().to_string();
        MESSAGES.with(|m| m.borrow_mut().push(Message { who, severity, text }));
    }

    fn flush(&self) {}
}

static COLLECTOR: Collector = Collector;

/// Installs the collector as the process's logger (once; later calls do nothing). The log
/// crate's max level stays Off, so the `fmi` crate's own diagnostics cost nothing: the FMU
/// messages reach the logger directly (`log::logger().log`), past that filter.
pub fn install() {
    let _ = log::set_logger(&COLLECTOR);
}
