//! Time integration of an [`OdeSystem`]: the problem, the sampling, the observer, the errors,
//! and the methods.
//!
//! Problems are kept apart from solvers: a [`Problem`] says what to integrate (time span,
//! initial state, breakpoints where the right-hand side is discontinuous); an [`Integrator`]
//! says how; a [`Sampling`] says when the [`Observer`] is shown the state. Samples come from the
//! method's interpolant, so they cost no extra steps and their accuracy matches the method.
//!
//! Each method is a struct of parts driven by one shared stepper: the adaptive ones
//! ([`DormandPrince`], [`TrBdf2`]) implement the `driver` module's `StepMethod` (tableau and
//! work buffers, one attempted step, its acceptance, its dense output; the implicit ones add
//! their Jacobian and factorisation policy) and the `driver` module's stepper owns the rest of
//! a step (the error-per-step controller, the switching functions, budgets, the wall clock,
//! the typed errors); the fixed-step ones ([`Rk4`], [`LinearlyImplicit`]) implement the
//! `fixed` module's `FixedStepMethod` and step in its stepper. Both steppers are
//! [`Resumable`]: [`Integrator::start`] gives one, and [`Integrator::solve`] is the one loop
//! over it (breakpoints, restarts, sampling). [`Rosenbrock`] adds its step spreading,
//! factorisation hold and step ceiling through the shared stepper's hooks. The
//! `dense` module holds the Jacobian (exact from [`OdeSystem::jacobian`] or by forward
//! differences) and the iteration matrix `I − γhJ`, inverted in place by Gauss–Jordan
//! elimination or, for a large model whose states couple to few others, factorised by faer's
//! sparse LU (the `sparse` module; [`LinearSolver`] chooses, the statistics say which ran);
//! [`Observer::observe_attempt`] shows every attempted step and what limited it.
//!
//! | method | kind | order | use |
//! |---|---|---|---|
//! | [`Automatic`] | DOPRI5 or TR-BDF2, chosen from the Jacobian at the start and the span | – | the default |
//! | [`DormandPrince`] | explicit, adaptive | 5(4) | non-stiff runs |
//! | [`TrBdf2`] | L-stable ESDIRK, simplified Newton, adaptive | 2(3) | stiff runs |
//! | [`Rosenbrock`] | L-stable Rosenbrock–W (ROS34PW2), adaptive | 3(2) | stiff runs |
//! | [`Rk4`] / [`Rk4Stepper`] | explicit, fixed step | 4 | hardware in the loop, small steps |
//! | [`LinearlyImplicit`] / [`Ros2Stepper`] | L-stable Rosenbrock–W (ROS2), fixed step, frozen Jacobian | 2 | hardware in the loop, stiff plant at a large step |

use crate::system::OdeSystem;
use thiserror::Error;

mod automatic;
mod dense;
mod dopri5;
mod driver;
mod fixed;
mod resume;
mod rk4;
mod rosenbrock;
mod sensitivity;
mod sparse;
mod trbdf2;
mod trbdf2_tableau;

pub use automatic::{Automatic, AutomaticStepper, Choice, STIFF_STEP_THRESHOLD};
pub use dense::{LinearSolver, SPARSE_MAX_DENSITY, SPARSE_MIN_STATES};
pub use dopri5::{DormandPrince, DormandPrinceStepper};
pub use driver::AdaptiveOptions;
pub use fixed::{LinearlyImplicit, LinearlyImplicitOptions, LinearlyImplicitStepper, Ros2Stepper};
pub use resume::{Integrator, Resumable, Start, Stop};
pub use rk4::{FixedStepOptions, Rk4, Rk4Resumable, Rk4Stepper};
pub use rosenbrock::{Rosenbrock, RosenbrockOptions, RosenbrockStepper};
pub use trbdf2::{MAX_NEWTON_ITERATIONS, TrBdf2, TrBdf2Options, TrBdf2Stepper};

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

/// When the observer is shown the state.
#[derive(Debug, Clone, PartialEq)]
pub enum Sampling {
    /// Every `interval` seconds from the start time, `start + k·interval ≤ end` (k = 0, 1, …),
    /// computed as `start + k·interval` (no accumulated round-off). The end time is a sample
    /// when it lies on the grid to within `1e-9·interval`.
    Uniform {
        /// Sampling interval, s (> 0).
        interval: f64,
    },
    /// At the given times (strictly ascending, inside the closed time span).
    Times(Vec<f64>),
    /// At the start and after every accepted step.
    EveryStep,
    /// The uniform grid of [`Sampling::Uniform`] through [`Observer::observe`], and the end of
    /// every accepted step that is not a grid point through [`Observer::observe_step`]: for
    /// metrics such as maxima that must see every accepted step as well as the grid.
    UniformAndSteps {
        /// Sampling interval of the grid, s (> 0).
        interval: f64,
    },
}

/// Receives the sampled trajectory.
pub trait Observer {
    /// Called once per sample with the time and the state there.
    fn observe(&mut self, time: f64, state: &[f64]);

    /// Called, with [`Sampling::UniformAndSteps`] only, with the end of every accepted step
    /// that is not also a grid point (so no time is shown twice). By default it is ignored:
    /// an observer that wants the step ends overrides it.
    fn observe_step(&mut self, time: f64, state: &[f64]) {
        let _ = (time, state);
    }

    /// Called by the adaptive methods after every attempted step from `time` of size `step`,
    /// with its outcome: what limits the step size, for diagnostics. By default it is ignored.
    fn observe_attempt(&mut self, time: f64, step: f64, outcome: StepOutcome) {
        let _ = (time, step, outcome);
    }
}

/// What became of an attempted step of an adaptive method (see [`Observer::observe_attempt`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// Accepted with the weighted error norm `error` (at most 1), dominated by state
    /// `dominant` (its index).
    Accepted {
        /// The weighted RMS error norm.
        error: f64,
        /// The state with the largest weighted error.
        dominant: usize,
    },
    /// Rejected for its error (above 1, or NaN), dominated by state `dominant`.
    Rejected {
        /// The weighted RMS error norm.
        error: f64,
        /// The state with the largest weighted error.
        dominant: usize,
    },
    /// Not computed: the implicit stages did not converge or the iteration matrix was
    /// singular.
    NotSolved,
}

impl<F: FnMut(f64, &[f64])> Observer for F {
    fn observe(&mut self, time: f64, state: &[f64]) {
        self(time, state)
    }
}

/// What a solve cost (serialised as a plain solve's counts, the accepted steps as `steps`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Statistics {
    /// Accepted steps.
    #[serde(rename = "steps")]
    pub accepted_steps: usize,
    /// Rejected steps (adaptive methods only): attempts not accepted, for their error or
    /// for stages not solved.
    pub rejected_steps: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: usize,
    /// Evaluations of the Jacobian (implicit methods only; those by finite differences also
    /// count their right-hand-side evaluations in `rhs_evaluations`).
    pub jacobian_evaluations: usize,
    /// Factorisations of the iteration matrix `I − γhJ` (implicit methods only).
    pub factorisations: usize,
    /// Of those, the factorisations by the sparse LU (see [`LinearSolver`]).
    pub sparse_factorisations: usize,
    /// Evaluations of a sensitivity equation's right-hand side
    /// ([`crate::system::OdeSystem::sensitivity_rhs`], one per parameter and stage
    /// iteration; none without sensitivities).
    #[serde(skip)]
    pub sensitivity_evaluations: usize,
    /// Factorisations of `I − γhJ` with the exact Jacobian at a stage point, for the
    /// sensitivity stages the state's iteration matrix did not solve (their Jacobians are
    /// counted in `jacobian_evaluations`).
    #[serde(skip)]
    pub sensitivity_factorisations: usize,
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
    /// The run was stopped by [`interrupt::request`] (Ctrl-C in Python, a signal).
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

// ---------------------------------------------------------------------------------------------
// Shared by the methods: problem checks, the breakpoint and sample cursors, non-finite scans.
// ---------------------------------------------------------------------------------------------

/// Checks what does not depend on the method: the time span, the breakpoints and the initial
/// state.
fn check_problem<S: OdeSystem + ?Sized>(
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
fn start_evaluation_time(problem: &Problem<'_>) -> f64 {
    if problem.breakpoints.contains(&problem.start_time) {
        just_after(problem.start_time)
    } else {
        problem.start_time
    }
}

/// Index of the first NaN or infinite entry.
fn first_non_finite(values: &[f64]) -> Option<usize> {
    values.iter().position(|value| !value.is_finite())
}

/// A non-finite value met inside a step: which component, and at which evaluation time.
#[derive(Debug, Clone, Copy)]
struct NonFinite {
    index: usize,
    time: f64,
}

impl NonFinite {
    fn into_error<S: OdeSystem + ?Sized>(self, system: &S, step: f64) -> SolverError {
        SolverError::NonFiniteState {
            time: self.time,
            step,
            state: system.state_name(self.index).to_owned(),
        }
    }
}

/// Fails with the first non-finite entry of `values`, attributed to evaluation time `time`.
fn ensure_finite(values: &[f64], time: f64) -> Result<(), NonFinite> {
    match first_non_finite(values) {
        Some(index) => Err(NonFinite { index, time }),
        None => Ok(()),
    }
}

/// The largest float below `time`. A step that lands on a breakpoint evaluates its last stages
/// here, so that they see the right-hand side before the jump whichever way the system writes
/// its comparison (`t < b` or `t <= b`).
fn just_before(time: f64) -> f64 {
    if !time.is_finite() {
        time
    } else if time > 0.0 {
        f64::from_bits(time.to_bits() - 1)
    } else if time == 0.0 {
        -f64::from_bits(1)
    } else {
        f64::from_bits(time.to_bits() + 1)
    }
}

/// The smallest float above `time`: where the derivative is re-evaluated after a breakpoint, so
/// that it sees the right-hand side after the jump.
fn just_after(time: f64) -> f64 {
    -just_before(-time)
}

/// Walks the sorted breakpoints strictly inside the time span.
#[derive(Debug)]
struct Breakpoints<'a> {
    times: &'a [f64],
    next: usize,
}

impl<'a> Breakpoints<'a> {
    fn new(times: &'a [f64]) -> Self {
        Self { times, next: 0 }
    }

    /// The next time the method must land on after `time`: the first breakpoint after it, or
    /// `end`; and whether that is a breakpoint.
    fn next_stop(&mut self, time: f64, end: f64) -> (f64, bool) {
        while self.times.get(self.next).is_some_and(|&b| b <= time) {
            self.next += 1;
        }
        match self.times.get(self.next) {
            Some(&b) if b < end => (b, true),
            _ => (end, false),
        }
    }
}

/// Relative slack with which the end time counts as a point of a uniform sampling grid.
const GRID_END_SLACK: f64 = 1e-9;

/// The sample times still to be shown to the observer.
#[derive(Debug)]
enum SampleCursor<'s> {
    Uniform {
        start: f64,
        end: f64,
        interval: f64,
        /// Index of the last grid point (`start + last·interval ≲ end`).
        last: u64,
        next: u64,
        /// Whether every accepted step end is shown too ([`Sampling::UniformAndSteps`]).
        steps: bool,
    },
    Times {
        times: &'s [f64],
        next: usize,
    },
    EveryStep,
}

impl<'s> SampleCursor<'s> {
    fn new(sampling: &'s Sampling, start: f64, end: f64) -> Result<Self, SolverError> {
        match sampling {
            Sampling::Uniform { interval } | Sampling::UniformAndSteps { interval } => {
                let interval = *interval;
                let points = (end - start) / interval + GRID_END_SLACK;
                // The grid index is kept exact in f64 arithmetic (≤ 2^53).
                if !(interval.is_finite() && interval > 0.0 && points < 9.0e15) {
                    return Err(SolverError::InvalidOption {
                        name: "sampling interval",
                        value: interval,
                        allowed: "finite, > 0 and at most 9e15 samples over the time span",
                    });
                }
                Ok(Self::Uniform {
                    start,
                    end,
                    interval,
                    // `points` is finite, non-negative and below 2^53: the cast is exact.
                    last: points.floor() as u64,
                    next: 0,
                    steps: matches!(sampling, Sampling::UniformAndSteps { .. }),
                })
            }
            Sampling::Times(times) => {
                let mut previous = f64::NEG_INFINITY;
                for &time in times {
                    if !(time > previous && time >= start && time <= end) {
                        return Err(SolverError::InvalidOption {
                            name: "sampling times",
                            value: time,
                            allowed: "strictly ascending, within [start_time, end_time]",
                        });
                    }
                    previous = time;
                }
                Ok(Self::Times { times, next: 0 })
            }
            Sampling::EveryStep => Ok(Self::EveryStep),
        }
    }

    /// The next sample time not yet shown (`None` when done, and always for `EveryStep`).
    fn peek(&self) -> Option<f64> {
        match *self {
            Self::Uniform {
                start,
                end,
                interval,
                last,
                next,
                ..
            } => {
                if next > last {
                    return None;
                }
                // Multiplied, not accumulated, so the grid carries no round-off drift.
                let time = start + next as f64 * interval;
                if next == last && (end - time).abs() <= GRID_END_SLACK * interval {
                    Some(end)
                } else {
                    Some(time.min(end))
                }
            }
            Self::Times { times, next } => times.get(next).copied(),
            Self::EveryStep => None,
        }
    }

    fn advance(&mut self) {
        match self {
            Self::Uniform { next, .. } => *next += 1,
            Self::Times { next, .. } => *next += 1,
            Self::EveryStep => {}
        }
    }

    /// Shows the samples at the start time.
    fn emit_start<O: Observer + ?Sized>(&mut self, observer: &mut O, time: f64, state: &[f64]) {
        if matches!(self, Self::EveryStep) {
            observer.observe(time, state);
            return;
        }
        while let Some(sample) = self.peek() {
            if sample > time {
                break;
            }
            observer.observe(time, state);
            self.advance();
        }
    }

    /// Shows the samples in `(t0, end]` of an accepted step ending at `end` in `state`;
    /// `interpolate(time, out)` writes the method's interpolant into `out`.
    fn emit_step<O: Observer + ?Sized>(
        &mut self,
        observer: &mut O,
        end: f64,
        state: &[f64],
        out: &mut [f64],
        mut interpolate: impl FnMut(f64, &mut [f64]),
    ) {
        if matches!(self, Self::EveryStep) {
            observer.observe(end, state);
            return;
        }
        let mut end_shown = false;
        while let Some(sample) = self.peek() {
            if sample > end {
                break;
            }
            if sample == end {
                // The step end itself is exact: no interpolation round-off.
                observer.observe(end, state);
                end_shown = true;
            } else {
                interpolate(sample, out);
                observer.observe(sample, out);
            }
            self.advance();
        }
        if !end_shown && matches!(self, Self::Uniform { steps: true, .. }) {
            observer.observe_step(end, state);
        }
    }
}

/// The wall-clock budget, read only every [`WallClock::CHECK_EVERY`] steps because
/// `Instant::now` is a system call on some platforms.
#[derive(Debug)]
struct WallClock {
    started: std::time::Instant,
    limit_s: f64,
}

impl WallClock {
    const CHECK_EVERY: usize = 256;

    fn new(limit_s: Option<f64>) -> Option<Self> {
        limit_s.map(|limit_s| Self {
            started: std::time::Instant::now(),
            limit_s,
        })
    }

    /// Fails when the budget is spent or an interruption was requested; `steps` is the number
    /// of steps taken so far.
    fn check(clock: Option<&Self>, steps: usize, time: f64, step: f64) -> Result<(), SolverError> {
        if steps.is_multiple_of(Self::CHECK_EVERY) && interrupt::requested() {
            return Err(SolverError::Interrupted { time, step });
        }
        match clock {
            Some(clock)
                if steps.is_multiple_of(Self::CHECK_EVERY)
                    && clock.started.elapsed().as_secs_f64() > clock.limit_s =>
            {
                Err(SolverError::WallClockExceeded {
                    time,
                    step,
                    limit_s: clock.limit_s,
                })
            }
            _ => Ok(()),
        }
    }
}

/// Stopping every run of the process from outside: a caller that must honour Ctrl-C (the
/// Python bindings) or a signal requests it, every integration in progress then fails with
/// [`SolverError::Interrupted`] within 256 steps, and so does every one started until the
/// request is withdrawn.
///
/// It is process-wide because the runs to stop are on threads the requester does not know
/// (rayon's workers of a sweep or a Monte Carlo study); a request is an event for the whole
/// process, as the signal that causes it is.
pub mod interrupt {
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Requests outstanding: a count, so that two callers interrupting at once each withdraw
    /// only their own.
    static REQUESTS: AtomicUsize = AtomicUsize::new(0);

    /// Requests that every run stop, until the returned guard is dropped.
    #[must_use = "the request is withdrawn when the guard is dropped"]
    pub fn request() -> Request {
        REQUESTS.fetch_add(1, Ordering::SeqCst);
        Request { _private: () }
    }

    /// Whether a stop is requested. Cheap (one atomic load): a loop over samples may call it
    /// before each.
    pub fn requested() -> bool {
        REQUESTS.load(Ordering::Relaxed) > 0
    }

    /// An outstanding request; dropping it withdraws it.
    #[derive(Debug)]
    pub struct Request {
        _private: (),
    }

    impl Drop for Request {
        fn drop(&mut self) {
            REQUESTS.fetch_sub(1, Ordering::SeqCst);
        }
    }
}

/// Checks an optional positive limit such as a wall-clock budget.
fn check_positive(
    name: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<(), SolverError> {
    if value > 0.0 && !value.is_nan() {
        Ok(())
    } else {
        Err(SolverError::InvalidOption {
            name,
            value,
            allowed,
        })
    }
}

/// Root mean square of `values[i] / (atol + rtol·|reference[i]|)`: the error norm both adaptive
/// methods control.
fn weighted_rms(values: &[f64], reference: &[f64], relative: f64, absolute: f64) -> f64 {
    let sum: f64 = values
        .iter()
        .zip(reference)
        .map(|(&v, &r)| {
            let scaled = v / (absolute + relative * r.abs());
            scaled * scaled
        })
        .sum();
    (sum / values.len().max(1) as f64).sqrt()
}

/// Hairer's initial step (Solving ODEs I, II.4): a step for which an explicit Euler step would
/// have a local error of about 1 % of the tolerance, judged from the first derivative `slope`
/// at `(t, x)` and a second one estimated by one probe evaluation. `root` turns the curvature
/// estimate into a step for the method's error order (`v^(1/(q+1))`). `probe_state` and
/// `probe_slope` are scratch of the state's length.
#[allow(clippy::too_many_arguments)]
fn hairer_initial_step<S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    (x, slope): (&[f64], &[f64]),
    (probe_state, probe_slope): (&mut [f64], &mut [f64]),
    room: f64,
    (relative, absolute, max_step): (f64, f64, f64),
    root: fn(f64) -> f64,
    evaluations: &mut usize,
) -> f64 {
    let state_size = weighted_rms(x, x, relative, absolute);
    let slope_size = weighted_rms(slope, x, relative, absolute);
    let mut h0 = if state_size < 1e-5 || slope_size < 1e-5 {
        1e-6
    } else {
        0.01 * state_size / slope_size
    };
    h0 = h0.min(max_step).min(room);

    for ((s, &xi), &f) in probe_state.iter_mut().zip(x).zip(slope) {
        *s = xi + h0 * f;
    }
    system.rhs(t + h0, probe_state, probe_slope);
    *evaluations += 1;
    for (d, &f) in probe_slope.iter_mut().zip(slope) {
        *d -= f;
    }
    let curvature = weighted_rms(probe_slope, x, relative, absolute) / h0;
    if !curvature.is_finite() {
        // The probe left the domain of the right-hand side: start cautiously and let the
        // controller (or the non-finite check) take over.
        return h0;
    }
    let size = curvature.max(slope_size);
    let h1 = if size <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        root(0.01 / size)
    };
    (100.0 * h0).min(h1).min(max_step)
}

/// The budgets every method takes: at least one step, and a positive wall-clock limit if any.
fn check_budgets(max_steps: usize, wall_clock_limit_s: Option<f64>) -> Result<(), SolverError> {
    if max_steps == 0 {
        return Err(SolverError::InvalidOption {
            name: "max_steps",
            value: 0.0,
            allowed: ">= 1",
        });
    }
    if let Some(limit) = wall_clock_limit_s {
        check_positive("wall_clock_limit_s", limit, "> 0")?;
    }
    Ok(())
}
