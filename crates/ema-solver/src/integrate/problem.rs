//! What to integrate: the time span, the initial state and the breakpoints, and the checks
//! that do not depend on the method.

use super::breakpoints::just_after;
use super::error::SolverError;
use super::finite::first_non_finite;
use crate::system::OdeSystem;

/// What to integrate.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// Start time, s.
    pub start_time: f64,
    /// End time, s (> `start_time`).
    pub end_time: f64,
    /// State at `start_time` (length = the system's dimension).
    pub initial_state: &'a [f64],
    /// Times where the right-hand side jumps (e.g. a step command), sorted ascending; times
    /// outside the open time span are ignored. Both methods land exactly on each and restart
    /// there instead of stepping across: the stages of the step that ends on a breakpoint are
    /// evaluated at most just before it, the first stage of the next step just after it, so
    /// the side on which the system puts the breakpoint itself (`t < b` or `t <= b`) does not
    /// matter.
    pub breakpoints: &'a [f64],
}

/// Checks what does not depend on the method: the time span, the breakpoints and the initial
/// state.
pub(super) fn check_problem<S: OdeSystem + ?Sized>(
    system: &S,
    problem: &Problem<'_>,
) -> Result<(), SolverError> {
    if !problem.start_time.is_finite() {
        return Err(SolverError::InvalidOption {
            name: "start_time",
            value: problem.start_time,
            allowed: "finite",
        });
    }
    if !(problem.end_time.is_finite() && problem.end_time > problem.start_time) {
        return Err(SolverError::InvalidOption {
            name: "end_time",
            value: problem.end_time,
            allowed: "finite and > start_time",
        });
    }
    let expected = system.dimension();
    if problem.initial_state.len() != expected {
        return Err(SolverError::DimensionMismatch {
            expected,
            given: problem.initial_state.len(),
        });
    }
    let mut previous = f64::NEG_INFINITY;
    for &breakpoint in problem.breakpoints {
        // A NaN would silently disable every later breakpoint.
        if breakpoint.is_nan() || breakpoint < previous {
            return Err(SolverError::InvalidOption {
                name: "breakpoints",
                value: breakpoint,
                allowed: "sorted ascending, not NaN",
            });
        }
        previous = breakpoint;
    }
    if let Some(index) = first_non_finite(problem.initial_state) {
        return Err(SolverError::NonFiniteState {
            time: problem.start_time,
            step: 0.0,
            state: system.state_name(index).to_owned(),
        });
    }
    Ok(())
}

/// Where the derivative at the start time is evaluated: just after it when a breakpoint sits
/// there, for the same reason as after any other breakpoint.
pub(super) fn start_evaluation_time(problem: &Problem<'_>) -> f64 {
    if problem.breakpoints.contains(&problem.start_time) {
        just_after(problem.start_time)
    } else {
        problem.start_time
    }
}
