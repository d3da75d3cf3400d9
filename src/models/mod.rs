//! One file per FMU: the model behind each FMU, over the [`Model`](crate::model::Model) trait.

/// The LuGre parameters from a values array, for a model whose `Var` has the contract's
/// names sigma0, sigma1, sigma2, T_c, T_s, qdot_s, stribeck_exponent (both FMUs do).
macro_rules! lugre_params_from {
    ($values:expr, $var:ident) => {
        $crate::plant::lugre::LuGreParams {
            stiffness: $values[$var::sigma0.index()],
            damping: $values[$var::sigma1.index()],
            viscous: $values[$var::sigma2.index()],
            coulomb: $values[$var::T_c.index()],
            stiction: $values[$var::T_s.index()],
            stribeck_velocity: $values[$var::qdot_s.index()],
            stribeck_exponent: $values[$var::stribeck_exponent.index()],
        }
    };
}

pub mod friction_controller;
pub mod inert;
pub mod lugre_ball_screw;

pub use friction_controller::FrictionController;
pub use lugre_ball_screw::LuGreBallScrew;
