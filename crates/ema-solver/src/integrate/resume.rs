//! Integrators that resume: one interface ([`Resumable`]) over every method, and the loop of
//! [`Integrator::solve`] written once over it.
//!
//! A resumable integrator is started at a time and a state ([`Start`]) and then stepped
//! towards stop times of the caller's choosing, one accepted step at a time; between calls it
//! keeps what makes it fast, the step size the controller asks for, the Jacobian and the
//! factorisation of the iteration matrix. The state can be read, interpolated inside the last
//! step, and set; when an input of the system jumps, [`Resumable::restart`] re-evaluates the
//! derivative there and drops the controller's memory of the old regime, and nothing else. A
//! co-simulation master, a mission of many segments and the solve of a whole problem use it
//! alike. The design follows diffsol's `OdeSolverMethod` (`step`, `interpolate`,
//! `set_stop_time`, `state`/`state_mut`).

use super::{
    Breakpoints, Observer, Problem, SampleCursor, Sampling, Solution, SolverError, Statistics,
    check_problem,
};
use crate::system::OdeSystem;

/// A time-integration method.
pub trait Integrator {
    /// The method started: a [`Resumable`] integrator, which owns what it needs.
    type Stepper: Resumable;

    /// Starts the method at `start` on `system` (one evaluation of the right-hand side; the
    /// automatic method also judges stiffness there).
    ///
    /// # Errors
    /// [`SolverError::DimensionMismatch`] for a state of the wrong length;
    /// [`SolverError::NonFiniteState`] for a non-finite state or derivative;
    /// [`SolverError::InvalidOption`] for a non-finite start time.
    fn start<S: OdeSystem + ?Sized>(
        &self,
        system: &S,
        start: Start<'_>,
    ) -> Result<Self::Stepper, SolverError>;

    /// Integrates `system` over `problem`, showing `observer` the state at the `sampling`
    /// times: the method started at the problem's start and stepped to each breakpoint, where
    /// it restarts, and to the end.
    ///
    /// # Errors
    /// A bad problem, sampling or option ([`SolverError::InvalidOption`],
    /// [`SolverError::DimensionMismatch`]); a failure of the solve, naming when, in which
    /// state and why.
    fn solve<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &self,
        system: &S,
        problem: &Problem<'_>,
        sampling: &Sampling,
        observer: &mut O,
    ) -> Result<Solution, SolverError> {
        let (start, samples) = problem_start(system, problem, sampling)?;
        let stepper = self.start(system, start)?;
        solve_with(stepper, system, problem, samples, observer)
    }
}

/// Where a resumable integrator starts.
#[derive(Debug, Clone, Copy)]
pub struct Start<'a> {
    /// Start time, s (finite).
    pub time: f64,
    /// State there (length = the system's dimension, finite).
    pub state: &'a [f64],
    /// Whether the right-hand side jumps at `time` (a breakpoint there): the derivative is
    /// then evaluated just after it.
    pub jump: bool,
    /// The time the run is expected to reach, s (`f64::INFINITY` when open-ended): the
    /// automatic method judges stiffness over the span, the others ignore it.
    pub end_time: f64,
}

/// The time a step may not pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    /// The stop time, s (> the integrator's time).
    pub time: f64,
    /// Whether the right-hand side jumps there: the stages of the step that lands on it are
    /// evaluated just before it.
    pub jump: bool,
}

impl Stop {
    /// A stop where the right-hand side does not jump (an output time, the end).
    pub fn at(time: f64) -> Self {
        Self { time, jump: false }
    }
}

/// An integrator that has been started and can be stepped on (see the module documentation).
/// Every method of this module gives one from [`Integrator::start`].
pub trait Resumable {
    /// The time reached, s.
    fn time(&self) -> f64;

    /// The state at [`Resumable::time`].
    fn state(&self) -> &[f64];

    /// What the solve has cost since the start.
    fn statistics(&self) -> Statistics;

    /// The step the method will try next, s (the fixed step for a fixed-step method; `None`
    /// before the first step of an adaptive one).
    fn step_size(&self) -> Option<f64>;

    /// Takes one accepted step towards `stop`, landing on it when it is within reach, and
    /// returns the time reached. Every attempt is shown to `observer`
    /// ([`Observer::observe_attempt`]).
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] for a stop not after the current time; else as
    /// [`Integrator::solve`]: budgets, step-size underflow,
    /// non-finite values, each naming the time, the step and the state.
    fn step<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &mut self,
        system: &S,
        stop: Stop,
        observer: &mut O,
    ) -> Result<f64, SolverError>;

    /// Writes the method's dense output at `time` (inside the last accepted step) into `out`.
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] for a time outside the last step, or before any step
    /// (or after [`Resumable::set_state`] or [`Resumable::restart`]).
    fn interpolate(&self, time: f64, out: &mut [f64]) -> Result<(), SolverError>;

    /// The forward sensitivities at [`Resumable::time`], parameter by parameter (`count·n`,
    /// see [`OdeSystem::sensitivity_count`]); `None` for a method that does not carry them
    /// (TR-BDF2 alone does) or a system that states no parameters.
    fn sensitivities(&self) -> Option<&[f64]> {
        None
    }

    /// Writes the sensitivities' dense output at `time` (inside the last accepted step) into
    /// `out` (`count·n` entries).
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] for a method or system without sensitivities, a buffer
    /// of the wrong length, or a time outside the last step.
    fn interpolate_sensitivities(&self, time: f64, out: &mut [f64]) -> Result<(), SolverError> {
        let _ = (time, out);
        Err(no_sensitivities())
    }

    /// Sets the state at the current time to `state` (a state event, a reset by the host):
    /// the derivative is evaluated there afresh and the error history is dropped; the step
    /// size, the Jacobian and the factorisation are kept; sensitivities start again from
    /// zero.
    ///
    /// # Errors
    /// [`SolverError::DimensionMismatch`] for a state of the wrong length;
    /// [`SolverError::NonFiniteState`] for a non-finite state or derivative.
    fn set_state<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        state: &[f64],
    ) -> Result<(), SolverError>;

    /// Tells the integrator that the right-hand side jumped at the current time (an input
    /// changed): the derivative is evaluated just after it and the error history is dropped;
    /// the step size, the Jacobian and the factorisation are kept. An input that did not
    /// change needs no call.
    ///
    /// # Errors
    /// [`SolverError::NonFiniteState`] for a non-finite derivative.
    fn restart<S: OdeSystem + ?Sized>(&mut self, system: &S) -> Result<(), SolverError>;

    /// Steps until `stop` is reached.
    ///
    /// # Errors
    /// As [`Resumable::step`].
    fn advance_to<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &mut self,
        system: &S,
        stop: Stop,
        observer: &mut O,
    ) -> Result<(), SolverError> {
        while self.time() < stop.time {
            self.step(system, stop, observer)?;
        }
        Ok(())
    }
}

/// The check every stepper makes of a stop.
pub(super) fn check_stop(time: f64, stop: Stop) -> Result<(), SolverError> {
    if stop.time > time && !stop.time.is_nan() {
        Ok(())
    } else {
        Err(SolverError::InvalidOption {
            name: "stop time",
            value: stop.time,
            allowed: "after the integrator's time",
        })
    }
}

/// The check every stepper makes of a time to interpolate at: inside `[from, to]`, the last
/// step, which must still be `pending` (not made the current one by a restart or a state set).
pub(super) fn check_inside(
    time: f64,
    (from, to): (f64, f64),
    pending: bool,
) -> Result<(), SolverError> {
    if pending && time >= from && time <= to && from < to {
        Ok(())
    } else {
        Err(SolverError::InvalidOption {
            name: "interpolation time",
            value: time,
            allowed: "inside the last accepted step",
        })
    }
}

/// The check every stepper makes of a state it is given.
pub(super) fn check_state<S: OdeSystem + ?Sized>(
    system: &S,
    time: f64,
    state: &[f64],
) -> Result<(), SolverError> {
    let expected = system.dimension();
    if state.len() != expected {
        return Err(SolverError::DimensionMismatch {
            expected,
            given: state.len(),
        });
    }
    if let Some(index) = super::first_non_finite(state) {
        return Err(SolverError::NonFiniteState {
            time,
            step: 0.0,
            state: system.state_name(index).to_owned(),
        });
    }
    Ok(())
}

/// What asking a method for sensitivities it does not carry (or into a buffer of the wrong
/// length) gives.
pub(super) fn no_sensitivities() -> SolverError {
    SolverError::InvalidOption {
        name: "sensitivities",
        value: f64::NAN,
        allowed: "a TR-BDF2 run of a system that states parameters, into a buffer of \
                  parameters × states",
    }
}

/// Solves `problem` with a started integrator: the one loop of
/// [`Integrator::solve`] for every method. It steps to each
/// breakpoint in turn and restarts there, then to the end, and shows `observer` the
/// `sampling` times from the dense output of each accepted step.
pub(super) fn solve_with<R: Resumable, S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    mut stepper: R,
    system: &S,
    problem: &Problem<'_>,
    mut samples: SampleCursor<'_>,
    observer: &mut O,
) -> Result<Solution, SolverError> {
    let end = problem.end_time;
    let mut breakpoints = Breakpoints::new(problem.breakpoints);
    let mut out = vec![0.0; problem.initial_state.len()];
    samples.emit_start(observer, stepper.time(), stepper.state());
    loop {
        let (stop, jump) = breakpoints.next_stop(stepper.time(), end);
        let reached = stepper.step(system, Stop { time: stop, jump }, observer)?;
        samples.emit_step(observer, reached, stepper.state(), &mut out, |time, o| {
            // Inside the step just taken by construction of the cursor.
            let _ = stepper.interpolate(time, o);
        });
        if reached >= stop {
            if !jump {
                break;
            }
            stepper.restart(system)?;
        }
    }
    Ok(Solution {
        statistics: stepper.statistics(),
        final_time: stepper.time(),
        final_state: stepper.state().to_vec(),
    })
}

/// The start of `problem`, after its checks and those of `sampling`.
pub(super) fn problem_start<'p, S: OdeSystem + ?Sized>(
    system: &S,
    problem: &'p Problem<'_>,
    sampling: &'p Sampling,
) -> Result<(Start<'p>, SampleCursor<'p>), SolverError> {
    check_problem(system, problem)?;
    let samples = SampleCursor::new(sampling, problem.start_time, problem.end_time)?;
    Ok((
        Start {
            time: problem.start_time,
            state: problem.initial_state,
            jump: problem.breakpoints.contains(&problem.start_time),
            end_time: problem.end_time,
        },
        samples,
    ))
}

/// Declares a public stepper type over an internal one and forwards [`Resumable`] to it.
macro_rules! resumable_wrapper {
    ($(#[$meta:meta])* pub struct $name:ident($inner:ty);) => {
        $(#[$meta])*
        pub struct $name($inner);

        impl std::fmt::Debug for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                std::fmt::Debug::fmt(&self.0, f)
            }
        }

        impl $crate::integrate::Resumable for $name {
            fn time(&self) -> f64 {
                self.0.time()
            }
            fn state(&self) -> &[f64] {
                self.0.state()
            }
            fn statistics(&self) -> $crate::integrate::Statistics {
                self.0.statistics()
            }
            fn step_size(&self) -> Option<f64> {
                self.0.step_size()
            }
            fn step<S, O>(
                &mut self,
                system: &S,
                stop: $crate::integrate::Stop,
                observer: &mut O,
            ) -> Result<f64, $crate::integrate::SolverError>
            where
                S: $crate::system::OdeSystem + ?Sized,
                O: $crate::integrate::Observer + ?Sized,
            {
                self.0.step(system, stop, observer)
            }
            fn interpolate(
                &self,
                time: f64,
                out: &mut [f64],
            ) -> Result<(), $crate::integrate::SolverError> {
                self.0.interpolate(time, out)
            }
            fn sensitivities(&self) -> Option<&[f64]> {
                self.0.sensitivities()
            }
            fn interpolate_sensitivities(
                &self,
                time: f64,
                out: &mut [f64],
            ) -> Result<(), $crate::integrate::SolverError> {
                self.0.interpolate_sensitivities(time, out)
            }
            fn set_state<S: $crate::system::OdeSystem + ?Sized>(
                &mut self,
                system: &S,
                state: &[f64],
            ) -> Result<(), $crate::integrate::SolverError> {
                self.0.set_state(system, state)
            }
            fn restart<S: $crate::system::OdeSystem + ?Sized>(
                &mut self,
                system: &S,
            ) -> Result<(), $crate::integrate::SolverError> {
                self.0.restart(system)
            }
        }
    };
}
pub(super) use resumable_wrapper;
