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

use super::fixed::{FixedLimits, FixedStepMethod, FixedStepper};
use super::{Integrator, NonFinite, SolverError, Start, Statistics, check_budgets, ensure_finite};
use crate::system::OdeSystem;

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
    fn advance_state<S: OdeSystem + ?Sized>(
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
            .advance_state(system, time, step, time + step, state, &self.k1);
    }
}

impl FixedStepMethod for Scratch {
    #[allow(clippy::too_many_arguments)]
    fn advance<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        x: &mut [f64],
        f0: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        self.advance_state(system, t, h, t_end_eval, x, f0);
        statistics.rhs_evaluations += 3;
        self.check(t, h, t_end_eval, x)
    }
}

super::resume::resumable_wrapper! {
    /// [`Rk4`] started (see [`Resumable`](super::Resumable)).
    pub struct Rk4Resumable(FixedStepper<Scratch>);
}

impl Integrator for Rk4 {
    type Stepper = Rk4Resumable;

    fn start<S: OdeSystem + ?Sized>(
        &self,
        system: &S,
        start: Start<'_>,
    ) -> Result<Rk4Resumable, SolverError> {
        let options = &self.options;
        let limits = FixedLimits {
            step: options.step,
            max_steps: options.max_steps,
            wall_clock_limit_s: options.wall_clock_limit_s,
        };
        FixedStepper::start(Scratch::new(start.state.len()), limits, system, start)
            .map(Rk4Resumable)
    }
}
