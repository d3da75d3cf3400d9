//! The plant of the paper: LuGre friction ([`lugre`], eqs. 2-7) on a ball-screw shaft
//! ([`ball_screw`], eq. 1), and the two plant cases of the study ([`cases`]).

pub mod ball_screw;
pub mod cases;
pub mod lugre;

pub use ball_screw::{BallScrew, DrivenShaft, ShaftState};
