//! The two plant cases of the paper's study (docs/paper-notes.md 7) for the Rust tests, the SSP
//! builder and the FMU tests: case 1 is the plant at the LuGreBallScrew FMU's start values (which
//! are also the controller's nominal model); case 2 scales the friction torques by
//! [`CASE2_FACTOR`] (sigma0, sigma1, sigma2, T_c, T_s; g = T_s/sigma0 is unchanged), while the
//! controller keeps its nominal values. Case 2 is declared with the plant's variables
//! ([`CASE2`], also in its modelDescription's annotation, which the Python package reads).

use super::lugre::LuGreParams;
use super::BallScrew;
pub use crate::models::lugre_ball_screw::CASE2;
use crate::models::lugre_ball_screw::{plant_parameters, Var, START_VALUES, VARIABLES};

/// The factor of case 2.
pub const CASE2_FACTOR: f64 = CASE2.factor;

/// The plant parameters that case 2 scales (the FMU's variables; both cases set them).
pub const CASE_PARAMETERS: [Var; 5] = {
    let vrs = CASE2.parameters;
    assert!(vrs.len() == 5, "case 2 scales five parameters");
    let all = Var::ALL;
    [all[vrs[0] as usize], all[vrs[1] as usize], all[vrs[2] as usize], all[vrs[3] as usize], all[vrs[4] as usize]]
};

/// The factor of case `case` (1 or 2) on [`CASE_PARAMETERS`]. Panics on another case.
pub fn factor(case: u8) -> f64 {
    match case {
        1 => 1.0,
        2 => CASE2_FACTOR,
        _ => panic!("case = {case}: the study has cases 1 and 2"),
    }
}

fn start(var: Var) -> f64 {
    VARIABLES[var.index()].start.expect("parameters have start values")
}

/// The values case `case` gives the plant FMU's [`CASE_PARAMETERS`]: their start values times
/// [`factor`].
pub fn plant_values(case: u8) -> [(Var, f64); 5] {
    let factor = factor(case);
    CASE_PARAMETERS.map(|var| (var, factor * start(var)))
}

/// The plant of case `case`: the FMU's start values with [`plant_values`] set.
pub fn plant(case: u8) -> BallScrew {
    let mut values = START_VALUES;
    for (var, x) in plant_values(case) {
        values[var.index()] = x;
    }
    plant_parameters(&values).expect("the cases' values convert").shaft
}

/// `friction` with the [`CASE_PARAMETERS`] scaled by [`CASE2_FACTOR`] (case 2 of a nominal set).
pub fn case2_friction(friction: &LuGreParams) -> LuGreParams {
    let mut x = friction.to_array();
    for (i, name) in LuGreParams::NAMES.iter().enumerate() {
        if CASE_PARAMETERS.iter().any(|var| VARIABLES[var.index()].name == *name) {
            x[i] *= CASE2_FACTOR;
        }
    }
    LuGreParams::from_array(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case_1_is_the_paper_plant_and_case_2_its_doubled_friction() {
        assert_eq!(plant(1), BallScrew::paper());
        let case2 = plant(2);
        assert_eq!(case2.inertia, BallScrew::paper().inertia);
        assert_eq!(case2.friction, case2_friction(&BallScrew::paper().friction));
        let (p, d) = (BallScrew::paper().friction, case2.friction);
        // Independent of the declaration: the paper's case 2 doubles these five, keeps the rest.
        for (nominal, scaled) in [(p.stiffness, d.stiffness), (p.damping, d.damping), (p.viscous, d.viscous), (p.coulomb, d.coulomb), (p.stiction, d.stiction)] {
            assert_eq!(scaled, 2.0 * nominal);
        }
        assert_eq!((d.stribeck_velocity, d.stribeck_exponent), (p.stribeck_velocity, p.stribeck_exponent));
    }

    #[test]
    #[should_panic(expected = "case = 3")]
    fn other_cases_are_refused() {
        plant(3);
    }
}
