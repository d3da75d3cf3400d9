//! The one declaration of an FMU's variables.
//!
//! Each model declares its variables once with [`declare_variables!`]. The
//! declaration yields an enum `Var` (the value reference of each variable is its
//! position) and a table `VARIABLES`. `build.rs` renders modelDescription.xml
//! from that table; the FMI glue serves get/set from it. This file is also
//! `include!`d by `build.rs`, so it uses nothing but `core`.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    /// Calculated, not for use outside the FMU (the state derivatives of Model Exchange).
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// One scalar variable. Value reference = index in the model's table.
#[derive(Clone, Copy, Debug)]
pub struct Variable {
    pub name: &'static str,
    pub value_reference: u32,
    pub var_type: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub unit: Option<&'static str>,
    /// Start value (Integer variables hold an exactly representable integer).
    pub start: Option<f64>,
    pub description: &'static str,
    /// Value references of the knowns (inputs, continuous states) an unknown (output, state
    /// derivative) depends on at the same instant: its runtime dependencies.
    pub depends_on: &'static [u32],
    /// Value references of the parameters (and inputs) an unknown depends on during
    /// initialisation, beyond the inputs among `depends_on` (see [`ModelInfo::initial_dependencies`]).
    pub initial_depends_on: &'static [u32],
    /// Inclusive bounds declared in the XML (`min`/`max`); checked by the model too.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The variable this one is the time derivative of (FMI 2.0 2.2.7 `derivative`, FMI 3.0
    /// 2.4.7.4): it makes that variable a continuous state of Model Exchange.
    pub derivative_of: Option<u32>,
    /// What each code of an Integer parameter that selects between alternatives means (code =
    /// position); the typed parameter refuses any other value, naming them
    /// ([`crate::parameters`]).
    pub codes: &'static [&'static str],
}

impl Variable {
    pub const fn new(
        name: &'static str,
        value_reference: u32,
        var_type: VarType,
        causality: Causality,
        variability: Variability,
    ) -> Self {
        Variable {
            name,
            value_reference,
            var_type,
            causality,
            variability,
            unit: None,
            start: None,
            description: "",
            depends_on: &[],
            initial_depends_on: &[],
            min: None,
            max: None,
            derivative_of: None,
            codes: &[],
        }
    }
    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }
    pub const fn start(mut self, start: f64) -> Self {
        self.start = Some(start);
        self
    }
    /// The unit and start value of variable `vr` of `table` (another model's declaration): the
    /// same quantity, declared once.
    pub const fn unit_and_start_of(mut self, table: &'static [Variable], vr: u32) -> Self {
        self.unit = table[vr as usize].unit;
        self.start = table[vr as usize].start;
        self
    }
    pub const fn description(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }
    pub const fn depends_on(mut self, knowns: &'static [u32]) -> Self {
        self.depends_on = knowns;
        self
    }
    pub const fn initial_depends_on(mut self, knowns: &'static [u32]) -> Self {
        self.initial_depends_on = knowns;
        self
    }
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }
    pub const fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }
    pub const fn derivative_of(mut self, state: u32) -> Self {
        self.derivative_of = Some(state);
        self
    }
    pub const fn codes(mut self, meanings: &'static [&'static str]) -> Self {
        self.codes = meanings;
        self
    }
    /// Writable by fmi2Set* before initialisation is finished (FMI 2.0 table 4.2.4).
    pub const fn settable_before_init(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }
    /// Writable by fmi2Set* after initialisation (inputs and tunable parameters only).
    pub const fn settable_after_init(&self) -> bool {
        matches!(self.causality, Causality::Input)
            || matches!(self.variability, Variability::Tunable)
    }
}

/// `<DefaultExperiment>`: what a master runs when told nothing else (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// The paper's study, which both FMUs propose: 20 s at the controller's sample period (the
/// FrictionController's `sample_period` starts at this step).
pub const STUDY_EXPERIMENT: Experiment = Experiment { start_time: 0.0, stop_time: 20.0, step_size: 0.004 };

/// A set of parameter values the FMU's FMI 2.0 description names (its vendor annotation `StudyCase`):
/// `parameters` (value references) at `factor` times their start values; case 2 of the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyCase {
    pub name: &'static str,
    pub factor: f64,
    pub parameters: &'static [u32],
}

/// Everything modelDescription.xml says about one FMU.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    pub model_identifier: &'static str,
    pub model_name: &'static str,
    pub description: &'static str,
    pub variables: &'static [Variable],
    /// The FMU also provides Model Exchange: its continuous states are the variables named by
    /// the `derivative_of` of the others (the model implements `ContinuousModel`).
    pub model_exchange: bool,
    /// `<DefaultExperiment>`.
    pub default_experiment: Experiment,
    /// Named parameter sets beyond the defaults, written as a vendor annotation.
    pub study_cases: &'static [StudyCase],
}

impl ModelInfo {
    /// The same variables on a model that computes nothing, called `model_identifier`: the floor
    /// of a master's call overhead (Co-Simulation only).
    pub const fn inert(&self, model_identifier: &'static str, description: &'static str) -> ModelInfo {
        ModelInfo { model_identifier, model_name: model_identifier, description, model_exchange: false, study_cases: &[], ..*self }
    }

    /// The state derivatives in value-reference order; this order is the order of the
    /// continuous-state vector (FMI 2.0 section 2.2.8, FMI 3.0 section 2.4.8).
    pub fn state_derivatives(&self) -> impl Iterator<Item = &'static Variable> {
        self.variables.iter().filter(|v| v.derivative_of.is_some())
    }

    /// The variable called `name`.
    pub fn named(&self, name: &str) -> Option<&'static Variable> {
        self.variables.iter().find(|v| v.name.as_bytes() == name.as_bytes())
    }

    /// Whether `v` is a continuous state (some variable is its derivative).
    pub fn is_state(&self, v: &Variable) -> bool {
        self.state_derivatives().any(|d| d.derivative_of == Some(v.value_reference))
    }

    /// The variable with value reference `vr` (the table is in value-reference order).
    pub fn variable(&self, vr: u32) -> &'static Variable {
        &self.variables[vr as usize]
    }

    /// The outputs (ModelStructure Outputs / Output), in value-reference order.
    pub fn outputs(&self) -> impl Iterator<Item = &'static Variable> {
        self.variables.iter().filter(|v| v.causality == Causality::Output)
    }

    /// The initial unknowns (FMI 2.0 2.2.8, FMI 3.0 2.4.8.3): the outputs and the state
    /// derivatives, all calculated (the states are outputs here), in value-reference order.
    pub fn initial_unknowns(&self) -> impl Iterator<Item = &'static Variable> {
        self.variables.iter().filter(|v| Self::is_initial_unknown(v))
    }

    pub fn is_initial_unknown(v: &Variable) -> bool {
        v.causality == Causality::Output || v.derivative_of.is_some()
    }

    /// The runtime dependencies of an output or a state derivative (ModelStructure Outputs /
    /// Derivatives, fmi3GetVariableDependencies after initialisation): value references, sorted,
    /// each once.
    pub fn runtime_dependencies(&self, v: &Variable) -> Vec<u32> {
        sorted_unique(v.depends_on.to_vec())
    }

    /// The dependencies of an initial unknown (ModelStructure InitialUnknowns,
    /// fmi3GetVariableDependencies before fmi3ExitInitializationMode): its initial dependencies
    /// and the inputs among its runtime ones (the states are calculated then, so they are no
    /// knowns), sorted, each once.
    pub fn initial_dependencies(&self, v: &Variable) -> Vec<u32> {
        let is_input = |vr: &u32| self.variable(*vr).causality == Causality::Input;
        let inputs = v.depends_on.iter().copied().filter(is_input);
        sorted_unique(v.initial_depends_on.iter().copied().chain(inputs).collect())
    }
}

fn sorted_unique(mut vrs: Vec<u32>) -> Vec<u32> {
    vrs.sort_unstable();
    vrs.dedup();
    vrs
}

/// The start values of `variables` in value-reference order, 0 for the calculated ones (outputs
/// and locals have none); `N` = `variables.len()`.
pub const fn start_values<const N: usize>(variables: &[Variable]) -> [f64; N] {
    assert!(variables.len() == N, "one start value per variable");
    let mut values = [0.0; N];
    let mut i = 0;
    while i < N {
        if let Some(x) = variables[i].start {
            values[i] = x;
        }
        i += 1;
    }
    values
}

/// SI decomposition of the units our variables use, for `<UnitDefinitions>`.
/// Order of exponents: kg, m, s, rad.
pub const UNITS: &[(&str, [i32; 4])] = &[
    ("1", [0, 0, 0, 0]),
    ("s", [0, 0, 1, 0]),
    ("1/s", [0, 0, -1, 0]),
    ("1/s2", [0, 0, -2, 0]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("N.m/(rad.s)", [1, 2, -3, -1]),
    ("kg.m2", [1, 2, 0, 0]),
];

/// Declares a model's variables once: `Var` (value references), `vr` (the same as `u32`
/// constants, for the rows to name each other: a misspelt name does not compile), `VARIABLES`,
/// `START_VALUES`, and `typed_parameters(values)`, which builds the model's typed parameter struct
/// (named after `typed:`) from a values array: a parameter's `-> path` binds it to that field
/// (see [`crate::parameters`]; build.rs, which renders the XML, ignores the bindings).
///
/// ```ignore
/// declare_variables! {
///     typed: PlantParameters;
///     u: Real, Input, Continuous => .unit("N.m").start(0.0).description("motor torque");
///     J: Real, Parameter, Fixed -> shaft.inertia => .unit("kg.m2").start(0.246);
///     q: Real, Output, Continuous => .unit("rad").depends_on(&[vr::q]).initial_depends_on(&[vr::q0]);
/// }
/// ```
#[macro_export]
macro_rules! declare_variables {
    (
        typed: $params:ty;
        $( $name:ident : $ty:ident, $causality:ident, $variability:ident $( -> $($field:ident).+ )?
            => $( .$key:ident ( $($arg:expr),* ) )* ; )*
    ) => {
        $crate::bind_parameters! { $params; $( $name $( -> $($field).+ )? ; )* }

        /// Value references: the position of each variable in `VARIABLES`.
        #[allow(non_camel_case_types, dead_code)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(u32)]
        pub enum Var { $( $name ),* }

        #[allow(dead_code)]
        impl Var {
            /// Index of this variable in the values array and in `VARIABLES`.
            pub const fn index(self) -> usize { self as usize }
            /// Every variable, in value-reference order (`ALL[vr]` is the one with that reference).
            pub const ALL: &'static [Var] = &[ $( Var::$name ),* ];
        }

        /// Value references as `u32`, named as the variables.
        #[allow(non_upper_case_globals, dead_code)]
        pub mod vr {
            $( pub const $name: u32 = super::Var::$name as u32; )*
        }

        /// The values array at the declared start values (0 for the calculated variables): the
        /// FMU's defaults, for the typed parameters and the tests.
        #[allow(dead_code)]
        pub const START_VALUES: [f64; VARIABLES.len()] = $crate::variables::start_values(VARIABLES);

        pub const VARIABLES: &[$crate::variables::Variable] = &[ $(
            $crate::variables::Variable::new(
                stringify!($name),
                Var::$name as u32,
                $crate::variables::VarType::$ty,
                $crate::variables::Causality::$causality,
                $crate::variables::Variability::$variability,
            ) $( .$key( $($arg),* ) )*
        ),* ];
    };
}
