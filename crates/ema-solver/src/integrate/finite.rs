//! Non-finite values met inside a step: found, located, and turned into the error that names
//! the state.

use super::error::SolverError;
use crate::system::OdeSystem;

/// Index of the first NaN or infinite entry.
pub(super) fn first_non_finite(values: &[f64]) -> Option<usize> {
    values.iter().position(|value| !value.is_finite())
}

/// A non-finite value met inside a step: which component, and at which evaluation time.
#[derive(Debug, Clone, Copy)]
pub(super) struct NonFinite {
    pub(super) index: usize,
    pub(super) time: f64,
}

impl NonFinite {
    pub(super) fn into_error<S: OdeSystem + ?Sized>(self, system: &S, step: f64) -> SolverError {
        SolverError::NonFiniteState {
            time: self.time,
            step,
            state: system.state_name(self.index).to_owned(),
        }
    }
}

/// Fails with the first non-finite entry of `values`, attributed to evaluation time `time`.
pub(super) fn ensure_finite(values: &[f64], time: f64) -> Result<(), NonFinite> {
    match first_non_finite(values) {
        Some(index) => Err(NonFinite { index, time }),
        None => Ok(()),
    }
}
