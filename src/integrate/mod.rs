//! Integrators for small fixed-size ODE systems, and what they share.
//!
//! - [`dopri5_ros4::Dopri5Ros4`]: the plant FMU's integrator, DOPRI5 (explicit, order 5) where
//!   the system is not stiff, the L-stable Rosenbrock ROS4 ([`rosenbrock`]) where it is;
//! - [`dormand_prince`]: one Dormand-Prince 5(4) step and the starting step;
//! - [`call_progress`]: the bookkeeping of one call over `[0, h]`.
//!
//! A plain adaptive DOPRI5 without stiffness switching (`Dopri5`) serves the tests and the
//! benchmarks only: it lives in tests/common/dopri5.rs.

pub mod call_progress;
pub mod dopri5_ros4;
pub mod dormand_prince;
pub mod rosenbrock;

/// Right-hand side of an autonomous ODE x' = f(x) (inputs are held constant over a call).
pub trait OdeSystem<const N: usize> {
    fn derivative(&self, x: &[f64; N]) -> [f64; N];

    /// f(x), given `earlier` = f(x) as evaluated at the same x by an earlier system (the previous
    /// call's, whose inputs may differ). Bit for bit equal to [`derivative`](Self::derivative);
    /// systems whose inputs enter simply override it to skip the state-dependent work (the plant
    /// re-uses zdot and with it the Stribeck curve's `exp`).
    fn derivative_from_earlier(&self, x: &[f64; N], _earlier: &[f64; N]) -> [f64; N] {
        self.derivative(x)
    }
}

/// An [`OdeSystem`] that also gives its Jacobian `df/dx`, for linearly implicit methods
/// ([`ros4_step`](rosenbrock::ros4_step), [`Dopri5Ros4`](dopri5_ros4::Dopri5Ros4)).
pub trait OdeJacobian<const N: usize>: OdeSystem<N> {
    fn jacobian(&self, x: &[f64; N]) -> nalgebra::SMatrix<f64, N, N>;

    /// Both at one point; override when they share work (the plant's share one `exp`). The
    /// derivative must be [`OdeSystem::derivative`]'s bit for bit.
    fn derivative_with_jacobian(&self, x: &[f64; N]) -> ([f64; N], nalgebra::SMatrix<f64, N, N>) {
        (self.derivative(x), self.jacobian(x))
    }

    /// The Jacobian does not depend on what may change between integration calls (the inputs):
    /// J at the end of one call serves as J at the start of the next. The plant's torque enters
    /// additively, so its state Jacobian is a function of the state alone.
    const JACOBIAN_IGNORES_INPUTS: bool = false;
}

/// Why an integrator's `advance` failed. The state is left unchanged in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The state or its derivative is not finite (NaN or infinite), or `h` is NaN.
    NonFinite,
    /// The step size needed to meet the tolerance fell below `1e-14*h` (or `h` < 0).
    StepSizeUnderflow,
    /// More than `max_steps_per_call` sub-steps were attempted within one call.
    TooManySteps,
}

impl core::fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            IntegrationError::NonFinite => "state or derivative not finite",
            IntegrationError::StepSizeUnderflow => "step size underflow",
            IntegrationError::TooManySteps => "too many integration steps in one call",
        })
    }
}

impl std::error::Error for IntegrationError {}

/// The integrator's state between calls (see [`Dopri5Ros4::memory`](dopri5_ros4::Dopri5Ros4::memory)).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct StepMemory {
    pub suggested_step: Option<f64>,
    pub previous_error: f64,
    pub stats: StepStats,
}

impl StepMemory {
    /// Refuses values the step controller could not have made (a restored FMU state).
    pub fn validate(&self) -> Result<(), String> {
        if let Some(h) = self.suggested_step {
            if !(h.is_finite() && h > 0.0) {
                return Err(format!("integrator suggested step {h} must be finite and > 0"));
            }
        }
        if !(self.previous_error.is_finite() && self.previous_error > 0.0) {
            return Err(format!("integrator error memory {} must be finite and > 0", self.previous_error));
        }
        Ok(())
    }
}

/// A one-state system with a constant slope 1 and a zero Jacobian, for the integrators' tests.
#[cfg(test)]
pub(crate) struct Clock;

#[cfg(test)]
impl OdeSystem<1> for Clock {
    fn derivative(&self, _x: &[f64; 1]) -> [f64; 1] {
        [1.0]
    }
}

#[cfg(test)]
impl OdeJacobian<1> for Clock {
    fn jacobian(&self, _x: &[f64; 1]) -> nalgebra::SMatrix<f64, 1, 1> {
        nalgebra::SMatrix::zeros()
    }
}

/// Cumulative work counters (for benchmarks and tests).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Sub-steps whose error estimate met the tolerance.
    pub accepted_steps: u64,
    /// Sub-steps that were retried with a smaller step.
    pub rejected_steps: u64,
    /// Calls of [`OdeSystem::derivative`].
    pub evaluations: u64,
}
