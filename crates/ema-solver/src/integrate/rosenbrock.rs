//! ROS34PW2: an adaptive, L-stable, stiffly accurate Rosenbrock–W method of order 3 with an
//! embedded method of order 2, for stiff systems.
//!
//! * Tableau: ROS34PW2 of J. Rang and L. Angermann, "New Rosenbrock W-methods of order 3 for
//!   partial differential algebraic equations of index 1", BIT Numerical Mathematics 45
//!   (2005) 761–787; four stages, γ = 0.435866521508459, nodes 0, 2γ, 0.7315799577888524, 1.
//!   It is a *W-method*: it keeps order 3 (and its embedded solution order 2) whatever matrix
//!   `T` stands in for the Jacobian in `W = I − γ·h·T`, so an old Jacobian costs stability
//!   margin, never order. For the same reason no `∂f/∂t` is needed: a non-autonomous system
//!   `x' = f(t, x)` is the autonomous one in `(x, t)`, and leaving the `∂f/∂t` column out of
//!   `T` is one more admissible `T`, which the order conditions cover. With `T` the exact
//!   Jacobian the method is L-stable (`R(∞) = 0`) and stiffly accurate (the new state is the
//!   last stage's argument plus its increment), so stiff components are damped out, not
//!   carried along. The tests check the order conditions of the W-method from this tableau.
//! * Implementation: the transformed form of Hairer & Wanner ("Solving Ordinary Differential
//!   Equations II", 2nd ed., section IV.7) with `uᵢ = Σⱼ γᵢⱼ kⱼ`, so that a stage costs one
//!   evaluation of the right-hand side and one solve with `W`, and no product with the
//!   Jacobian: `W·uᵢ = γh·f(t + αᵢh, x + Σⱼ aᵢⱼuⱼ) + γ·Σⱼ cᵢⱼuⱼ`, `x⁺ = x + Σⱼ a₄ⱼuⱼ + u₄`,
//!   error estimate `Σⱼ eⱼuⱼ` (order 3 minus the embedded order 2).
//! * Error and step-size control: the error estimate is measured as [`super::DormandPrince`]
//!   measures it (root mean square of `err_i / (atol + rtol·max(|x_i|, |x⁺_i|))`, accepted at
//!   most 1); a PI controller with exponents scaled to the estimate's order 3,
//!   `h_new = h · 0.9 · err^(−α) · err_old^β` with β = 0.2/3, α = 1/3 − 0.75·β, the factor
//!   kept within [0.2, 6], no growth right after a rejection, and `h · 0.9 · err^(−1/3)`
//!   after a rejection. After a rejected step `h_r` whose error is over 100 times what the
//!   last accepted step's error predicts for it (`err_prev·(h_r/h_prev)³`), steps stay below
//!   `0.9·h_r` until the solution has advanced by `20·h_r`: a step that fails for a reason
//!   the error model does not see (a stage reaching into another regime of a
//!   piecewise-defined right-hand side, while the steps just below it are very accurate)
//!   would otherwise be retried at once, and again after every breakpoint.
//! * Jacobian: by forward differences, column `j` from a step
//!   `δⱼ = √ε · max(|xⱼ|, scaleⱼ)` (the scales are [`RosenbrockOptions::state_scales`], 1 by
//!   default), reusing the derivative at the step start, so one Jacobian costs `n`
//!   evaluations of the right-hand side; or exact, from [`OdeSystem::jacobian`] when the
//!   system supplies it.
//! * Linear algebra: `W` is inverted in place by Gauss–Jordan elimination with partial
//!   pivoting, so that each stage's solve is a matrix–vector product (see the `dense` module
//!   for why); neither allocates. A singular `W` is treated like a rejected step: the step is
//!   halved.
//! * Stepping loop: the shared one of the `driver` module; this method adds to it, through
//!   its hooks, the even spreading of steps to a stop, the factorisation hold and the step
//!   ceiling below.
//! * Reuse of the Jacobian and of the factorisation (what makes the method cheap):
//!   - *Factorisation, with hysteresis.* `W` factorised for a step `h_f` is reused for steps
//!     in `[h_f / r, 1.01·h_f]` (`r` = [`RosenbrockOptions::refactor_ratio`], 1.2 by
//!     default). When the controller asks for a step in `(h_f, r·h_f]` the step is *held* at
//!     `h_f`: a small growth is not worth a factorisation. A step `h ≠ h_f` in that band (a
//!     small decrease, the steps spread before a stop) is taken with the old factors:
//!     `I − γ·h_f·J = I − γ·h·(s·J)` with `s = h_f/h`, which is the W-method with `T = s·J`,
//!     `1/1.01 ≤ s ≤ r` — still of order 3, and A-stable (the tests check `|R| ≤ 1` in the
//!     left half-plane at `s` = 1.2; `|R(∞)|` is then 0.34 instead of 0). Up to four
//!     factorisations, each for its own step, are kept per Jacobian, so that step sizes that
//!     come back find theirs; any other step is factorised afresh, and a new Jacobian drops
//!     them all.
//!   - *Steps spread evenly up to a stop.* The distance to the next stop (breakpoint or end
//!     time) is divided into equal steps no longer than the one asked for (or by less than
//!     1 % longer, to save a sliver of a step), so that a stop is landed on without a sliver
//!     and the steps between stops a fixed distance apart take a few values over and over.
//!   - *Jacobian.* A new one is taken at the start; after a rejected step whose Jacobian is
//!     old (not taken at that step's start) when its error exceeds 4 or it is the second
//!     step rejected with that Jacobian while old (the system may have changed regime: a
//!     contact closing, a limiter engaging; a milder first failure only shrinks the step;
//!     the second catches a Jacobian taken just before a switch, which then holds the step
//!     down like an explicit method's with only the odd rejection); after an accepted step,
//!     other than the first after the start or a breakpoint, whose error is above 0.2 and
//!     ten times what the last accepted step's error predicts for it
//!     (`err_prev·(h/h_prev)³`), with an old Jacobian; every
//!     [`RosenbrockOptions::jacobian_max_age`] accepted steps; and after every breakpoint
//!     unless [`RosenbrockOptions::refresh_jacobian_at_breakpoints`] is off.
//! * Dense output: the cubic Hermite interpolant through the states and derivatives at both
//!   ends of each accepted step (locally of order 3, like the method). The derivative at the
//!   new point is evaluated after acceptance and is also the next step's first stage, so an
//!   accepted step costs four evaluations of the right-hand side (three stages and that
//!   derivative) and a rejected one three; every Jacobian by differences costs `n` more.
//! * Breakpoints: as for [`super::DormandPrince`]: the steps land exactly on each; the stages
//!   at the end of the step that ends there are evaluated just before it, the derivative is
//!   evaluated afresh just after it, and the controller's memory is dropped there.
//! * Cost accounting: [`Statistics::rhs_evaluations`] counts every evaluation, including
//!   those spent on Jacobians, on the initial-step estimate and after breakpoints;
//!   [`Statistics::jacobian_evaluations`] and [`Statistics::factorisations`] count the
//!   Jacobians and the factorisations (inversions) of `W`.

use super::dense::{
    IterationMatrix, JacobianWork, LinearSolver, implicit_method, implicit_options,
};
use super::driver::{Attempt, Controller, MIN_OLD_ERROR, STRETCH, StepMethod, error_norm, hermite};
use super::{NonFinite, Statistics, ensure_finite, hairer_initial_step};
use crate::system::OdeSystem;

// ROS34PW2 (Rang & Angermann 2005), transformed (Hairer & Wanner, IV.7): aᵢⱼ = (α·Γ⁻¹)ᵢⱼ,
// cᵢⱼ = (diag(1/γ) − Γ⁻¹)ᵢⱼ, e = (b − b̂)·Γ⁻¹; computed in exact rational arithmetic from
// the published α, Γ, b, b̂ and rounded (the tests recompute them in floating point).
/// Diagonal of Γ.
const GAMMA: f64 = 0.435866521508459;
// Nodes αᵢ = Σⱼ αᵢⱼ (α₁ = 0).
const ALPHA2: f64 = 0.871733043016918;
const ALPHA3: f64 = 0.7315799577888524;
// α₄ = 1: the fourth stage is evaluated at the step end.
const A21: f64 = 2.0;
const A31: f64 = 1.4192173174557647;
const A32: f64 = -0.2592322116729697;
const A41: f64 = 4.18476048231916;
const A42: f64 = -0.28519201735549593;
const A43: f64 = 2.294280360279042;
const C21: f64 = -4.588560720558084;
const C31: f64 = -4.18476048231916;
const C32: f64 = 0.28519201735549593;
const C41: f64 = -6.368179200128358;
const C42: f64 = -6.795620944466836;
const C43: f64 = 2.870098604331056;
// Stiffly accurate: the weights mᵢ = (b·Γ⁻¹)ᵢ are a₄₁, a₄₂, a₄₃, 1.
const E1: f64 = 0.2777499476479681;
const E2: f64 = -1.403239895175999;
const E3: f64 = 1.7726301276675507;
const E4: f64 = 0.5;

/// An accepted error this many times what the previous step's error predicts for the step
/// (`err_prev · (h/h_prev)³`), and at least [`GROWTH_MIN_ERROR`], calls for a new Jacobian
/// when the current one is old.
const ERROR_GROWTH: f64 = 10.0;
const GROWTH_MIN_ERROR: f64 = 0.2;
/// A rejected step with an old Jacobian calls for a new one when its error exceeds this, or
/// when it is the second rejection with that Jacobian while old; a milder first failure only
/// shrinks the step.
const REFRESH_ERROR: f64 = 4.0;
/// After a rejected step `h_r` whose error is `CEILING_SURPRISE` times what the last accepted
/// step's error predicts for it, later steps are kept below `CEILING_FRACTION · h_r` until
/// the solution has advanced by `CEILING_SPAN · h_r`: where a step fails for a reason the
/// error model does not see (a stage reaching into another regime of a piecewise-defined
/// right-hand side, while the steps just below are very accurate), the controller would
/// otherwise grow straight back into the failure.
const CEILING_FRACTION: f64 = 0.9;
const CEILING_SURPRISE: f64 = 100.0;
const CEILING_SPAN: f64 = 20.0;
/// Factorisations kept per Jacobian, each for its own step.
const FACTORISATION_SLOTS: usize = 4;

implicit_options! {
    /// Options of the Rosenbrock–W method: those of
    /// [`AdaptiveOptions`](crate::integrate::AdaptiveOptions) and those of its Jacobian and
    /// factorisation reuse.
    pub struct RosenbrockOptions;
    /// The options shared with [`AdaptiveOptions`](crate::integrate::AdaptiveOptions) taken
    /// from `options`, the others at their defaults (unit state scales, a new Jacobian at least
    /// every 50 accepted steps and after every breakpoint, a 20 % hysteresis of the
    /// factorisation).
    fn from_adaptive;
    /// Accepted steps after which the Jacobian is re-evaluated at the latest (≥ 1).
    pub jacobian_max_age: usize = 50,
    /// Whether a new Jacobian is taken after every breakpoint. Turn it off for systems whose
    /// breakpoints only change an input and not how the derivative depends on the state (a
    /// piecewise-linear command): a stale Jacobian is still caught by the rejection rule.
    pub refresh_jacobian_at_breakpoints: bool = true,
    /// Hysteresis of the factorisation (finite, ≥ 1): `W` factorised for the step `h_f` is
    /// reused for steps in `[h_f / refactor_ratio, 1.01·h_f]`, and a step the controller would
    /// grow to at most `refactor_ratio · h_f` is held at `h_f`. 1 refactorises on every
    /// change (but for the 1 % by which a step may be stretched to reach a stop).
    pub refactor_ratio: f64 = 1.2,
}

implicit_method! {
    /// The adaptive Rosenbrock–W method ROS34PW2 with Jacobian and factorisation reuse and
    /// cubic Hermite dense output (see the module documentation).
    pub struct Rosenbrock(RosenbrockOptions) -> RosenbrockStepper;
}

/// The factorisations kept for the current Jacobian, each for its own step, so that a step
/// size that comes back (the steps spread evenly between breakpoints a fixed distance apart
/// take a few values over and over) finds its factorisation still there.
#[derive(Debug, Clone)]
struct Factorisations {
    slots: Vec<IterationMatrix>,
    /// The step each slot was made for, if it holds one for the current Jacobian.
    steps: Vec<Option<f64>>,
    /// When each slot was last used (for replacing the least recently used).
    used: Vec<u64>,
    clock: u64,
    /// The slot in use.
    current: usize,
    /// Whether the last factorisation made was the sparse LU's.
    last_sparse: bool,
}

impl Factorisations {
    fn new(n: usize, linear_solver: LinearSolver) -> Self {
        Self {
            slots: (0..FACTORISATION_SLOTS)
                .map(|_| IterationMatrix::new(n, linear_solver))
                .collect(),
            steps: vec![None; FACTORISATION_SLOTS],
            used: vec![0; FACTORISATION_SLOTS],
            clock: 0,
            current: 0,
            last_sparse: false,
        }
    }

    /// Forgets every factorisation (the Jacobian changed).
    fn clear(&mut self) {
        self.steps.fill(None);
    }

    /// The step to take when `asked` is asked for: the largest factorised `h_f` with
    /// `h_f ≤ asked ≤ ratio·h_f` (a small growth is held), or `asked`.
    fn hold(&self, asked: f64, ratio: f64) -> f64 {
        self.steps
            .iter()
            .flatten()
            .filter(|&&held| held <= asked && asked <= ratio * held)
            .fold(
                asked,
                |best, &held| if best == asked { held } else { best.max(held) },
            )
    }

    /// Makes a factorisation usable for `step` current: one made for `h_f` with
    /// `step / 1.01 ≤ h_f ≤ ratio·step` (the closest), or a new one in the least recently used
    /// slot.
    /// `Ok(true)` when a new one was made; `Err(())` when `W` is singular for `step`.
    fn select(&mut self, jacobian: &[f64], step: f64, ratio: f64) -> Result<bool, ()> {
        self.clock += 1;
        let mut best: Option<(usize, f64)> = None;
        for (index, held) in self.steps.iter().enumerate() {
            if let Some(held) = *held
                && step <= held * STRETCH
                && held <= ratio * step
                && best.is_none_or(|(_, closest)| held < closest)
            {
                best = Some((index, held));
            }
        }
        if let Some((index, _)) = best {
            self.current = index;
            self.used[index] = self.clock;
            return Ok(false);
        }
        let index = self
            .steps
            .iter()
            .position(Option::is_none)
            .or_else(|| (0..self.used.len()).min_by_key(|&index| self.used.get(index).copied()))
            .unwrap_or(0);
        self.steps[index] = None;
        let factorised = self.slots[index].factorise(jacobian, GAMMA * step);
        self.last_sparse = self.slots[index].is_sparse();
        if !factorised {
            return Err(());
        }
        self.steps[index] = Some(step);
        self.current = index;
        self.used[index] = self.clock;
        Ok(true)
    }

    /// Whether the last factorisation made was the sparse LU's.
    fn last_was_sparse(&self) -> bool {
        self.last_sparse
    }

    /// Writes `W⁻¹·rhs` into `out` with the current factorisation.
    fn solve(&mut self, rhs: &[f64], out: &mut [f64]) {
        if let Some(inverse) = self.slots.get_mut(self.current) {
            inverse.solve(rhs, out);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// One solve
// ---------------------------------------------------------------------------------------------

/// The buffers of one solve, allocated once before the step loop.
struct Work {
    /// State at the start of the step.
    x: Vec<f64>,
    /// Derivative at the start of the step (the first stage).
    f0: Vec<f64>,
    /// State at the end of the step.
    x_new: Vec<f64>,
    /// Derivative at the end of the step: the next step's `f0`.
    f1: Vec<f64>,
    u1: Vec<f64>,
    u2: Vec<f64>,
    u3: Vec<f64>,
    u4: Vec<f64>,
    /// Argument of the stage being evaluated.
    stage: Vec<f64>,
    /// Derivative at the stage.
    slope: Vec<f64>,
    /// The Jacobian and its scratch.
    jacobian: JacobianWork,
    /// Right-hand side of the stage being solved for.
    rhs: Vec<f64>,
    factorisations: Factorisations,
}

/// Outcome of one trial step: its weighted error norm and the component that dominates it.
struct Trial {
    error: f64,
    worst: usize,
}

impl Work {
    fn new(initial: &[f64], scales: Option<&[f64]>, linear_solver: LinearSolver) -> Self {
        let n = initial.len();
        let zeros = vec![0.0; n];
        Self {
            x: initial.to_vec(),
            f0: zeros.clone(),
            x_new: zeros.clone(),
            f1: zeros.clone(),
            u1: zeros.clone(),
            u2: zeros.clone(),
            u3: zeros.clone(),
            u4: zeros.clone(),
            stage: zeros.clone(),
            slope: zeros,
            jacobian: JacobianWork::new(n, scales),
            rhs: vec![0.0; n],
            factorisations: Factorisations::new(n, linear_solver),
        }
    }

    /// Computes the stages of a step of size `h` from `t`, the new state and the error
    /// estimate; `f0` is the derivative at `(t, x)` and the current factorisation is that of
    /// `I − γ·h_f·J` for an `h_f` within the reuse band of `h`. The last stage is evaluated at
    /// `t_end_eval`, the step end or, when that is a breakpoint, just before it.
    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        options: &RosenbrockOptions,
        evaluations: &mut usize,
    ) -> Result<Trial, NonFinite> {
        let Self {
            x,
            f0,
            x_new,
            u1,
            u2,
            u3,
            u4,
            stage,
            slope,
            rhs,
            factorisations,
            ..
        } = self;
        let gh = GAMMA * h;

        for (r, &f) in rhs.iter_mut().zip(&*f0) {
            *r = gh * f;
        }
        factorisations.solve(rhs, u1);

        for ((s, &x), &v1) in stage.iter_mut().zip(&*x).zip(&*u1) {
            *s = x + A21 * v1;
        }
        let time = t + ALPHA2 * h;
        system.rhs(time, stage, slope);
        *evaluations += 1;
        ensure_finite(slope, time)?;
        for ((r, &f), &v1) in rhs.iter_mut().zip(&*slope).zip(&*u1) {
            *r = gh * f + (GAMMA * C21) * v1;
        }
        factorisations.solve(rhs, u2);

        for (i, s) in stage.iter_mut().enumerate() {
            *s = x[i] + A31 * u1[i] + A32 * u2[i];
        }
        let time = t + ALPHA3 * h;
        system.rhs(time, stage, slope);
        *evaluations += 1;
        ensure_finite(slope, time)?;
        for (i, r) in rhs.iter_mut().enumerate() {
            *r = gh * slope[i] + GAMMA * (C31 * u1[i] + C32 * u2[i]);
        }
        factorisations.solve(rhs, u3);

        for (i, s) in stage.iter_mut().enumerate() {
            *s = x[i] + A41 * u1[i] + A42 * u2[i] + A43 * u3[i];
        }
        system.rhs(t_end_eval, stage, slope);
        *evaluations += 1;
        ensure_finite(slope, t_end_eval)?;
        for (i, r) in rhs.iter_mut().enumerate() {
            *r = gh * slope[i] + GAMMA * (C41 * u1[i] + C42 * u2[i] + C43 * u3[i]);
        }
        factorisations.solve(rhs, u4);

        for ((new, &s), &v4) in x_new.iter_mut().zip(&*stage).zip(&*u4) {
            *new = s + v4;
        }
        ensure_finite(x_new, t + h)?;

        let estimate = (0..x.len()).map(|i| E1 * u1[i] + E2 * u2[i] + E3 * u3[i] + E4 * u4[i]);
        let (error, worst) = error_norm(
            estimate,
            x,
            x_new,
            options.relative_tolerance,
            options.absolute_tolerance,
        );
        Ok(Trial { error, worst })
    }

    /// Writes the cubic Hermite interpolant at `t + theta·h` of the step just taken into `out`.
    fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]) {
        hermite((&self.x, &self.x_new), (&self.f0, &self.f1), theta, h, out);
    }
}

/// Whether `error` for a step of size `step` exceeds `factor` times what the error model
/// predicts from the last accepted step (`(error, size)`): `error_prev · (step/size)³`.
fn surprise(previous: Option<(f64, f64)>, error: f64, step: f64, factor: f64) -> bool {
    previous.is_some_and(|(previous_error, size)| {
        let predicted = previous_error.max(MIN_OLD_ERROR * 1e-6) * (step / size).powi(3);
        error > factor * predicted
    })
}

/// The step to take from `t` towards `stop`, `room = stop − t` away, when the controller asks
/// for `wanted`: the room divided into equal steps no longer than `wanted`, or stretched by
/// less than 1 % when that saves a step of less than 1 % of `wanted`. Returns the step and
/// whether it lands on `stop`.
fn spread(room: f64, wanted: f64) -> (f64, bool) {
    let ratio = room / wanted;
    if ratio <= STRETCH {
        return (room, true);
    }
    let mut count = ratio.ceil();
    // Less than 1 % of a step left over: stretch the others (each by less than 1 %).
    if ratio - (count - 1.0) <= STRETCH - 1.0 {
        count -= 1.0;
    }
    if count <= 1.0 {
        (room, true)
    } else {
        (room / count, false)
    }
}

/// The method as the shared loop drives it: the buffers and the Jacobian state of one solve.
struct Method {
    options: RosenbrockOptions,
    work: Work,
    /// Where `f0` was evaluated: the Jacobian is taken there too; and where `f1` was.
    t_f0: f64,
    t_f1: f64,
    /// Whether a Jacobian is due, whether the current one was taken at the current step's
    /// start, how many accepted steps have used it, and how many steps it rejected while old.
    jacobian_due: bool,
    jacobian_fresh: bool,
    jacobian_age: usize,
    stale_rejections: usize,
    /// Error and size of the last accepted step, to tell an error that grows as the error
    /// model says from a surprise; and whether no step has been accepted since the start or
    /// the last breakpoint (where a larger error is no surprise).
    previous: Option<(f64, f64)>,
    restarted: bool,
    /// After a surprising rejection, steps stay below `ceiling` until `ceiling_until` (see
    /// [`CEILING_SPAN`]).
    ceiling: f64,
    ceiling_until: f64,
}

impl Method {
    fn new(n: usize, options: &RosenbrockOptions) -> Self {
        Self {
            options: options.clone(),
            work: Work::new(
                &vec![0.0; n],
                options.state_scales.as_deref(),
                options.linear_solver,
            ),
            t_f0: 0.0,
            t_f1: 0.0,
            jacobian_due: true,
            jacobian_fresh: false,
            jacobian_age: 0,
            stale_rejections: 0,
            previous: None,
            restarted: true,
            ceiling: f64::INFINITY,
            ceiling_until: f64::NEG_INFINITY,
        }
    }
}

impl StepMethod for Method {
    fn start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        initial: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        self.work.x.copy_from_slice(initial);
        self.restart(system, time, statistics)
    }

    fn state(&self) -> &[f64] {
        &self.work.x
    }

    fn new_state(&self) -> &[f64] {
        &self.work.x_new
    }

    fn derivative(&self) -> &[f64] {
        &self.work.f0
    }

    fn initial_step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        room: f64,
        max_step: f64,
        statistics: &mut Statistics,
    ) -> f64 {
        let work = &mut self.work;
        hairer_initial_step(
            system,
            time,
            (&work.x, &work.f0),
            (&mut work.stage, &mut work.slope),
            room,
            (
                self.options.relative_tolerance,
                self.options.absolute_tolerance,
                max_step,
            ),
            f64::cbrt,
            &mut statistics.rhs_evaluations,
        )
    }

    fn controller(&self) -> Controller {
        Controller::for_order(3.0, 0.2 / 3.0, 6.0)
    }

    fn plan(&self, room: f64, wanted: f64) -> (f64, bool) {
        spread(room, wanted)
    }

    fn prepare<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        asked: f64,
        statistics: &mut Statistics,
    ) -> Result<f64, NonFinite> {
        if self.jacobian_due {
            let work = &mut self.work;
            work.jacobian.evaluate(
                system,
                self.t_f0,
                &work.x,
                Some(&work.f0),
                &mut statistics.rhs_evaluations,
            )?;
            statistics.jacobian_evaluations += 1;
            self.jacobian_due = false;
            self.jacobian_fresh = true;
            self.jacobian_age = 0;
            self.stale_rejections = 0;
            work.factorisations.clear();
        }
        if time >= self.ceiling_until {
            self.ceiling = f64::INFINITY;
        }
        // Hold a small growth at the factorised step.
        Ok(self
            .work
            .factorisations
            .hold(asked.min(self.ceiling), self.options.refactor_ratio))
    }

    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        statistics: &mut Statistics,
    ) -> Result<Attempt, NonFinite> {
        let work = &mut self.work;
        match work
            .factorisations
            .select(&work.jacobian.matrix, h, self.options.refactor_ratio)
        {
            Ok(new) => {
                statistics.factorisations += usize::from(new);
                statistics.sparse_factorisations +=
                    usize::from(new && work.factorisations.last_was_sparse());
            }
            Err(()) => {
                // W is singular for this step: try a shorter one.
                statistics.factorisations += 1;
                statistics.sparse_factorisations +=
                    usize::from(work.factorisations.last_was_sparse());
                return Ok(Attempt::Failed { factor: 0.5 });
            }
        }
        let trial = work.trial(
            system,
            t,
            h,
            t_end_eval,
            &self.options,
            &mut statistics.rhs_evaluations,
        )?;
        Ok(Attempt::Computed {
            error: trial.error,
            worst: trial.worst,
        })
    }

    fn complete<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t_end_eval: f64,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let work = &mut self.work;
        system.rhs(t_end_eval, &work.x_new, &mut work.f1);
        statistics.rhs_evaluations += 1;
        self.t_f1 = t_end_eval;
        ensure_finite(&work.f1, t_end_eval)
    }

    fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]) {
        self.work.interpolate(theta, h, out);
    }

    fn advance(&mut self) {
        let work = &mut self.work;
        std::mem::swap(&mut work.x, &mut work.x_new);
        std::mem::swap(&mut work.f0, &mut work.f1);
        self.t_f0 = self.t_f1;
    }

    fn regime_changed(&mut self) {
        if !self.jacobian_fresh {
            self.jacobian_due = true;
        }
    }

    fn restart<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let work = &mut self.work;
        system.rhs(time, &work.x, &mut work.f0);
        statistics.rhs_evaluations += 1;
        self.t_f0 = time;
        self.restarted = true;
        if self.options.refresh_jacobian_at_breakpoints {
            self.jacobian_due = true;
        }
        ensure_finite(&work.f0, time)
    }

    fn accepted(&mut self, _time: f64, step: f64, error: f64, next: f64) -> f64 {
        // An error far above what the previous step's error predicts for this step, with an
        // old Jacobian: the system may have changed regime since it was taken.
        if !self.jacobian_fresh
            && !self.restarted
            && error > GROWTH_MIN_ERROR
            && surprise(self.previous, error, step, ERROR_GROWTH)
        {
            self.jacobian_due = true;
        }
        self.previous = Some((error, step));
        self.restarted = false;
        self.jacobian_fresh = false;
        self.jacobian_age += 1;
        if self.jacobian_age >= self.options.jacobian_max_age {
            self.jacobian_due = true;
        }
        next
    }

    fn rejected(&mut self, time: f64, step: f64, error: f64, retry: f64) -> f64 {
        if surprise(self.previous, error, step, CEILING_SURPRISE) {
            self.ceiling = self.ceiling.min(CEILING_FRACTION * step);
            self.ceiling_until = time + CEILING_SPAN * step;
        }
        if !self.jacobian_fresh {
            self.stale_rejections += 1;
            if error > REFRESH_ERROR || self.stale_rejections >= 2 {
                self.jacobian_due = true;
            }
        }
        retry
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The transformed coefficients, recomputed from the published tableau.
    #[test]
    // The tableau as published, with 17 significant digits; matrix formulas with indices.
    #[allow(clippy::excessive_precision, clippy::needless_range_loop)]
    fn transformed_coefficients_match_the_published_tableau() {
        let g = GAMMA;
        let alpha = [
            [0.0, 0.0, 0.0, 0.0],
            [0.87173304301691801, 0.0, 0.0, 0.0],
            [0.84457060015369423, -0.11299064236484185, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ];
        let gamma = [
            [g, 0.0, 0.0, 0.0],
            [-0.87173304301691801, g, 0.0, 0.0],
            [-0.90338057013044082, 0.054180672388095326, g, 0.0],
            [
                0.24212380706095346,
                -1.2232505839045147,
                0.54526025533510214,
                g,
            ],
        ];
        let b = [
            0.24212380706095346,
            -1.2232505839045147,
            1.5452602553351020,
            g,
        ];
        let b_hat = [
            0.37810903145819369,
            -0.096042292212423178,
            0.5,
            0.2179332607542295,
        ];
        // Γ⁻¹ by forward substitution.
        let mut inverse = [[0.0f64; 4]; 4];
        for i in 0..4 {
            inverse[i][i] = 1.0 / gamma[i][i];
            for j in 0..i {
                let sum: f64 = (j..i).map(|k| gamma[i][k] * inverse[k][j]).sum();
                inverse[i][j] = -sum / gamma[i][i];
            }
        }
        let a = |i: usize, j: usize| (0..4).map(|k| alpha[i][k] * inverse[k][j]).sum::<f64>();
        let c = |i: usize, j: usize| -inverse[i][j];
        let m = |w: &[f64; 4], j: usize| (0..4).map(|k| w[k] * inverse[k][j]).sum::<f64>();
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-13 * y.abs().max(1.0);
        for (value, expected) in [
            (A21, a(1, 0)),
            (A31, a(2, 0)),
            (A32, a(2, 1)),
            (A41, a(3, 0)),
            (A42, a(3, 1)),
            (A43, a(3, 2)),
            (C21, c(1, 0)),
            (C31, c(2, 0)),
            (C32, c(2, 1)),
            (C41, c(3, 0)),
            (C42, c(3, 1)),
            (C43, c(3, 2)),
            (E1, m(&b, 0) - m(&b_hat, 0)),
            (E2, m(&b, 1) - m(&b_hat, 1)),
            (E3, m(&b, 2) - m(&b_hat, 2)),
            (E4, m(&b, 3) - m(&b_hat, 3)),
            // Stiffly accurate: the weights are the last row of a, and 1.
            (A41, m(&b, 0)),
            (A42, m(&b, 1)),
            (A43, m(&b, 2)),
            (1.0, m(&b, 3)),
            (ALPHA2, alpha[1].iter().sum()),
            (ALPHA3, alpha[2].iter().sum()),
            (1.0, alpha[3].iter().sum()),
        ] {
            assert!(close(value, expected), "{value} vs {expected}");
        }

        // The order conditions of a W-method of order 3 (any T in W = I − γhT): with
        // αᵢ = Σⱼ αᵢⱼ and γᵢ' = Σ_{j≤i} γᵢⱼ: Σbᵢ = 1, Σbᵢαᵢ = 1/2, Σbᵢγᵢ' = 0, Σbᵢαᵢ² = 1/3,
        // Σbᵢαᵢⱼαⱼ = 1/6, Σbᵢαᵢⱼγⱼ' = 0, Σbᵢγᵢⱼαⱼ = 0, Σbᵢγᵢⱼγⱼ' = 0; the embedded weights
        // satisfy the first three (order 2).
        let nodes: Vec<f64> = alpha.iter().map(|row| row.iter().sum()).collect();
        let gamma_sums: Vec<f64> = gamma.iter().map(|row| row.iter().sum()).collect();
        let double = |w: &[f64; 4], left: &[[f64; 4]; 4], right: &[f64]| -> f64 {
            (0..4)
                .flat_map(|i| (0..4).map(move |j| (i, j)))
                .map(|(i, j)| w[i] * left[i][j] * right[j])
                .sum()
        };
        let single = |w: &[f64; 4], v: &dyn Fn(usize) -> f64| (0..4).map(|i| w[i] * v(i)).sum();
        for w in [&b, &b_hat] {
            assert!(close(w.iter().sum(), 1.0));
            assert!(close(single(w, &|i| nodes[i]), 0.5));
            assert!(single(w, &|i| gamma_sums[i]).abs() < 1e-14);
        }
        assert!(close(single(&b, &|i| nodes[i] * nodes[i]), 1.0 / 3.0));
        assert!(close(double(&b, &alpha, &nodes), 1.0 / 6.0));
        assert!(double(&b, &alpha, &gamma_sums).abs() < 1e-14);
        assert!(double(&b, &gamma, &nodes).abs() < 1e-14);
        assert!(double(&b, &gamma, &gamma_sums).abs() < 1e-14);
    }

    /// `x' = M·x` with `M = [[a, −b], [b, a]]`: eigenvalues `a ± ib`; one step maps `(1, 0)` to
    /// `(Re R, Im R)` of the stability function `R(z, s·z)` at `z = h·(a + ib)`.
    struct Rotation {
        a: f64,
        b: f64,
    }

    impl OdeSystem for Rotation {
        fn dimension(&self) -> usize {
            2
        }
        fn state_names(&self) -> &[&'static str] {
            &["re", "im"]
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = self.a * x[0] - self.b * x[1];
            dx[1] = self.b * x[0] + self.a * x[1];
        }
    }

    /// |R(z, s·z)|: one step of size 1 with the exact Jacobian, factorised for the step `s`.
    fn amplification(z_re: f64, z_im: f64, s: f64) -> f64 {
        let system = Rotation { a: z_re, b: z_im };
        let options = RosenbrockOptions::default();
        let mut work = Work::new(&[1.0, 0.0], None, LinearSolver::Dense);
        system.rhs(0.0, &work.x, &mut work.f0);
        // Column-major M.
        work.jacobian
            .matrix
            .copy_from_slice(&[z_re, z_im, -z_im, z_re]);
        assert_eq!(
            work.factorisations.select(&work.jacobian.matrix, s, s),
            Ok(true)
        );
        let mut evaluations = 0;
        let trial = work.trial(&system, 0.0, 1.0, 1.0, &options, &mut evaluations);
        assert!(trial.is_ok());
        assert_eq!(evaluations, 3);
        work.x_new[0].hypot(work.x_new[1])
    }

    #[test]
    fn the_method_is_l_stable_and_a_stable_with_the_reuse_band() {
        // L-stable: R(z) → 0 as z → −∞ (R(z) = O(1/z)).
        assert!(amplification(-1e4, 0.0, 1.0) < 1e-3);
        assert!(amplification(-1e8, 0.0, 1.0) < 1e-7);
        // Accurate for small z: R(z) ≈ e^z.
        assert!((amplification(-0.01, 0.0, 1.0) - (-0.01f64).exp()).abs() < 1e-9);
        // A-stable in the left half-plane, with T = J and with T = 1.2·J (a factorisation
        // reused for a step 1.2 times shorter), where R(∞) = 0.34.
        for s in [1.0, 1.2] {
            for decade in -20..=60 {
                let radius = 10f64.powf(f64::from(decade) / 10.0);
                for degrees in (90..=270).step_by(5) {
                    let (sin, cos) = f64::from(degrees).to_radians().sin_cos();
                    let r = amplification(radius * cos, radius * sin, s);
                    assert!(
                        r <= 1.0 + 1e-9,
                        "|R| = {r} at z = {radius}∠{degrees}°, s = {s}"
                    );
                }
            }
        }
        let at_infinity = amplification(-1e9, 0.0, 1.2);
        assert!((at_infinity - 0.3369).abs() < 1e-3, "{at_infinity}");
    }

    #[test]
    fn steps_are_spread_evenly_to_a_stop() {
        assert_eq!(spread(1.0, 2.0), (1.0, true));
        assert_eq!(spread(1.005, 1.0), (1.005, true));
        let (step, landing) = spread(10.0, 1.0);
        assert!(!landing && (step - 1.0).abs() < 1e-15);
        // A leftover under 1 % of a step is shared out; a larger one makes one more step.
        let (step, landing) = spread(10.005, 1.0);
        assert!(!landing && (step - 1.0005).abs() < 1e-12);
        let (step, landing) = spread(10.000_000_001, 1.0);
        assert!(!landing && step > 1.0 && step < 1.0 + 1e-9);
        let (step, landing) = spread(10.05, 1.0);
        assert!(!landing && (step - 10.05 / 11.0).abs() < 1e-12);
        let (step, landing) = spread(1843.3, 1.0);
        assert!(!landing && step < 1.0 && (step - 1843.3 / 1844.0).abs() < 1e-12);
        let (step, landing) = spread(10.5, 1.0);
        assert!(!landing && (step - 10.5 / 11.0).abs() < 1e-12);
        let (step, landing) = spread(1.5, 1.0);
        assert!(!landing && (step - 0.75).abs() < 1e-15);
    }
}
