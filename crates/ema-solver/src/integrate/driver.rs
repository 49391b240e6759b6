//! The one stepping loop of every adaptive one-step method, and the parts it is built from.
//!
//! A method is a [`StepMethod`]: it owns its tableau, its work buffers and its Jacobian and
//! factorisation policy, and knows how to attempt one step, to accept it and to interpolate
//! inside it. Everything else is here, once: the problem checks, the sampling of the dense
//! output, the breakpoints (land on each, evaluate the end stages just before it, restart just
//! after it), the step and wall-clock budgets, step-size underflow, the typed errors naming
//! time, step and state, and the error-per-step controller ([`Controller`]).
//!
//! The split follows diffsol's `OdeSolverMethod` (a method object with `step`, `interpolate`
//! and a state, driven from outside) and rapier's one type spread over several files.

use super::resume::{
    Resumable, Start, Stop, check_inside, check_state, check_stop, no_sensitivities,
};
use super::{
    NonFinite, Observer, SolverError, Statistics, StepOutcome, WallClock, check_budgets,
    check_positive, just_after, just_before,
};
use crate::system::OdeSystem;

/// Floor of the remembered error, so that one near-exact step does not inflate the next.
pub(super) const MIN_OLD_ERROR: f64 = 1e-4;
/// A stop may be reached with a step up to this much longer than asked for, to save a sliver.
pub(super) const STRETCH: f64 = 1.01;
/// Absolute floor of the step size, for time spans around t = 0.
const TINY_STEP: f64 = 1e-300;

/// Options of an adaptive method: its tolerances, step limits and budgets (Dormand–Prince's;
/// the implicit methods' options hold the same ones, see `dense/options.rs`).
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveOptions {
    /// Relative tolerance (finite, > 0).
    pub relative_tolerance: f64,
    /// Absolute tolerance, in the units of each state (finite, > 0).
    pub absolute_tolerance: f64,
    /// Largest step, s (> 0; may be infinite). A step that lands on a breakpoint or on the end
    /// time may exceed it by up to 1 %, rather than leave a sliver of a step behind.
    pub max_step: f64,
    /// First step, s (finite, > 0); `None` estimates it from the problem.
    pub initial_step: Option<f64>,
    /// Most steps, accepted plus rejected (≥ 1).
    pub max_steps: usize,
    /// Wall-clock budget, s (> 0); `None` for none.
    pub wall_clock_limit_s: Option<f64>,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-9,
            max_step: f64::INFINITY,
            initial_step: None,
            max_steps: 10_000_000,
            wall_clock_limit_s: None,
        }
    }
}

impl AdaptiveOptions {
    /// Checks every option; the Rosenbrock method checks the options it shares the same way.
    pub(super) fn validate(&self) -> Result<(), SolverError> {
        for (name, value) in [
            ("relative_tolerance", self.relative_tolerance),
            ("absolute_tolerance", self.absolute_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SolverError::InvalidOption {
                    name,
                    value,
                    allowed: "finite and > 0",
                });
            }
        }
        check_positive("max_step", self.max_step, "> 0 (may be infinite)")?;
        if let Some(step) = self.initial_step
            && !(step.is_finite() && step > 0.0)
        {
            return Err(SolverError::InvalidOption {
                name: "initial_step",
                value: step,
                allowed: "finite and > 0",
            });
        }
        check_budgets(self.max_steps, self.wall_clock_limit_s)
    }
}

/// The error norm and step-size controller: a PI controller (Gustafsson) on the weighted RMS
/// error, `h_new = h · safety · err^(−α) · err_old^β`, the factor within
/// `[min_factor, max_factor]`, no growth right after a rejection, and
/// `h · min(safety · err^(−reject_exponent), 1/min_factor)` after a rejection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Controller {
    pub(super) alpha: f64,
    pub(super) beta: f64,
    pub(super) reject_exponent: f64,
    pub(super) safety: f64,
    pub(super) min_factor: f64,
    pub(super) max_factor: f64,
}

impl Controller {
    /// The controller for an error estimate of order `order` (local error `O(h^order)`), with
    /// `β = 0.2/order`-scaled exponents as in DOPRI5 and the I controller after a rejection.
    pub(super) fn for_order(order: f64, beta: f64, max_factor: f64) -> Self {
        Self {
            alpha: 1.0 / order - 0.75 * beta,
            beta,
            reject_exponent: 1.0 / order,
            safety: 0.9,
            min_factor: 0.2,
            max_factor,
        }
    }

    /// The next step after an accepted step `step` with error `error`.
    fn accepted(&self, step: f64, error: f64, old_error: f64) -> f64 {
        let factor = (error.powf(self.alpha) / old_error.powf(self.beta) / self.safety)
            .clamp(1.0 / self.max_factor, 1.0 / self.min_factor);
        step / factor
    }

    /// The step to retry with after a rejected step `step` with error `error`.
    fn rejected(&self, step: f64, error: f64) -> f64 {
        step / (error.powf(self.reject_exponent) / self.safety).min(1.0 / self.min_factor)
    }
}

/// The outcome of an attempted step.
#[derive(Debug, Clone, Copy)]
pub(super) enum Attempt {
    /// The step was computed: its weighted error norm (accepted at most 1) and the component
    /// that dominates it.
    Computed { error: f64, worst: usize },
    /// The step could not be computed (a singular iteration matrix, a Newton iteration that
    /// does not converge); retry with the step times `factor` (< 1), or the same step when
    /// the method changed something (a new Jacobian) and says so with `factor = 1`.
    Failed { factor: f64 },
}

/// The budgets and step limits the loop enforces.
#[derive(Debug, Clone, Copy)]
pub(super) struct Limits {
    pub(super) max_step: f64,
    pub(super) initial_step: Option<f64>,
    pub(super) max_steps: usize,
    pub(super) wall_clock_limit_s: Option<f64>,
}

impl Limits {
    /// The limits set by `options`.
    pub(super) fn of(options: &AdaptiveOptions) -> Self {
        Self {
            max_step: options.max_step,
            initial_step: options.initial_step,
            max_steps: options.max_steps,
            wall_clock_limit_s: options.wall_clock_limit_s,
        }
    }
}

/// One adaptive one-step method, as the loop drives it.
pub(super) trait StepMethod {
    /// Sets the state to `initial` and evaluates the derivative there at `time` (one
    /// evaluation, counted).
    fn start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        initial: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite>;

    /// The state at the start of the current step.
    fn state(&self) -> &[f64];

    /// The state at the end of the step just attempted.
    fn new_state(&self) -> &[f64];

    /// The derivative at the start of the current step.
    fn derivative(&self) -> &[f64];

    /// The first step when none is given, with `room` to the next stop.
    fn initial_step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        room: f64,
        max_step: f64,
        statistics: &mut Statistics,
    ) -> f64;

    /// The step-size controller.
    fn controller(&self) -> Controller;

    /// Whether the loop should step onto the system's switching functions rather than across
    /// them (see [`Switching`]): by default yes. A step across a flank costs an implicit
    /// method failed Newton iterations with a Jacobian from the wrong side; an explicit one
    /// loses one rejected attempt, less than the two short steps that landing on it takes.
    fn locates_switching(&self) -> bool {
        true
    }

    /// The step to take towards a stop `room` away when `wanted` is asked for, and whether it
    /// lands there. By default the step is stretched by up to 1 % to land, else `wanted`.
    fn plan(&self, room: f64, wanted: f64) -> (f64, bool) {
        if room <= STRETCH * wanted {
            (room, true)
        } else {
            (wanted, false)
        }
    }

    /// The step the method wants from `time` when the controller asks for `asked`, after any
    /// bookkeeping due before a step (a new Jacobian); by default `asked`.
    fn prepare<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        asked: f64,
        statistics: &mut Statistics,
    ) -> Result<f64, NonFinite> {
        let _ = (system, time, statistics);
        Ok(asked)
    }

    /// Attempts a step of size `h` from `t`; the stages at the step end are evaluated at
    /// `t_end_eval` (the end, or just before it when it is a breakpoint).
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        statistics: &mut Statistics,
    ) -> Result<Attempt, NonFinite>;

    /// Completes an accepted step whose end stages were evaluated at `t_end_eval`: whatever
    /// the method needs at the new point (the derivative, when it is not a stage).
    fn complete<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t_end_eval: f64,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite>;

    /// Writes the dense output at `t + theta·h` of the step just completed into `out`.
    fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]);

    /// The forward sensitivities at the start of the current step, parameter by parameter
    /// (see [`crate::system::OdeSystem::sensitivity_count`]); `None` (the default) for a
    /// method that does not carry them.
    fn sensitivities(&self) -> Option<&[f64]> {
        None
    }

    /// The sensitivities at the end of the step just attempted.
    fn new_sensitivities(&self) -> Option<&[f64]> {
        None
    }

    /// Writes the sensitivities' dense output at `t + theta·h` of the step just completed
    /// into `out`; `false` (the default) when the method carries none.
    fn interpolate_sensitivities(&self, theta: f64, h: f64, out: &mut [f64]) -> bool {
        let _ = (theta, h, out);
        false
    }

    /// Makes the new state the current one (after [`StepMethod::complete`] and sampling).
    fn advance(&mut self);

    /// Re-evaluates the derivative at `time`, just after a breakpoint where the right-hand
    /// side jumps (one evaluation, counted).
    fn restart<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite>;

    /// Told that the switching functions `crossed` changed sign in the step just accepted,
    /// which ended at `time`, each with the fraction of the step at which it did (linear
    /// between its values at both ends): a method that carries sensitivities adds their jumps
    /// there (see [`OdeSystem::switching_gradient`]). By default nothing.
    fn switched<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        crossed: &[(usize, f64)],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let _ = (system, time, crossed, statistics);
        Ok(())
    }

    /// Told of every accepted step `step` with error `error`; may cap the next step
    /// (returned). By default it does not.
    fn accepted(&mut self, time: f64, step: f64, error: f64, next: f64) -> f64 {
        let _ = (time, step, error);
        next
    }

    /// Told that a switching function changed sign in the step just accepted: the
    /// right-hand side or its Jacobian changed abruptly there. By default nothing; an
    /// implicit method takes a new Jacobian.
    fn regime_changed(&mut self) {}

    /// Told of every rejected step; may cap the retry (returned). By default it does not.
    fn rejected(&mut self, time: f64, step: f64, error: f64, retry: f64) -> f64 {
        let _ = (time, step, error);
        retry
    }
}

/// An adaptive method started and ready to step on: the one loop every adaptive method runs
/// (see [`Resumable`]). A step accepted is made the current one only when the next call
/// begins, so that its dense output can be sampled in between.
pub(super) struct AdaptiveStepper<M> {
    method: M,
    limits: Limits,
    controller: Controller,
    clock: Option<WallClock>,
    statistics: Statistics,
    /// The time reached, and the start of the step that reached it (equal before a step).
    time: f64,
    step_start: f64,
    /// Whether the method's new state is the current one, not yet advanced to.
    pending: bool,
    /// The step the controller asks for next (`None` before the first).
    next_step: Option<f64>,
    old_error: f64,
    last_rejected: bool,
    worst: usize,
    switching: Switching,
}

impl<M> std::fmt::Debug for AdaptiveStepper<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AdaptiveStepper")
            .field("time", &self.time)
            .field("next_step", &self.next_step)
            .field("statistics", &self.statistics)
            .finish_non_exhaustive()
    }
}

impl<M: StepMethod> AdaptiveStepper<M> {
    /// Starts `method` at `start`.
    pub(super) fn start<S: OdeSystem + ?Sized>(
        mut method: M,
        limits: Limits,
        system: &S,
        start: Start<'_>,
    ) -> Result<Self, SolverError> {
        check_state(system, start.time, start.state)?;
        let mut statistics = Statistics::default();
        let first = if start.jump {
            just_after(start.time)
        } else {
            start.time
        };
        method
            .start(system, first, start.state, &mut statistics)
            .map_err(|bad| bad.into_error(system, 0.0))?;
        let switching = if method.locates_switching() {
            Switching::new(system, first, method.state())
        } else {
            Switching::none()
        };
        if method.sensitivities().is_some() && system.switching_count() > 0 {
            // Sensitivities jump where the right-hand side does: without the switching
            // functions' gradients they would be silently wrong past the first crossing.
            let mut gradient = vec![0.0; system.dimension()];
            let given = (0..system.switching_count())
                .all(|k| system.switching_gradient(first, start.state, k, &mut gradient));
            if !given {
                return Err(SolverError::InvalidOption {
                    name: "sensitivities",
                    value: system.switching_count() as f64,
                    allowed: "a system with switching functions that gives their gradients \
                              (OdeSystem::switching_gradient): its sensitivities jump where \
                              its right-hand side does",
                });
            }
        }
        Ok(Self {
            controller: method.controller(),
            method,
            clock: WallClock::new(limits.wall_clock_limit_s),
            next_step: limits.initial_step.map(|step| step.min(limits.max_step)),
            limits,
            statistics,
            time: start.time,
            step_start: start.time,
            pending: false,
            old_error: MIN_OLD_ERROR,
            last_rejected: false,
            worst: 0,
            switching,
        })
    }

    /// Makes the step last accepted the current one.
    fn settle(&mut self) {
        if self.pending {
            self.method.advance();
            self.switching.advance();
            self.pending = false;
        }
        self.step_start = self.time;
    }
}

impl<M: StepMethod> Resumable for AdaptiveStepper<M> {
    fn time(&self) -> f64 {
        self.time
    }

    fn state(&self) -> &[f64] {
        if self.pending {
            self.method.new_state()
        } else {
            self.method.state()
        }
    }

    fn statistics(&self) -> Statistics {
        self.statistics
    }

    fn step_size(&self) -> Option<f64> {
        self.next_step
    }

    fn step<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &mut self,
        system: &S,
        stop: Stop,
        observer: &mut O,
    ) -> Result<f64, SolverError> {
        check_stop(self.time, stop)?;
        self.settle();
        let t = self.time;
        let limits = self.limits;
        let method = &mut self.method;
        let statistics = &mut self.statistics;
        let mut h = match self.next_step {
            Some(step) => step,
            None => method.initial_step(system, t, stop.time - t, limits.max_step, statistics),
        };
        loop {
            let steps = statistics.accepted_steps + statistics.rejected_steps;
            if steps >= limits.max_steps {
                return Err(SolverError::StepBudgetExceeded {
                    time: t,
                    step: h,
                    max_steps: limits.max_steps,
                });
            }
            WallClock::check(self.clock.as_ref(), steps, t, h)?;
            if h.is_nan() || h < (16.0 * f64::EPSILON * t.abs()).max(TINY_STEP) {
                return Err(SolverError::StepSizeUnderflow {
                    time: t,
                    step: h,
                    state: system.state_name(self.worst).to_owned(),
                });
            }

            let wanted = method
                .prepare(system, t, h, statistics)
                .map_err(|bad| bad.into_error(system, h))?;
            let (mut step, mut landing) = method.plan(stop.time - t, wanted);
            let predicted =
                self.switching
                    .predict(system, t, step, method.state(), method.derivative());
            let on_event = match predicted {
                Some(cut) => {
                    step = cut;
                    landing = false;
                    true
                }
                None => false,
            };
            let t_new = if landing { stop.time } else { t + step };
            let t_end_eval = if landing && stop.jump {
                just_before(stop.time)
            } else {
                t_new
            };

            let attempt = method
                .attempt(system, t, step, t_end_eval, statistics)
                .map_err(|bad| bad.into_error(system, step))?;
            let (error, dominant) = match attempt {
                Attempt::Computed { error, worst } => (error, worst),
                Attempt::Failed { factor } => {
                    observer.observe_attempt(t, step, StepOutcome::NotSolved);
                    statistics.rejected_steps += 1;
                    h = factor * step;
                    self.last_rejected = true;
                    continue;
                }
            };
            self.worst = dominant;

            // A NaN error norm is rejected too.
            if error > 1.0 || error.is_nan() {
                observer.observe_attempt(t, step, StepOutcome::Rejected { error, dominant });
                statistics.rejected_steps += 1;
                h = method.rejected(t, step, error, self.controller.rejected(step, error));
                self.last_rejected = true;
                continue;
            }
            method
                .complete(system, t_end_eval, statistics)
                .map_err(|bad| bad.into_error(system, step))?;
            observer.observe_attempt(t, step, StepOutcome::Accepted { error, dominant });
            statistics.accepted_steps += 1;
            let mut h_next = self.controller.accepted(step, error, self.old_error);
            self.old_error = error.max(MIN_OLD_ERROR);
            if self.last_rejected {
                h_next = h_next.min(step);
            }
            if (landing || on_event) && step < wanted {
                // The step was cut short to land on a stop, which says nothing against the
                // step the controller had asked for: keep it.
                h_next = h_next.max(h);
            }
            if self.switching.crossed(system, t_new, method.new_state()) {
                // A new regime: a new Jacobian, and no memory of the old one's errors.
                method.regime_changed();
                method
                    .switched(system, t_new, &self.switching.crossings, statistics)
                    .map_err(|bad| bad.into_error(system, step))?;
                self.old_error = MIN_OLD_ERROR;
            }
            self.next_step = Some(method.accepted(t, step, error, h_next).min(limits.max_step));
            self.last_rejected = false;
            self.pending = true;
            self.time = t_new;
            return Ok(t_new);
        }
    }

    fn interpolate(&self, time: f64, out: &mut [f64]) -> Result<(), SolverError> {
        check_inside(time, (self.step_start, self.time), self.pending)?;
        let step = self.time - self.step_start;
        if time == self.time {
            out.copy_from_slice(self.method.new_state());
        } else {
            self.method
                .interpolate((time - self.step_start) / step, step, out);
        }
        Ok(())
    }

    fn sensitivities(&self) -> Option<&[f64]> {
        if self.pending {
            self.method.new_sensitivities()
        } else {
            self.method.sensitivities()
        }
    }

    fn interpolate_sensitivities(&self, time: f64, out: &mut [f64]) -> Result<(), SolverError> {
        check_inside(time, (self.step_start, self.time), self.pending)?;
        let step = self.time - self.step_start;
        let carried = match self.method.new_sensitivities() {
            Some(new) if time == self.time && new.len() == out.len() => {
                out.copy_from_slice(new);
                true
            }
            Some(new) if new.len() == out.len() => {
                self.method
                    .interpolate_sensitivities((time - self.step_start) / step, step, out)
            }
            _ => false,
        };
        if carried {
            Ok(())
        } else {
            Err(no_sensitivities())
        }
    }

    fn set_state<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        state: &[f64],
    ) -> Result<(), SolverError> {
        check_state(system, self.time, state)?;
        self.settle();
        self.method
            .start(system, self.time, state, &mut self.statistics)
            .map_err(|bad| bad.into_error(system, 0.0))?;
        self.old_error = MIN_OLD_ERROR;
        self.switching.reset(system, self.time, self.method.state());
        Ok(())
    }

    fn restart<S: OdeSystem + ?Sized>(&mut self, system: &S) -> Result<(), SolverError> {
        self.settle();
        // The derivative carried over from the step (evaluated before the jump) is replaced,
        // and the controller's memory of the old regime is dropped.
        let after = just_after(self.time);
        self.method
            .restart(system, after, &mut self.statistics)
            .map_err(|bad| bad.into_error(system, self.next_step.unwrap_or(0.0)))?;
        self.old_error = MIN_OLD_ERROR;
        self.switching.reset(system, after, self.method.state());
        Ok(())
    }
}

/// A step that the tangents of the switching functions predict to cross one ends this much
/// (relative to the distance) before the predicted crossing, and the short step that then
/// crosses it this much past it.
const EVENT_MARGIN: f64 = 1e-2;
/// A crossing predicted within this fraction of the step is crossed in a short step of its
/// own.
const CROSSING_STEP: f64 = 1e-2;

/// The system's switching functions ([`OdeSystem::switching`]) at the start of the current
/// step and at the end of the step just accepted, and the scratch to predict a crossing.
///
/// A step that straddles a flank of a non-smooth right-hand side fails: its error estimate
/// is large, or its Newton iteration does not converge on either side. Each step is
/// therefore cut, before it is attempted, where the tangent of a switching function (from
/// the derivative at the step's start) predicts a change of sign, plus a sliver: the step
/// then ends just past the crossing, the next one starts in the new regime. The tangent is
/// exact for a function linear in the state that moves with a constant rate, and a step
/// that still falls short only leaves a shorter one, predicted from closer.
struct Switching {
    start: Vec<f64>,
    end: Vec<f64>,
    state: Vec<f64>,
    /// The functions that changed sign over the step just accepted, each with the fraction of
    /// the step at which it did, in the order of those fractions.
    crossings: Vec<(usize, f64)>,
}

impl Switching {
    /// No switching functions: nothing is predicted or told.
    fn none() -> Self {
        Self {
            start: Vec::new(),
            end: Vec::new(),
            state: Vec::new(),
            crossings: Vec::new(),
        }
    }

    fn new<S: OdeSystem + ?Sized>(system: &S, time: f64, state: &[f64]) -> Self {
        let count = system.switching_count();
        let mut switching = Self {
            start: vec![0.0; count],
            end: vec![0.0; count],
            state: if count == 0 {
                Vec::new()
            } else {
                vec![0.0; state.len()]
            },
            crossings: Vec::with_capacity(count),
        };
        switching.reset(system, time, state);
        switching
    }

    /// The functions at `(time, state)`, where the next step starts.
    fn reset<S: OdeSystem + ?Sized>(&mut self, system: &S, time: f64, state: &[f64]) {
        if !self.start.is_empty() {
            system.switching(time, state, &mut self.start);
        }
    }

    /// The step to take instead of `step` from `(t, state)` with derivative `derivative`,
    /// when a switching function's tangent changes sign inside it.
    fn predict<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        step: f64,
        state: &[f64],
        derivative: &[f64],
    ) -> Option<f64> {
        if self.start.is_empty() {
            return None;
        }
        for ((probe, &x), &f) in self.state.iter_mut().zip(state).zip(derivative) {
            *probe = x + step * f;
        }
        system.switching(t + step, &self.state, &mut self.end);
        let mut earliest = f64::INFINITY;
        for (&g_start, &g_end) in self.start.iter().zip(&self.end) {
            if (g_start > 0.0) != (g_end > 0.0) && g_start != g_end {
                earliest = earliest.min(g_start / (g_start - g_end));
            }
        }
        let margin = EVENT_MARGIN;
        if earliest < CROSSING_STEP {
            // The crossing is at hand: a short step across it, ending just past it.
            Some(earliest * (1.0 + margin) * step)
        } else if earliest < 1.0 {
            // The step would straddle it: end just before it, on the old side.
            Some(earliest * (1.0 - margin) * step)
        } else {
            None
        }
    }

    /// The functions at the end `(time, state)` of the step just accepted, and whether one
    /// of them changed sign over it.
    fn crossed<S: OdeSystem + ?Sized>(&mut self, system: &S, time: f64, state: &[f64]) -> bool {
        if self.start.is_empty() {
            return false;
        }
        system.switching(time, state, &mut self.end);
        self.crossings.clear();
        for (k, (&a, &b)) in self.start.iter().zip(&self.end).enumerate() {
            if (a > 0.0) != (b > 0.0) {
                let fraction = if a == b {
                    1.0
                } else {
                    (a / (a - b)).clamp(0.0, 1.0)
                };
                self.crossings.push((k, fraction));
            }
        }
        self.crossings.sort_by(|x, y| x.1.total_cmp(&y.1));
        !self.crossings.is_empty()
    }

    /// The step just accepted became the current one.
    fn advance(&mut self) {
        std::mem::swap(&mut self.start, &mut self.end);
    }
}

/// The weighted RMS norm of `estimate` with the scale `atol + rtol·max(|x|, |x_new|)`, and
/// the component that dominates it.
pub(super) fn error_norm(
    estimate: impl Iterator<Item = f64>,
    x: &[f64],
    x_new: &[f64],
    relative: f64,
    absolute: f64,
) -> (f64, usize) {
    let mut sum = 0.0;
    let mut worst = 0;
    let mut worst_ratio = -1.0;
    for (i, ((e, &old), &new)) in estimate.zip(x).zip(x_new).enumerate() {
        let scale = absolute + relative * old.abs().max(new.abs());
        let ratio = (e / scale).abs();
        if ratio > worst_ratio {
            worst_ratio = ratio;
            worst = i;
        }
        sum += ratio * ratio;
    }
    ((sum / x.len().max(1) as f64).sqrt(), worst)
}

/// The cubic Hermite interpolant at `t + theta·h` through the states `x0`, `x1` and the
/// derivatives `f0`, `f1` at both ends of a step of size `h`, written into `out` (locally of
/// order 3: the dense output of the methods whose own order does not exceed it).
pub(super) fn hermite(
    (x0, x1): (&[f64], &[f64]),
    (f0, f1): (&[f64], &[f64]),
    theta: f64,
    h: f64,
    out: &mut [f64],
) {
    let one_minus = 1.0 - theta;
    let ends = x0.iter().zip(x1).zip(f0.iter().zip(f1));
    for (o, ((&start, &end), (&slope_start, &slope_end))) in out.iter_mut().zip(ends) {
        let difference = end - start;
        let b = h * slope_start - difference;
        let c = difference - h * slope_end - b;
        *o = start + theta * (difference + one_minus * (b + theta * c));
    }
}
