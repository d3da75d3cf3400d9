//! The outcome of an operation, before a version layer maps it to fmi2Status / fmi3Status.
//! There is no Fatal: bad input never makes an instance unusable beyond fmiReset.

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
}
