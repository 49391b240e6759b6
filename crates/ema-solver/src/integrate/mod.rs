//! Time integration of an [`OdeSystem`]: the problem, the sampling, the observer, the errors,
//! and the methods — an adaptive Dormand–Prince 5(4) with PI step-size control and dense output
//! ([`DormandPrince`]), and a classical fixed-step Runge–Kutta 4 ([`Rk4`]).
//!
//! Problems are kept apart from solvers: a [`Problem`] says what to integrate (time span,
//! initial state, breakpoints where the right-hand side is discontinuous); an [`Integrator`]
//! says how; a [`Sampling`] says when the [`Observer`] is shown the state. Samples come from the
//! method's interpolant, so they cost no extra steps and their accuracy matches the method.

use crate::system::OdeSystem;
use thiserror::Error;

mod dopri5;
mod rk4;

pub use dopri5::{AdaptiveOptions, DormandPrince};
pub use rk4::{FixedStepOptions, Rk4};

/// What to integrate.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// Start time, s.
    pub start_time: f64,
    /// End time, s (> `start_time`).
    pub end_time: f64,
    /// State at `start_time` (length = the system's dimension).
    pub initial_state: &'a [f64],
    /// Times where the right-hand side jumps (e.g. a step command), sorted ascending. The
    /// adaptive method lands exactly on each and restarts there instead of stepping across.
    pub breakpoints: &'a [f64],
}

/// When the observer is shown the state.
#[derive(Debug, Clone, PartialEq)]
pub enum Sampling {
    /// Every `interval` seconds from the start time, `start + k·interval ≤ end` (k = 0, 1, …),
    /// computed as `start + k·interval` (no accumulated round-off).
    Uniform {
        /// Sampling interval, s (> 0).
        interval: f64,
    },
    /// At the given times (sorted ascending, inside the time span).
    Times(Vec<f64>),
    /// At the start and after every accepted step.
    EveryStep,
}

/// Receives the sampled trajectory.
pub trait Observer {
    /// Called once per sample with the time and the state there.
    fn observe(&mut self, time: f64, state: &[f64]);
}

impl<F: FnMut(f64, &[f64])> Observer for F {
    fn observe(&mut self, time: f64, state: &[f64]) {
        self(time, state)
    }
}

/// What a solve cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Statistics {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (adaptive methods only).
    pub rejected_steps: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: usize,
}

/// The end of a successful solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// What the solve cost.
    pub statistics: Statistics,
    /// Time reached (= the problem's end time).
    pub final_time: f64,
    /// State at `final_time`.
    pub final_state: Vec<f64>,
}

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
        state: &'static str,
    },
    /// A state or a derivative became NaN or infinite.
    #[error("non-finite value in state `{state}` at t = {time} s (step {step} s)")]
    NonFiniteState {
        /// Time of the step that produced it, s.
        time: f64,
        /// The step size, s.
        step: f64,
        /// The first non-finite state.
        state: &'static str,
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

/// A time-integration method.
pub trait Integrator {
    /// Integrates `system` over `problem`, showing `observer` the state at the `sampling`
    /// times.
    fn solve<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &self,
        system: &S,
        problem: &Problem<'_>,
        sampling: &Sampling,
        observer: &mut O,
    ) -> Result<Solution, SolverError>;
}
