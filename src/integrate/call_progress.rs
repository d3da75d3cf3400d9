//! One call of an adaptive integrator over `[0, h]`.

use super::IntegrationError;
use crate::finite::all_finite;

/// Smallest sub-step, relative to the call length `h`.
const MIN_RELATIVE_STEP: f64 = 1e-14;

/// One call of an adaptive integrator over `[0, h]`: where it stands, how many sub-steps it
/// tried, why the last one failed. Shared by
/// [`Dopri5Ros4`](super::dopri5_ros4::Dopri5Ros4) and the tests' `Dopri5`.
pub struct CallProgress {
    h: f64,
    /// Time covered by the accepted sub-steps.
    pub elapsed: f64,
    min_step: f64,
    attempts: u64,
    max_attempts: u64,
    /// The last rejection came from a non-finite trial (reported as NonFinite on underflow).
    pub last_failure_nonfinite: bool,
}

impl CallProgress {
    /// Checks the call's arguments; `None` when there is nothing to do (h == 0).
    pub fn start<const N: usize>(x: &[f64; N], h: f64, max_attempts: u64) -> Result<Option<Self>, IntegrationError> {
        if h.is_nan() || !all_finite(x) {
            return Err(IntegrationError::NonFinite);
        }
        if h < 0.0 {
            return Err(IntegrationError::StepSizeUnderflow);
        }
        if h == 0.0 {
            return Ok(None);
        }
        if h.is_infinite() {
            return Err(IntegrationError::TooManySteps);
        }
        Ok(Some(CallProgress {
            h,
            elapsed: 0.0,
            min_step: MIN_RELATIVE_STEP * h,
            attempts: 0,
            max_attempts,
            last_failure_nonfinite: false,
        }))
    }

    /// What is left of the call.
    pub fn remaining(&self) -> f64 {
        self.h - self.elapsed
    }

    /// The next sub-step for the `proposed` size, and whether it ends the call: stretched by up
    /// to 1 % to reach the end, the rest split in two rather than leaving a sliver. Refuses a
    /// step below the resolution of time and more than `max_attempts` tries.
    pub fn next_step(&mut self, proposed: f64) -> Result<(f64, bool), IntegrationError> {
        let remaining = self.remaining();
        let (step, is_last) = if proposed * 1.01 >= remaining {
            (remaining, true)
        } else if proposed * 2.0 > remaining {
            (0.5 * remaining, false)
        } else {
            (proposed, false)
        };
        if step < self.min_step {
            return Err(if self.last_failure_nonfinite {
                IntegrationError::NonFinite
            } else {
                IntegrationError::StepSizeUnderflow
            });
        }
        self.attempts += 1;
        if self.attempts > self.max_attempts {
            return Err(IntegrationError::TooManySteps);
        }
        Ok((step, is_last))
    }
}
