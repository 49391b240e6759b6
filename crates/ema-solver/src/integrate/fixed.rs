//! The one stepping loop of the fixed-step methods, and the fixed-step, linearly implicit,
//! L-stable ROS2 method for a step the explicit methods cannot take.
//!
//! The loop: the step is the user's, shortened only to land on a breakpoint or on the end
//! time, after which the grid restarts from the breakpoint; the output between step ends is
//! the cubic Hermite interpolant through the states and derivatives at both ends; the
//! derivative at a step end is also the next step's first stage.
//!
//! ROS2 (J. G. Verwer, E. J. Spee, J. G. Blom and W. Hundsdorfer, "A second-order Rosenbrock
//! method applied to photochemical dispersion problems", SIAM J. Sci. Comput. 20 (1999)
//! 1456–1480), with `γ = 1 + 1/√2` and `W = I − γ·h·J`:
//! `W·k₁ = f(tₙ, xₙ)`, `W·k₂ = f(tₙ + h, xₙ + h·k₁) − 2k₁`, `xₙ₊₁ = xₙ + h·(3k₁ + k₂)/2`.
//! It has order 2 whatever matrix stands in for `J` (a W-method), and is L-stable with the
//! exact one, so a Jacobian taken once (frozen) keeps order 2 and, as long as it describes the
//! stiff modes, damps them at any step. A step costs two evaluations of the right-hand side
//! and two matrix–vector products with `W⁻¹`; the Jacobian and `W` are made at the start and
//! every [`LinearlyImplicitOptions::jacobian_interval`] steps (every step by default).

use super::dense::{IterationMatrix, JacobianWork, LinearSolver};
use super::driver::hermite;
use super::resume::{Resumable, Start, Stop, check_inside, check_state, check_stop};
use super::{
    NonFinite, Observer, SolverError, Statistics, WallClock, check_budgets, ensure_finite,
    just_after, just_before,
};
use crate::system::OdeSystem;

/// A grid point this close (as a fraction of the step) before a stop is taken to be the stop,
/// so that round-off in `start + k·h` does not leave a sliver of a step.
const LANDING_SLACK: f64 = 1e-9;

/// One fixed-step method, as the loop drives it.
pub(super) trait FixedStepMethod {
    /// Called before every step from `x` with derivative `f0`, evaluated at `t` (just after
    /// the step start when that is a breakpoint): whatever the method must refresh (a
    /// Jacobian, a factorisation).
    fn prepare<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &[f64],
        f0: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), SolverError> {
        let _ = (system, t, x, f0, statistics);
        Ok(())
    }

    /// Advances `x` in place by a step `h` from `t`, given `f0 = f(t, x)`; the stages at the
    /// step end are evaluated at `t_end_eval`. Counts its evaluations; checks its stages.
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
    ) -> Result<(), NonFinite>;
}

/// The budgets of a fixed-step solve.
#[derive(Debug, Clone, Copy)]
pub(super) struct FixedLimits {
    pub(super) step: f64,
    pub(super) max_steps: usize,
    pub(super) wall_clock_limit_s: Option<f64>,
}

/// A fixed-step method started and ready to step on: the one loop of every fixed-step method
/// (see [`Resumable`]). The grid is `segment_start + k·h`, multiplied rather than
/// accumulated; a stop landed on starts a new segment.
pub(super) struct FixedStepper<M> {
    method: M,
    limits: FixedLimits,
    clock: Option<WallClock>,
    statistics: Statistics,
    time: f64,
    step_start: f64,
    x: Vec<f64>,
    x_old: Vec<f64>,
    /// The derivative at the step's start, where it was evaluated, and at its end.
    f_old: Vec<f64>,
    t_f_old: f64,
    f_new: Vec<f64>,
    t_f_new: f64,
    /// Whether a step was taken whose end derivative is not yet the current one.
    pending: bool,
    segment_start: f64,
    segment_steps: u64,
}

impl<M> std::fmt::Debug for FixedStepper<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FixedStepper")
            .field("time", &self.time)
            .field("step", &self.limits.step)
            .field("statistics", &self.statistics)
            .finish_non_exhaustive()
    }
}

impl<M: FixedStepMethod> FixedStepper<M> {
    /// Starts `method` at `start` (one evaluation).
    pub(super) fn start<S: OdeSystem + ?Sized>(
        method: M,
        limits: FixedLimits,
        system: &S,
        start: Start<'_>,
    ) -> Result<Self, SolverError> {
        check_state(system, start.time, start.state)?;
        let n = start.state.len();
        let first = if start.jump {
            just_after(start.time)
        } else {
            start.time
        };
        let mut stepper = Self {
            method,
            limits,
            clock: WallClock::new(limits.wall_clock_limit_s),
            statistics: Statistics::default(),
            time: start.time,
            step_start: start.time,
            x: start.state.to_vec(),
            x_old: vec![0.0; n],
            f_old: vec![0.0; n],
            t_f_old: first,
            f_new: vec![0.0; n],
            t_f_new: first,
            pending: false,
            segment_start: start.time,
            segment_steps: 0,
        };
        stepper.evaluate_start(system, first)?;
        Ok(stepper)
    }

    /// The derivative at the current state, evaluated at `time`, as the next step's start.
    fn evaluate_start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
    ) -> Result<(), SolverError> {
        system.rhs(time, &self.x, &mut self.f_old);
        self.statistics.rhs_evaluations += 1;
        self.t_f_old = time;
        self.pending = false;
        self.step_start = self.time;
        ensure_finite(&self.f_old, time).map_err(|bad| bad.into_error(system, self.limits.step))
    }

    /// Makes the end derivative of the step last taken the current one.
    fn settle(&mut self) {
        if self.pending {
            std::mem::swap(&mut self.f_old, &mut self.f_new);
            self.t_f_old = self.t_f_new;
            self.pending = false;
        }
        self.step_start = self.time;
    }
}

impl<M: FixedStepMethod> Resumable for FixedStepper<M> {
    fn time(&self) -> f64 {
        self.time
    }

    fn state(&self) -> &[f64] {
        &self.x
    }

    fn statistics(&self) -> Statistics {
        self.statistics
    }

    fn step_size(&self) -> Option<f64> {
        Some(self.limits.step)
    }

    fn step<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &mut self,
        system: &S,
        stop: Stop,
        _observer: &mut O,
    ) -> Result<f64, SolverError> {
        check_stop(self.time, stop)?;
        self.settle();
        let (t, h) = (self.time, self.limits.step);
        let steps = self.statistics.accepted_steps;
        if steps >= self.limits.max_steps {
            return Err(SolverError::StepBudgetExceeded {
                time: t,
                step: h,
                max_steps: self.limits.max_steps,
            });
        }
        WallClock::check(self.clock.as_ref(), steps, t, h)?;

        let grid = self.segment_start + (self.segment_steps + 1) as f64 * h;
        let landing = grid >= stop.time - LANDING_SLACK * h;
        let t_new = if landing { stop.time } else { grid };
        let step = t_new - t;
        let t_end_eval = if landing && stop.jump {
            just_before(stop.time)
        } else {
            t_new
        };

        let statistics = &mut self.statistics;
        self.method
            .prepare(system, self.t_f_old, &self.x, &self.f_old, statistics)?;
        self.x_old.copy_from_slice(&self.x);
        self.method
            .advance(
                system,
                t,
                step,
                t_end_eval,
                &mut self.x,
                &self.f_old,
                statistics,
            )
            .map_err(|bad| bad.into_error(system, step))?;
        system.rhs(t_end_eval, &self.x, &mut self.f_new);
        statistics.rhs_evaluations += 1;
        ensure_finite(&self.f_new, t_end_eval).map_err(|bad| bad.into_error(system, step))?;
        statistics.accepted_steps += 1;
        self.t_f_new = t_end_eval;
        self.pending = true;
        self.time = t_new;
        if landing {
            self.segment_start = t_new;
            self.segment_steps = 0;
        } else {
            self.segment_steps += 1;
        }
        Ok(t_new)
    }

    fn interpolate(&self, time: f64, out: &mut [f64]) -> Result<(), SolverError> {
        check_inside(time, (self.step_start, self.time), self.pending)?;
        let step = self.time - self.step_start;
        let theta = (time - self.step_start) / step;
        hermite(
            (&self.x_old, &self.x),
            (&self.f_old, &self.f_new),
            theta,
            step,
            out,
        );
        Ok(())
    }

    fn set_state<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        state: &[f64],
    ) -> Result<(), SolverError> {
        check_state(system, self.time, state)?;
        self.x.copy_from_slice(state);
        self.evaluate_start(system, self.time)
    }

    fn restart<S: OdeSystem + ?Sized>(&mut self, system: &S) -> Result<(), SolverError> {
        // The derivative just computed is the one before the jump: the next step starts from
        // the one after it, on a new segment of the grid.
        self.segment_start = self.time;
        self.segment_steps = 0;
        self.evaluate_start(system, just_after(self.time))
    }
}

// ---------------------------------------------------------------------------------------------
// ROS2, fixed step
// ---------------------------------------------------------------------------------------------

/// `γ = 1 + 1/√2`: the L-stable choice of ROS2.
const ROS2_GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// Options of [`LinearlyImplicit`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinearlyImplicitOptions {
    /// Step, s (finite, > 0).
    pub step: f64,
    /// Most steps (≥ 1).
    pub max_steps: usize,
    /// Wall-clock budget, s (> 0); `None` for none.
    pub wall_clock_limit_s: Option<f64>,
    /// Steps after which the Jacobian is taken again (≥ 1); `None` keeps the one taken at the
    /// start for the whole run (frozen), which is stable only while the Jacobian describes the
    /// stiff modes (on the EMA, whose contact and friction change it, a Jacobian kept for five
    /// 1 ms steps or more diverges).
    pub jacobian_interval: Option<usize>,
}

impl Default for LinearlyImplicitOptions {
    fn default() -> Self {
        Self {
            step: 1e-3,
            max_steps: 100_000_000,
            wall_clock_limit_s: None,
            jacobian_interval: Some(1),
        }
    }
}

impl LinearlyImplicitOptions {
    fn validate(&self) -> Result<(), SolverError> {
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(SolverError::InvalidOption {
                name: "step",
                value: self.step,
                allowed: "finite and > 0",
            });
        }
        if self.jacobian_interval == Some(0) {
            return Err(SolverError::InvalidOption {
                name: "jacobian_interval",
                value: 0.0,
                allowed: ">= 1, or none for a frozen Jacobian",
            });
        }
        check_budgets(self.max_steps, self.wall_clock_limit_s)
    }
}

/// The fixed-step, linearly implicit, L-stable ROS2 method with a frozen (or periodically
/// refreshed) Jacobian and Hermite output between steps (see the module documentation).
#[derive(Debug, Clone)]
pub struct LinearlyImplicit {
    options: LinearlyImplicitOptions,
}

impl LinearlyImplicit {
    /// Checks `options` and builds the method.
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] naming the first option out of range.
    pub fn new(options: LinearlyImplicitOptions) -> Result<Self, SolverError> {
        options.validate()?;
        Ok(Self { options })
    }

    /// The options the method was built with.
    pub fn options(&self) -> &LinearlyImplicitOptions {
        &self.options
    }
}

super::resume::resumable_wrapper! {
    /// [`LinearlyImplicit`] started (see [`Resumable`]).
    pub struct LinearlyImplicitStepper(FixedStepper<Ros2>);
}

impl super::Integrator for LinearlyImplicit {
    type Stepper = LinearlyImplicitStepper;

    fn start<S: OdeSystem + ?Sized>(
        &self,
        system: &S,
        start: Start<'_>,
    ) -> Result<LinearlyImplicitStepper, SolverError> {
        let options = &self.options;
        let method = Ros2 {
            engine: Ros2Stepper::with_dimension(start.state.len()),
            interval: options.jacobian_interval,
            since_jacobian: 0,
            step: options.step,
            ready: false,
        };
        let limits = FixedLimits {
            step: options.step,
            max_steps: options.max_steps,
            wall_clock_limit_s: options.wall_clock_limit_s,
        };
        FixedStepper::start(method, limits, system, start).map(LinearlyImplicitStepper)
    }
}

/// The method inside the fixed-step loop: the engine and when to refresh its Jacobian.
struct Ros2 {
    engine: Ros2Stepper,
    interval: Option<usize>,
    since_jacobian: usize,
    step: f64,
    ready: bool,
}

impl FixedStepMethod for Ros2 {
    fn prepare<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &[f64],
        f0: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), SolverError> {
        let due = !self.ready
            || self
                .interval
                .is_some_and(|every| self.since_jacobian >= every);
        if due {
            self.engine
                .linearise_at(system, t, x, f0, self.step, statistics)?;
            self.ready = true;
            self.since_jacobian = 0;
        }
        self.since_jacobian += 1;
        Ok(())
    }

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
        // A step shortened to land on a stop keeps the W of the full step: a W-method with
        // `T = (h_W/h)·J`, still of order 2.
        self.engine.advance(system, t, h, t_end_eval, x, f0)?;
        statistics.rhs_evaluations += 1;
        Ok(())
    }
}

/// A reusable single-step ROS2 engine with a frozen `W = I − γ·h·J`: its buffers are
/// allocated by [`Ros2Stepper::new`] (which takes the Jacobian and factorises `W`), and
/// [`Ros2Stepper::step`] then never allocates. For a hardware-in-the-loop or discrete-time
/// caller that advances a stiff plant by one sample at a time.
#[derive(Debug, Clone)]
pub struct Ros2Stepper {
    jacobian: JacobianWork,
    iteration: IterationMatrix,
    /// The step `W` was factorised for.
    step: f64,
    f0: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    stage: Vec<f64>,
    slope: Vec<f64>,
}

impl Ros2Stepper {
    fn with_dimension(n: usize) -> Self {
        Self {
            jacobian: JacobianWork::new(n, None),
            iteration: IterationMatrix::new(n, LinearSolver::Automatic),
            step: 0.0,
            f0: vec![0.0; n],
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            stage: vec![0.0; n],
            slope: vec![0.0; n],
        }
    }

    /// An engine for steps of `step` seconds, with the Jacobian of `system` at
    /// `(time, state)` (exact if the system supplies it, else by forward differences).
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] for a step that is not finite and positive or a state of
    /// the wrong length; [`SolverError::NonFiniteState`] for a non-finite derivative or
    /// Jacobian; [`SolverError::StepSizeUnderflow`] when `W` is singular for this step.
    pub fn new<S: OdeSystem + ?Sized>(
        system: &S,
        time: f64,
        state: &[f64],
        step: f64,
    ) -> Result<Self, SolverError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(SolverError::InvalidOption {
                name: "step",
                value: step,
                allowed: "finite and > 0",
            });
        }
        if state.len() != system.dimension() {
            return Err(SolverError::DimensionMismatch {
                expected: system.dimension(),
                given: state.len(),
            });
        }
        let mut engine = Self::with_dimension(state.len());
        let mut f0 = vec![0.0; state.len()];
        system.rhs(time, state, &mut f0);
        ensure_finite(&f0, time).map_err(|bad| bad.into_error(system, step))?;
        engine.linearise_at(system, time, state, &f0, step, &mut Statistics::default())?;
        Ok(engine)
    }

    /// The step `W` is factorised for, s.
    pub fn step_size(&self) -> f64 {
        self.step
    }

    /// Takes the Jacobian at `(time, x)` (derivative `f0`) and factorises `W` for `step`.
    fn linearise_at<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        x: &[f64],
        f0: &[f64],
        step: f64,
        statistics: &mut Statistics,
    ) -> Result<(), SolverError> {
        self.jacobian
            .evaluate(system, time, x, Some(f0), &mut statistics.rhs_evaluations)
            .map_err(|bad| bad.into_error(system, step))?;
        statistics.jacobian_evaluations += 1;
        statistics.factorisations += 1;
        let factorised = self
            .iteration
            .factorise(&self.jacobian.matrix, ROS2_GAMMA * step);
        statistics.sparse_factorisations += usize::from(self.iteration.is_sparse());
        if !factorised {
            return Err(SolverError::StepSizeUnderflow {
                time,
                step,
                state: system.state_name(0).to_owned(),
            });
        }
        self.step = step;
        Ok(())
    }

    /// Advances `x` by `h` given `f0 = f(t, x)`: one evaluation (the second stage, at
    /// `t_end_eval`).
    fn advance<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        x: &mut [f64],
        f0: &[f64],
    ) -> Result<(), NonFinite> {
        let Self {
            iteration,
            k1,
            k2,
            stage,
            slope,
            ..
        } = self;
        iteration.solve(f0, k1);
        for i in 0..x.len() {
            stage[i] = x[i] + h * k1[i];
        }
        system.rhs(t_end_eval, stage, slope);
        ensure_finite(slope, t_end_eval)?;
        for i in 0..x.len() {
            slope[i] -= 2.0 * k1[i];
        }
        iteration.solve(slope, k2);
        for i in 0..x.len() {
            x[i] += h * (1.5 * k1[i] + 0.5 * k2[i]);
        }
        ensure_finite(x, t + h)
    }

    /// Advances `state` in place by one step of [`Ros2Stepper::step_size`] from `time` (two
    /// evaluations of the right-hand side, no allocation). Does not check for non-finite
    /// values: they propagate into `state`. A `state` of another length than the engine's is
    /// left unchanged.
    pub fn step<S: OdeSystem + ?Sized>(&mut self, system: &S, time: f64, state: &mut [f64]) {
        if state.len() != self.f0.len() {
            return;
        }
        let mut f0 = std::mem::take(&mut self.f0);
        system.rhs(time, state, &mut f0);
        let step = self.step;
        // Non-finite values are left in `state` for the caller to see.
        let _ = self.advance(system, time, step, time + step, state, &f0);
        self.f0 = f0;
    }
}
