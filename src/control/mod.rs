//! Controller math of section 2 of the paper (no FMI here): plain, deterministic,
//! allocation-free in the per-sample path.
//!
//! - [`reference`](mod@reference): the paper's desired trajectory with analytic derivatives (misprint 1);
//! - [`sliding_surface`]: tracking error (eq. 10), integral sliding surface (eq. 9), anti-windup;
//! - [`laws`]: the SMC / SOB / SOB+RFNR laws (eqs. 11, 20, 34) and saturation;
//! - [`observer`]: the robust friction state observer (eqs. 37-38, misprint 2);
//! - [`rfnn`]: the 2-5-5-1 recurrent fuzzy neural network and its learning law (eqs. 21-33);
//! - [`adaptive`]: the approximation-error estimator (eq. 41, misprint 3);
//! - [`bandwidth_cap`]: the gains as the sample period allows them (docs/sampling.md);
//! - [`controller`]: [`FrictionController`], everything tied together per sample;
//! - [`prediction`], [`delayed`]: the one-sample computation delay with a predicted shaft state;
//! - [`velocity`]: where the velocity comes from: the input, a difference of q, or an observer;
//! - [`rigid_shaft`]: the exact discretisation of the nominal rigid body they and the baselines use;
//! - beyond the paper: [`disturbance_observer`] (mode 3), [`pid`] (mode 4), [`friction_map`] (mode 5).

pub mod adaptive;
pub mod bandwidth_cap;
pub mod controller;
pub mod delayed;
pub mod disturbance_observer;
pub mod encoder;
pub mod friction_map;
pub mod laws;
pub mod observer;
pub mod pid;
pub mod prediction;
pub mod reference;
pub mod rigid_shaft;
pub mod rfnn;
pub mod sliding_surface;
pub mod velocity;

pub use controller::{ControlOutput, ControllerParams, FrictionController};
pub use laws::Mode;
pub use reference::{paper_reference, ReferenceSample, ReferenceSource};

#[cfg(test)]
mod closed_loop_tests;
