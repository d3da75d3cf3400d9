//! Typed parameters straight from the variable declaration.
//!
//! A parameter row of [`declare_variables!`](crate::declare_variables) may bind the variable to a
//! field of the model's typed parameter struct (`J: Real, Parameter, Fixed -> shaft.inertia`),
//! much as rust-fmi's derive binds each variable to a struct field and PythonFMU registers each
//! variable once. The declaration then yields `typed_parameters(values)`: the struct filled field
//! by field from a values array, each value converted by [`Parameter`] for its field's type, so no
//! hand-written mapping from value references to fields exists, and the struct at the declared
//! start values is the FMU's defaults.

use serde::de::DeserializeOwned;

use crate::variables::Variable;

/// A field type a parameter value converts to; the error names the variable and its value.
pub trait Parameter: Sized {
    fn from_value(variable: &Variable, value: f64) -> Result<Self, String>;
}

/// Real parameters: taken as they are (their ranges are the model's to check, as before).
impl Parameter for f64 {
    fn from_value(_: &Variable, value: f64) -> Result<f64, String> {
        Ok(value)
    }
}

/// Integer parameters: an exact integer, and one of the declared codes where there are any.
impl Parameter for i32 {
    fn from_value(variable: &Variable, value: f64) -> Result<i32, String> {
        let integer = if value.fract() == 0.0 && (i32::MIN as f64..=i32::MAX as f64).contains(&value) {
            value as i32
        } else {
            return Err(format!("{} = {value} is not an integer", variable.name));
        };
        if variable.codes.is_empty() || (0..variable.codes.len() as i64).contains(&(integer as i64)) {
            Ok(integer)
        } else {
            Err(format!("{} = {integer} must be {}", variable.name, alternatives(variable.codes)))
        }
    }
}

/// A two-code switch: 0 = false, 1 = true (the variable declares what each means).
impl Parameter for bool {
    fn from_value(variable: &Variable, value: f64) -> Result<bool, String> {
        match i32::from_value(variable, value)? {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(format!("{} = {other} must be 0 or 1", variable.name)),
        }
    }
}

impl Parameter for crate::control::rfnn::LearningSignal {
    fn from_value(variable: &Variable, value: f64) -> Result<Self, String> {
        use crate::control::rfnn::LearningSignal;
        match i32::from_value(variable, value)? {
            0 => Ok(LearningSignal::TrackingError),
            1 => Ok(LearningSignal::SlidingVariable),
            other => Err(format!("{} = {other} must be 0 (e) or 1 (s)", variable.name)),
        }
    }
}

/// "0 (a), 1 (b) or 2 (c)".
fn alternatives(codes: &[&str]) -> String {
    let each: Vec<String> = codes.iter().enumerate().map(|(code, meaning)| format!("{code} ({meaning})")).collect();
    match each.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// The struct with every field zero (the bytes of zeros, read by the same serde derive that
/// saves FMU states): only where `typed_parameters` starts, before it writes every field. The test
/// of each model checks that it does (two different starts give the same struct).
pub fn zeroed<T: DeserializeOwned>() -> T {
    filled(0)
}

/// The struct with every byte of its postcard encoding `byte`: a second start, for the tests.
pub fn filled<T: DeserializeOwned>(byte: u8) -> T {
    postcard::from_bytes(&[byte; 4096]).expect("a parameter struct of plain numbers reads from any bytes")
}

/// The generated part of [`declare_variables!`](crate::declare_variables) for the bindings:
/// `typed_parameters(values)`, the struct's `Default` (the FMU's defaults) and, for the tests,
/// `typed_parameters_over(start, values)`.
#[macro_export]
macro_rules! bind_parameters {
    ($params:ty; $( $name:ident $( -> $($field:ident).+ )? ; )*) => {
        /// The FMU's defaults: the typed parameters at the declared start values.
        impl Default for $params {
            fn default() -> Self {
                typed_parameters(&START_VALUES).expect("the declared start values are valid parameters")
            }
        }

        /// The typed parameters at `values` (one value per variable, in value-reference order);
        /// the error names the first variable, in declaration order, whose value does not convert.
        #[allow(dead_code)]
        pub fn typed_parameters(values: &[f64]) -> Result<$params, String> {
            typed_parameters_over($crate::parameters::zeroed(), values)
        }

        /// `start` with every bound field written from `values`.
        #[allow(dead_code)]
        pub fn typed_parameters_over(start: $params, values: &[f64]) -> Result<$params, String> {
            let values = &values[..VARIABLES.len()];
            let mut typed = start;
            $( $(
                typed.$($field).+ = $crate::parameters::Parameter::from_value(
                    &VARIABLES[Var::$name as usize],
                    values[Var::$name as usize],
                )?;
            )? )*
            Ok(typed)
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::{Causality, VarType, Variability};

    const SWITCH: Variable = Variable::new("switch", 0, VarType::Integer, Causality::Parameter, Variability::Fixed)
        .codes(&["off", "on"]);

    #[test]
    fn integers_and_codes_are_checked_with_their_meanings() {
        assert_eq!(bool::from_value(&SWITCH, 1.0), Ok(true));
        assert_eq!(bool::from_value(&SWITCH, 0.0), Ok(false));
        assert_eq!(bool::from_value(&SWITCH, 2.0), Err("switch = 2 must be 0 (off) or 1 (on)".to_string()));
        assert_eq!(i32::from_value(&SWITCH, 0.5), Err("switch = 0.5 is not an integer".to_string()));
        let three = Variable { codes: &["a", "b", "c"], ..SWITCH };
        assert_eq!(i32::from_value(&three, -1.0), Err("switch = -1 must be 0 (a), 1 (b) or 2 (c)".to_string()));
        let free = Variable { codes: &[], ..SWITCH };
        assert_eq!(i32::from_value(&free, -7.0), Ok(-7));
        assert!(i32::from_value(&free, 3e9).is_err());
    }
}
