//! Why a solve failed: when, in which state, and why.

use thiserror::Error;

/// Why a solve failed: each variant says when, in which state and why.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// A solver option or the problem is not usable.
    #[error("solver option `{name}` = {value} is out of range: allowed {allowed}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The initial state does not have the system's dimension.
    #[error("initial state has {given} entries but the system has {expected} states")]
    DimensionMismatch {
        /// States of the system.
        expected: usize,
        /// Entries given.
        given: usize,
    },
    /// The step size needed for the tolerance fell below what floating point resolves.
    #[error(
        "step size underflow at t = {time} s: step {step} s is too small; the error is \
         dominated by state `{state}`"
    )]
    StepSizeUnderflow {
        /// Time reached, s.
        time: f64,
        /// The step size that was too small, s.
        step: f64,
        /// The state with the largest weighted error.
        state: String,
    },
    /// A state or a derivative became NaN or infinite.
    #[error("non-finite value in state `{state}` at t = {time} s (step {step} s)")]
    NonFiniteState {
        /// Time of the evaluation that produced it (the stage time inside the step that was
        /// being taken, or the start time for a bad initial state), s.
        time: f64,
        /// The step size, s.
        step: f64,
        /// The first non-finite state.
        state: String,
    },
    /// More steps were needed than allowed.
    #[error("step budget of {max_steps} steps exceeded at t = {time} s (last step {step} s)")]
    StepBudgetExceeded {
        /// Time reached, s.
        time: f64,
        /// The last step size, s.
        step: f64,
        /// The budget.
        max_steps: usize,
    },
    /// The run was stopped by [`interrupt::request`](super::interrupt::request) (Ctrl-C in Python,
    /// a signal).
    #[error("interrupted at t = {time} s (last step {step} s)")]
    Interrupted {
        /// Time reached, s.
        time: f64,
        /// The last step size, s.
        step: f64,
    },
    /// The wall-clock budget ran out.
    #[error("wall-clock budget of {limit_s} s exceeded at t = {time} s (last step {step} s)")]
    WallClockExceeded {
        /// Time reached, s.
        time: f64,
        /// The last step size, s.
        step: f64,
        /// The budget, s.
        limit_s: f64,
    },
}
