//! One file per FMU: the model behind each FMU, over the [`Model`](crate::model::Model) trait.

pub mod lugre_ball_screw;

pub use lugre_ball_screw::LuGreBallScrew;
