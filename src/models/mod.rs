//! One file per FMU: the model behind each FMU, over the [`Model`](crate::model::Model) trait.

pub mod friction_controller;
pub mod inert;
pub mod lugre_ball_screw;

pub use friction_controller::FrictionController;
pub use lugre_ball_screw::LuGreBallScrew;
