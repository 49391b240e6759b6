//! The classical Runge–Kutta method of order 4 (Kutta, 1901) with a fixed step.
//!
//! * Tableau: nodes 0, 1/2, 1/2, 1; each stage uses only the previous one (`a21 = a32 = 1/2`,
//!   `a43 = 1`); weights 1/6, 1/3, 1/3, 1/6. Global error O(h⁴); there is no error estimate and
//!   no step-size control: the step is the user's, shortened only to land on a breakpoint or on
//!   the end time. After a breakpoint the step grid restarts from the breakpoint.
//! * Output between step ends: the cubic Hermite interpolant through the states and derivatives
//!   at both ends of the step, accurate to O(h⁴) like the method. The derivative at the step end
//!   is also the next step's first stage, so a step costs four evaluations of the right-hand
//!   side in all: a solve of N steps costs 4·N + 1, plus one per breakpoint landed on.
//! * Breakpoints: the stage at the end of a step that lands on a breakpoint is evaluated just
//!   before it, and the first stage of the next step just after it, so that no step mixes the
//!   right-hand side from both sides of the jump.

use super::{
    Breakpoints, Integrator, NonFinite, Observer, Problem, SampleCursor, Sampling, Solution,
    SolverError, Statistics, WallClock, check_budgets, check_problem, ensure_finite, just_after,
    just_before, start_evaluation_time,
};
use crate::system::OdeSystem;

/// A grid point this close (as a fraction of the step) before a stop is taken to be the stop,
/// so that round-off in `start + k·h` does not leave a sliver of a step.
const LANDING_SLACK: f64 = 1e-9;

/// Options of the fixed-step method.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedStepOptions {
    /// Step, s (finite, > 0).
    pub step: f64,
    /// Most steps (≥ 1).
    pub max_steps: usize,
    /// Wall-clock budget, s (> 0); `None` for none.
    pub wall_clock_limit_s: Option<f64>,
}

impl Default for FixedStepOptions {
    fn default() -> Self {
        Self {
            step: 1e-4,
            max_steps: 100_000_000,
            wall_clock_limit_s: None,
        }
    }
}

impl FixedStepOptions {
    fn validate(&self) -> Result<(), SolverError> {
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(SolverError::InvalidOption {
                name: "step",
                value: self.step,
                allowed: "finite and > 0",
            });
        }
        check_budgets(self.max_steps, self.wall_clock_limit_s)
    }
}

/// The classical fixed-step Runge–Kutta 4 method with Hermite output between steps.
#[derive(Debug, Clone)]
pub struct Rk4 {
    options: FixedStepOptions,
}

impl Rk4 {
    /// Checks `options` and builds the method.
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] naming the first option out of range.
    pub fn new(options: FixedStepOptions) -> Result<Self, SolverError> {
        options.validate()?;
        Ok(Self { options })
    }

    /// The options the method was built with.
    pub fn options(&self) -> &FixedStepOptions {
        &self.options
    }
}

/// Stages 2–4 of a step and the argument of the stage being evaluated.
#[derive(Debug, Clone)]
struct Scratch {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stage: Vec<f64>,
}

impl Scratch {
    fn new(dimension: usize) -> Self {
        Self {
            k2: vec![0.0; dimension],
            k3: vec![0.0; dimension],
            k4: vec![0.0; dimension],
            stage: vec![0.0; dimension],
        }
    }

    fn resize(&mut self, dimension: usize) {
        for buffer in [&mut self.k2, &mut self.k3, &mut self.k4, &mut self.stage] {
            buffer.resize(dimension, 0.0);
        }
    }

    /// Advances `state` from `t` by `h`, given `k1 = f(t, state)`; the last stage is evaluated
    /// at `t_end_eval` (the step end, or just before it when it is a breakpoint). Three
    /// evaluations of the right-hand side.
    fn advance<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        state: &mut [f64],
        k1: &[f64],
    ) {
        let Self { k2, k3, k4, stage } = self;
        let half = 0.5 * h;
        for ((s, &x), &k) in stage.iter_mut().zip(state.iter()).zip(k1) {
            *s = x + half * k;
        }
        system.rhs(t + half, stage, k2);
        for ((s, &x), &k) in stage.iter_mut().zip(state.iter()).zip(k2.iter()) {
            *s = x + half * k;
        }
        system.rhs(t + half, stage, k3);
        for ((s, &x), &k) in stage.iter_mut().zip(state.iter()).zip(k3.iter()) {
            *s = x + h * k;
        }
        system.rhs(t_end_eval, stage, k4);
        let sixth = h / 6.0;
        for (i, x) in state.iter_mut().enumerate() {
            *x += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
    }

    /// The first non-finite stage derivative of the step just taken, or else of its new state.
    fn check(&self, t: f64, h: f64, t_end_eval: f64, state: &[f64]) -> Result<(), NonFinite> {
        let middle = t + 0.5 * h;
        ensure_finite(&self.k2, middle)?;
        ensure_finite(&self.k3, middle)?;
        ensure_finite(&self.k4, t_end_eval)?;
        ensure_finite(state, t + h)
    }
}

/// A reusable single-step RK4 engine: its scratch is allocated once, by [`Rk4Stepper::new`], and
/// [`Rk4Stepper::step`] then never allocates. For callers that drive their own time loop, such
/// as a discrete-time controller that samples a plant.
#[derive(Debug, Clone)]
pub struct Rk4Stepper {
    k1: Vec<f64>,
    scratch: Scratch,
}

impl Rk4Stepper {
    /// An engine for systems of `dimension` states.
    pub fn new(dimension: usize) -> Self {
        Self {
            k1: vec![0.0; dimension],
            scratch: Scratch::new(dimension),
        }
    }

    /// The number of states the scratch is sized for.
    pub fn dimension(&self) -> usize {
        self.k1.len()
    }

    /// Advances `state` in place by one RK4 step of size `step` from `time` (four evaluations
    /// of the right-hand side). Does not check for non-finite values: they propagate into
    /// `state`. A `state` of another length than [`Rk4Stepper::dimension`] resizes the scratch
    /// (the only case that allocates).
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        step: f64,
        state: &mut [f64],
    ) {
        if state.len() != self.k1.len() {
            self.k1.resize(state.len(), 0.0);
            self.scratch.resize(state.len());
        }
        system.rhs(time, state, &mut self.k1);
        self.scratch
            .advance(system, time, step, time + step, state, &self.k1);
    }
}

/// Cubic Hermite interpolation at `t0 + theta·h` between `(x0, f0)` and `(x1, f1)`.
fn hermite(x0: &[f64], f0: &[f64], x1: &[f64], f1: &[f64], h: f64, theta: f64, out: &mut [f64]) {
    let one_minus = 1.0 - theta;
    let w_x0 = (1.0 + 2.0 * theta) * one_minus * one_minus;
    let w_f0 = h * theta * one_minus * one_minus;
    let w_x1 = theta * theta * (3.0 - 2.0 * theta);
    let w_f1 = -h * theta * theta * one_minus;
    for (i, o) in out.iter_mut().enumerate() {
        *o = w_x0 * x0[i] + w_f0 * f0[i] + w_x1 * x1[i] + w_f1 * f1[i];
    }
}

impl Integrator for Rk4 {
    fn solve<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &self,
        system: &S,
        problem: &Problem<'_>,
        sampling: &Sampling,
        observer: &mut O,
    ) -> Result<Solution, SolverError> {
        check_problem(system, problem)?;
        let options = &self.options;
        let h = options.step;
        let end = problem.end_time;
        let mut samples = SampleCursor::new(sampling, problem.start_time, end)?;
        let clock = WallClock::new(options.wall_clock_limit_s);
        let mut statistics = Statistics::default();
        let mut breakpoints = Breakpoints::new(problem.breakpoints);

        let n = problem.initial_state.len();
        let mut x = problem.initial_state.to_vec();
        let mut x_old = vec![0.0; n];
        let mut f_old = vec![0.0; n];
        let mut f_new = vec![0.0; n];
        let mut out = vec![0.0; n];
        let mut scratch = Scratch::new(n);

        let mut t = problem.start_time;
        let first = start_evaluation_time(problem);
        system.rhs(first, &x, &mut f_old);
        statistics.rhs_evaluations += 1;
        ensure_finite(&f_old, first).map_err(|bad| bad.into_error(system, 0.0))?;
        samples.emit_start(observer, t, &x);

        // The grid is `segment_start + k·h`, multiplied rather than accumulated; a breakpoint
        // starts a new segment.
        let mut segment_start = t;
        let mut segment_steps: u64 = 0;
        loop {
            let (stop, at_breakpoint) = breakpoints.next_stop(t, end);
            let steps = statistics.accepted_steps;
            if steps >= options.max_steps {
                return Err(SolverError::StepBudgetExceeded {
                    time: t,
                    step: h,
                    max_steps: options.max_steps,
                });
            }
            WallClock::check(clock.as_ref(), steps, t, h)?;

            let grid = segment_start + (segment_steps + 1) as f64 * h;
            let landing = grid >= stop - LANDING_SLACK * h;
            let t_new = if landing { stop } else { grid };
            let step = t_new - t;
            let t_end_eval = if landing && at_breakpoint {
                just_before(stop)
            } else {
                t_new
            };

            x_old.copy_from_slice(&x);
            scratch.advance(system, t, step, t_end_eval, &mut x, &f_old);
            statistics.rhs_evaluations += 3;
            scratch
                .check(t, step, t_end_eval, &x)
                .map_err(|bad| bad.into_error(system, step))?;
            system.rhs(t_end_eval, &x, &mut f_new);
            statistics.rhs_evaluations += 1;
            ensure_finite(&f_new, t_end_eval).map_err(|bad| bad.into_error(system, step))?;
            statistics.accepted_steps += 1;

            samples.emit_step(observer, t_new, &x, &mut out, |time, o| {
                hermite(&x_old, &f_old, &x, &f_new, step, (time - t) / step, o);
            });
            t = t_new;
            segment_steps += 1;

            if landing {
                if !at_breakpoint {
                    break;
                }
                // The derivative just computed is the one before the jump: the next step
                // starts from the one after it.
                segment_start = t;
                segment_steps = 0;
                let after = just_after(t);
                system.rhs(after, &x, &mut f_old);
                statistics.rhs_evaluations += 1;
                ensure_finite(&f_old, after).map_err(|bad| bad.into_error(system, h))?;
            } else {
                std::mem::swap(&mut f_old, &mut f_new);
            }
        }

        Ok(Solution {
            statistics,
            final_time: t,
            final_state: x,
        })
    }
}
