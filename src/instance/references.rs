//! What each value reference permits, folded into one byte per reference when the instance is
//! created: a valid get or set then costs a load and a bit test per element instead of walking
//! the variable's type, causality and variability (and the time reference) on every call.
//! Only acceptance is decided here; why a reference is refused is worked out by the core from
//! the variable table, off the path of a valid call.

use crate::variables::{Causality, VarType, Variable};

/// The permissions of one value reference. The type and settability bits say what the
/// reference denies, so that checking it against a [`Requirement`] is a single bit test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Access(u8);

/// What a get or set asks of each of its references: the bits it cannot accept (denials, and
/// for a set that must not tune, being a parameter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Requirement(u8);

const NOT_REAL: u8 = 1 << 0;
const NOT_INTEGER: u8 = 1 << 1;
const NOT_SETTABLE_BEFORE_INIT: u8 = 1 << 2;
const NOT_SETTABLE_AFTER_INIT: u8 = 1 << 3;
/// An output or calculated local: its value is only current once the outputs are refreshed.
const CALCULATED: u8 = 1 << 4;
/// A parameter: setting it after initialisation is a tuning, which the model may refuse.
const PARAMETER: u8 = 1 << 5;

/// Everything any of the references is: whether a batch touches calculated values.
impl std::ops::BitOr for Access {
    type Output = Access;
    #[inline(always)]
    fn bitor(self, other: Access) -> Access {
        Access(self.0 | other.0)
    }
}

const fn not_of_type(var_type: VarType) -> u8 {
    match var_type {
        VarType::Real => NOT_REAL,
        VarType::Integer => NOT_INTEGER,
    }
}

impl Access {
    /// No bits: where the union of a batch's accesses starts.
    pub const EMPTY: Access = Access(0);
    /// Not a value reference of this instance: denies everything, is nothing.
    pub const NONE: Access = Access(NOT_REAL | NOT_INTEGER | NOT_SETTABLE_BEFORE_INIT | NOT_SETTABLE_AFTER_INIT);
    /// The independent variable of FMI 3.0: a Real that can be read, never set.
    const TIME: Access = Access(NOT_INTEGER | NOT_SETTABLE_BEFORE_INIT | NOT_SETTABLE_AFTER_INIT);

    const fn of(v: &Variable) -> Access {
        let mut bits = match v.var_type {
            VarType::Real => NOT_INTEGER,
            VarType::Integer => NOT_REAL,
        };
        if !v.settable_before_init() {
            bits |= NOT_SETTABLE_BEFORE_INIT;
        }
        if !v.settable_after_init() {
            bits |= NOT_SETTABLE_AFTER_INIT;
        }
        if matches!(v.causality, Causality::Output | Causality::Local) {
            bits |= CALCULATED;
        }
        if matches!(v.causality, Causality::Parameter) {
            bits |= PARAMETER;
        }
        Access(bits)
    }

    /// Whether this reference denies nothing that `required` asks for.
    #[inline(always)]
    pub const fn allows(self, required: Requirement) -> bool {
        self.0 & required.0 == 0
    }

    #[inline(always)]
    pub const fn is_calculated(self) -> bool {
        self.0 & CALCULATED != 0
    }
}

impl Requirement {
    /// A get of `var_type`.
    pub const fn read(var_type: VarType) -> Requirement {
        Requirement(not_of_type(var_type))
    }

    /// A set of `var_type`, before or after initialisation.
    pub const fn write(var_type: VarType, initialized: bool) -> Requirement {
        let not_settable = if initialized { NOT_SETTABLE_AFTER_INIT } else { NOT_SETTABLE_BEFORE_INIT };
        Requirement(not_of_type(var_type) | not_settable)
    }

    /// A set of `var_type` that tunes no parameter: after initialisation, setting a parameter
    /// is a tuning, which the model may refuse.
    pub const fn write_untuned(var_type: VarType, initialized: bool) -> Requirement {
        let tuning = if initialized { PARAMETER } else { 0 };
        Requirement(Requirement::write(var_type, initialized).0 | tuning)
    }
}

/// The permissions of every value reference of one instance, indexed by value reference.
pub struct References(Box<[Access]>);

impl References {
    /// The model's variables, then the time reference when the version declares one.
    pub fn new(variables: &[Variable], independent_time: bool) -> Self {
        let time = independent_time.then_some(Access::TIME);
        References(variables.iter().map(Access::of).chain(time).collect())
    }

    /// What `vr` permits (nothing, if it is no value reference of this instance).
    #[inline(always)]
    pub fn get(&self, vr: u32) -> Access {
        self.0.get(vr as usize).copied().unwrap_or(Access::NONE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::Variability;

    const VARIABLES: [Variable; 5] = [
        Variable::new("k", 0, VarType::Real, Causality::Parameter, Variability::Tunable),
        Variable::new("n", 1, VarType::Integer, Causality::Parameter, Variability::Fixed),
        Variable::new("u", 2, VarType::Real, Causality::Input, Variability::Continuous),
        Variable::new("y", 3, VarType::Real, Causality::Output, Variability::Continuous),
        Variable::new("dx", 4, VarType::Real, Causality::Local, Variability::Continuous),
    ];

    #[test]
    fn permissions_follow_the_variable_table() {
        let table = References::new(&VARIABLES, true);
        let (real, integer) = (Requirement::read(VarType::Real), Requirement::read(VarType::Integer));
        assert!(table.get(0).allows(real) && !table.get(0).allows(integer));
        assert!(table.get(1).allows(integer) && !table.get(1).allows(real));
        for vr in 0..5 {
            let v = &VARIABLES[vr as usize];
            let access = table.get(vr);
            let write = |initialized| access.allows(Requirement::write(v.var_type, initialized));
            assert_eq!(write(false), v.settable_before_init(), "{}", v.name);
            assert_eq!(write(true), v.settable_after_init(), "{}", v.name);
            assert_eq!(access.is_calculated(), matches!(v.causality, Causality::Output | Causality::Local), "{}", v.name);
            let tunes = v.causality == Causality::Parameter;
            assert_eq!(access.allows(Requirement::write_untuned(v.var_type, false)), write(false), "{}", v.name);
            assert_eq!(access.allows(Requirement::write_untuned(v.var_type, true)), write(true) && !tunes, "{}", v.name);
        }
    }

    #[test]
    fn time_is_read_only_and_beyond_it_nothing() {
        let table = References::new(&VARIABLES, true);
        assert!(table.get(5).allows(Requirement::read(VarType::Real)));
        assert!(!table.get(5).allows(Requirement::read(VarType::Integer)));
        assert!(!table.get(5).allows(Requirement::write(VarType::Real, false)));
        assert!(!table.get(5).allows(Requirement::write(VarType::Real, true)));
        assert!(!table.get(5).is_calculated());
        assert_eq!(table.get(6), Access::NONE);
        assert_eq!(table.get(u32::MAX), Access::NONE);
        assert_eq!(References::new(&VARIABLES, false).get(5), Access::NONE);
    }
}
