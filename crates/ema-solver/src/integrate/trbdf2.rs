//! TR-BDF2: an adaptive, L-stable, stiffly accurate one-step method of order 2 with an
//! embedded estimate of order 3, solved by a simplified Newton iteration.
//!
//! * Method: a trapezoidal step to `t + γh` followed by a BDF2 step to `t + h`, with
//!   `γ = 2 − √2` so that both stages share one iteration matrix (M. E. Hosea and
//!   L. F. Shampine, "Analysis and implementation of TR-BDF2", Applied Numerical Mathematics 20
//!   (1996) 21–37). As a three-stage ESDIRK with an explicit first stage: nodes `0, γ, 1`,
//!   `a = [[0], [d, d], [w, w, d]]` with `d = γ/2`, `w = √2/4`, weights `b = (w, w, d)` (the
//!   last row: stiffly accurate), embedded third-order weights
//!   `b̂ = ((1 − w)/3, (3w + 1)/3, d/3)`. Its stability function is L-stable (`R(∞) = 0`).
//!   The tests check the order conditions and `R` from these coefficients.
//! * Stages: each implicit stage `z = base + d·h·f(t + c·h, z)` is solved by simplified Newton
//!   with `W = I − d·h_W·J`, starting from `base + d·h·k_prev` (the previous stage's slope).
//!   The stage slope is then taken as `k = (z − base)/(d·h)`, which satisfies the stage
//!   equation to the Newton tolerance without another evaluation of `f`, and does not
//!   amplify the Newton error by the stiffness the way `f(z)` would. The last stage's slope is
//!   the derivative at the new point (FSAL). Convergence is judged as in Hairer & Wanner
//!   ("Solving ODEs II", IV.8, as RADAU5 does): with the contraction rate `θ` of successive
//!   increments, the iteration stops when `θ/(1 − θ)·‖Δ‖ ≤ κ` (κ = 0.03 in the error norm),
//!   the first increment judged with the factor `θ/(1 − θ)` of the previous iteration to
//!   converge raised to 0.8 (1 after a failure), so that a stage whose predictor is already
//!   good costs one evaluation; it fails when `θ ≥ 0.9`, when `θ/(1 − θ)·θ^(k_max − k)·‖Δ‖ > κ`
//!   predicts that the iterations left cannot converge, or after [`MAX_NEWTON_ITERATIONS`].
//! * Error estimate: `h·Σ(bᵢ − b̂ᵢ)kᵢ`, filtered through the iteration matrix,
//!   `W⁻¹·h·Σ(bᵢ − b̂ᵢ)kᵢ` (Shampine), so that stiff components, which the method damps,
//!   do not inflate it; measured as DOPRI5 measures its own (weighted RMS, accepted at most 1),
//!   with a PI controller for an estimate of order 3.
//! * Jacobian and factorisation reuse: the Jacobian (exact from [`OdeSystem::jacobian`] or by
//!   forward differences, `n + 1` evaluations) is taken at the start and kept until a Newton
//!   iteration fails or converges slowly (`θ > 0.5`) with it, or
//!   [`TrBdf2Options::jacobian_max_age`] accepted steps have used it. A step rejected for its
//!   error keeps it: the estimate is filtered through `W`, and a Jacobian that still lets the
//!   Newton iteration converge filters it well enough (refreshing it after errors above 2
//!   took 644 Jacobians instead of 433 on the EMA's profile, and more evaluations).
//!   `W` factorised for `h_W` serves every step in `[h_W/r, r·h_W]`
//!   (`r` = [`TrBdf2Options::refactor_ratio`]): a simplified Newton iteration with the `W` of
//!   a different step converges to the same stage values, only more slowly, and the rate
//!   monitoring fails it (a new factorisation, then a new Jacobian) when it is too slow.
//!   A singular `W` or a failed iteration retries the step at half its size (or at the same
//!   size with a fresh Jacobian when the old one was to blame).
//! * Dense output: the cubic Hermite interpolant through the states and derivatives at both
//!   ends of each step (locally of order 3, above the method's order 2).
//! * Breakpoints, sampling, budgets and errors: the shared loop (see the `driver` module).
//!   The Jacobian is kept across breakpoints, where the right-hand side jumps in time but
//!   rarely in how it depends on the state; a stale one is caught by the rules above.

use super::dense::{IterationMatrix, JacobianWork, implicit_method, implicit_options};
use super::driver::{Attempt, Controller, StepMethod, error_norm, hermite};
use super::sensitivity::{Sensitivities, Stage, Tolerances};
use super::trbdf2_tableau::{D, E1, E2, E3, GAMMA, W};
use super::{NonFinite, Statistics, ensure_finite, hairer_initial_step};
use crate::system::OdeSystem;

/// Most simplified Newton iterations per stage.
pub const MAX_NEWTON_ITERATIONS: usize = 7;
/// The Newton iteration stops when its estimated error is below this, in the error norm.
/// The stage error it leaves is a third of the local error the step is allowed, and the
/// iteration error of both stages enters the filtered estimate only through `W⁻¹`: on the
/// EMA's profile, 0.3 instead of RADAU5's 0.03 saves a quarter of the evaluations and moves
/// no metric by more than 0.05 % (docs/performance.md).
const NEWTON_TOLERANCE: f64 = 0.3;
/// A contraction rate above this fails the iteration.
const DIVERGENCE_RATE: f64 = 0.9;
/// A contraction rate above this calls for a new Jacobian.
const SLOW_RATE: f64 = 0.5;

implicit_options! {
    /// Options of [`TrBdf2`].
    pub struct TrBdf2Options;
    /// The options shared with [`AdaptiveOptions`](crate::integrate::AdaptiveOptions) taken
    /// from `options`, the others at their defaults (unit state scales, a Jacobian kept for at
    /// most 100 accepted steps, `W` kept within a factor 5 of its step: the Newton
    /// iteration's rate monitoring catches a `W` too far from the step's, and refactorising is
    /// the dearer part of a TR-BDF2 step).
    fn from_adaptive;
    /// Accepted steps after which the Jacobian is re-evaluated at the latest (≥ 1).
    pub jacobian_max_age: usize = 100,
    /// `W` factorised for `h_W` is kept for steps in `[h_W/ratio, ratio·h_W]` (finite, ≥ 1).
    pub refactor_ratio: f64 = 5.0,
}

implicit_method! {
    /// The adaptive TR-BDF2 method (see the module documentation).
    pub struct TrBdf2(TrBdf2Options) -> TrBdf2Stepper;
}

/// The outcome of one stage's Newton iteration.
enum Newton {
    Converged { rate: f64 },
    Failed,
}

/// The method's buffers and its Jacobian and factorisation state.
struct Method {
    options: TrBdf2Options,
    /// State at the start of the step, and the derivative there.
    x: Vec<f64>,
    f0: Vec<f64>,
    /// Where `f0` was evaluated (the Jacobian is taken there too), and where the new point's
    /// derivative was (it becomes `t_f0` when the step is made the current one).
    t_f0: f64,
    t_k3: f64,
    /// The trapezoidal stage and its slope.
    z2: Vec<f64>,
    k2: Vec<f64>,
    /// The new state and its slope (the derivative at the new point).
    x_new: Vec<f64>,
    k3: Vec<f64>,
    /// The reciprocal error scales `1/(atol + rtol·|x|)` of the Newton norm, set per step.
    weights: Vec<f64>,
    /// Scratch: a stage's base, the Newton residual and increment, the derivative at an
    /// iterate, the error estimate.
    base: Vec<f64>,
    residual: Vec<f64>,
    increment: Vec<f64>,
    slope: Vec<f64>,
    estimate: Vec<f64>,
    jacobian: JacobianWork,
    iteration: IterationMatrix,
    /// The step `W` was factorised for, with the current Jacobian.
    factorised_for: Option<f64>,
    jacobian_due: bool,
    /// Whether the Jacobian was taken at the current step's start.
    jacobian_fresh: bool,
    jacobian_age: usize,
    /// Contraction rate of the last Newton iteration to converge.
    last_rate: f64,
    /// The error factor `θ/(1 − θ)` of the last Newton iteration (1 after a failure or a new
    /// Jacobian), from which the next iteration judges its first increment.
    contraction: f64,
    /// The start and size of the step last attempted, and its stages' Newton contraction
    /// rates (the carried factor where a stage converged at its first increment).
    attempted: (f64, f64),
    stage_rates: (f64, f64),
    /// The forward sensitivities, when the system states parameters.
    sensitivities: Option<Sensitivities>,
}

impl Method {
    fn new(n: usize, options: &TrBdf2Options) -> Self {
        let zeros = vec![0.0; n];
        Self {
            options: options.clone(),
            x: zeros.clone(),
            f0: zeros.clone(),
            t_f0: 0.0,
            t_k3: 0.0,
            z2: zeros.clone(),
            k2: zeros.clone(),
            x_new: zeros.clone(),
            k3: zeros.clone(),
            weights: zeros.clone(),
            base: zeros.clone(),
            residual: zeros.clone(),
            increment: zeros.clone(),
            slope: zeros.clone(),
            estimate: zeros,
            jacobian: JacobianWork::new(n, options.state_scales.as_deref()),
            iteration: IterationMatrix::new(n, options.linear_solver),
            factorised_for: None,
            jacobian_due: true,
            jacobian_fresh: false,
            jacobian_age: 0,
            last_rate: 0.0,
            contraction: 1.0,
            attempted: (0.0, 0.0),
            stage_rates: (0.0, 0.0),
            sensitivities: None,
        }
    }

    /// Solves `z = base + d·h·f(time, z)` for `z` (holding its start value) by simplified
    /// Newton, leaving the slope `(z − base)/(d·h)` in `slope_out`.
    #[allow(clippy::too_many_arguments)]
    fn solve_stage<S: OdeSystem + ?Sized>(
        system: &S,
        time: f64,
        dh: f64,
        (weights, base, z): (&[f64], &[f64], &mut [f64]),
        (residual, increment, slope): (&mut [f64], &mut [f64], &mut [f64]),
        (iteration, contraction): (&mut IterationMatrix, &mut f64),
        slope_out: &mut [f64],
        statistics: &mut Statistics,
    ) -> Result<Newton, NonFinite> {
        let mut previous_norm = f64::INFINITY;
        let mut rate: f64 = 0.0;
        // The error factor θ/(1 − θ) of the last iteration, carried over from the previous
        // stage so that a first increment can be judged before a rate is known.
        let mut factor = contraction.max(f64::EPSILON).powf(0.8);
        for iteration_count in 0..MAX_NEWTON_ITERATIONS {
            system.rhs(time, z, slope);
            statistics.rhs_evaluations += 1;
            for (((r, &b), &s), &value) in residual.iter_mut().zip(base).zip(&*slope).zip(&*z) {
                *r = b + dh * s - value;
            }
            iteration.solve(residual, increment);
            let mut sum = 0.0;
            for ((entry, &delta), &weight) in z.iter_mut().zip(&*increment).zip(weights) {
                *entry += delta;
                let scaled = delta * weight;
                sum += scaled * scaled;
            }
            let norm = (sum / z.len().max(1) as f64).sqrt();
            if !norm.is_finite() {
                // A non-finite derivative makes the increment non-finite: checked only here,
                // so that it is still reported as such (the state and the time).
                ensure_finite(slope, time)?;
                return Ok(Newton::Failed);
            }
            if iteration_count > 0 {
                rate = norm / previous_norm;
                if rate >= DIVERGENCE_RATE {
                    *contraction = 1.0;
                    return Ok(Newton::Failed);
                }
                // The error predicted after the iterations left: give up now rather than
                // spend them on an iteration that cannot converge in time.
                let left = (MAX_NEWTON_ITERATIONS - 1 - iteration_count) as i32;
                factor = rate / (1.0 - rate);
                if factor * rate.powi(left) * norm > NEWTON_TOLERANCE {
                    *contraction = 1.0;
                    return Ok(Newton::Failed);
                }
            }
            if factor * norm <= NEWTON_TOLERANCE || norm == 0.0 {
                *contraction = factor;
                let inverse = 1.0 / dh;
                for (out, (&value, &b)) in slope_out.iter_mut().zip(z.iter().zip(base)) {
                    *out = (value - b) * inverse;
                }
                return Ok(Newton::Converged { rate });
            }
            previous_norm = norm;
        }
        *contraction = 1.0;
        Ok(Newton::Failed)
    }

    /// The contraction rate a stage showed: measured where it took two increments or more,
    /// else the one implied by the error factor `θ/(1 − θ)` it was judged with (what
    /// [`Method::solve_stage`] leaves in `contraction`).
    fn judged_rate(rate: f64, contraction: f64) -> f64 {
        if rate > 0.0 {
            rate
        } else {
            contraction / (1.0 + contraction)
        }
    }

    /// A failed stage: the retry, with a fresh Jacobian at the same step if the old one may
    /// be to blame, else at half the step.
    fn failure(&mut self) -> Attempt {
        self.factorised_for = None;
        if self.jacobian_fresh {
            Attempt::Failed { factor: 0.5 }
        } else {
            self.jacobian_due = true;
            Attempt::Failed { factor: 1.0 }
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
        self.x.copy_from_slice(initial);
        system.rhs(time, &self.x, &mut self.f0);
        statistics.rhs_evaluations += 1;
        self.t_f0 = time;
        ensure_finite(&self.f0, time)?;
        let count = system.sensitivity_count();
        if count == 0 {
            self.sensitivities = None;
            return Ok(());
        }
        let n = self.x.len();
        let sensitivities = self
            .sensitivities
            .get_or_insert_with(|| Sensitivities::new(count, n, self.options.linear_solver));
        sensitivities.start(system, time, &self.x, statistics)
    }

    fn state(&self) -> &[f64] {
        &self.x
    }

    fn new_state(&self) -> &[f64] {
        &self.x_new
    }

    fn derivative(&self) -> &[f64] {
        &self.f0
    }

    fn initial_step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        room: f64,
        max_step: f64,
        statistics: &mut Statistics,
    ) -> f64 {
        hairer_initial_step(
            system,
            time,
            (&self.x, &self.f0),
            (&mut self.z2, &mut self.slope),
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
        // A lower safety factor and growth limit than for DOPRI5: the filtered estimate of a
        // lightly damped mode resolved at `hω ≈ 1` (the EMA's housing on its anchorage, rung
        // by every impact in the clearance) grows much faster than `h³` and scatters from
        // step to step, and at 0.9 and 5 a quarter of the attempts were rejected for it, each
        // a stage solve and often a factorisation lost. At 0.7 and 3 the accepted steps are
        // more, the rejections under a tenth, and the evaluations and factorisations fewer
        // (docs/performance.md).
        Controller {
            safety: 0.7,
            ..Controller::for_order(3.0, 0.2 / 3.0, 3.0)
        }
    }

    fn prepare<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        _time: f64,
        asked: f64,
        statistics: &mut Statistics,
    ) -> Result<f64, NonFinite> {
        if self.jacobian_due {
            self.jacobian.evaluate(
                system,
                self.t_f0,
                &self.x,
                // `f0` is a derived slope: the differences need the derivative itself.
                None,
                &mut statistics.rhs_evaluations,
            )?;
            statistics.jacobian_evaluations += 1;
            self.jacobian_due = false;
            self.jacobian_fresh = true;
            self.jacobian_age = 0;
            self.factorised_for = None;
        }
        Ok(asked)
    }

    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        statistics: &mut Statistics,
    ) -> Result<Attempt, NonFinite> {
        self.attempted = (t, h);
        let ratio = self.options.refactor_ratio;
        let usable = self
            .factorised_for
            .is_some_and(|h_w| h <= ratio * h_w && h_w <= ratio * h);
        if !usable {
            statistics.factorisations += 1;
            let factorised = self.iteration.factorise(&self.jacobian.matrix, D * h);
            statistics.sparse_factorisations += usize::from(self.iteration.is_sparse());
            if !factorised {
                self.factorised_for = None;
                return Ok(Attempt::Failed { factor: 0.5 });
            }
            self.factorised_for = Some(h);
        }
        let dh = D * h;
        let (relative, absolute) = (
            self.options.relative_tolerance,
            self.options.absolute_tolerance,
        );
        for (weight, &value) in self.weights.iter_mut().zip(&self.x) {
            *weight = 1.0 / (absolute + relative * value.abs());
        }

        // The trapezoidal stage to t + γh. (Zipped, not indexed, here and below: the loops
        // then vectorise, with no bounds checks.)
        let start = self.x.iter().zip(&self.f0);
        for ((base, z2), (&x, &f0)) in self.base.iter_mut().zip(&mut self.z2).zip(start) {
            *base = x + dh * f0;
            *z2 = *base + dh * f0;
        }
        let stage = Method::solve_stage(
            system,
            t + GAMMA * h,
            dh,
            (&self.weights, &self.base, &mut self.z2),
            (&mut self.residual, &mut self.increment, &mut self.slope),
            (&mut self.iteration, &mut self.contraction),
            &mut self.k2,
            statistics,
        )?;
        let rate_2 = match stage {
            Newton::Converged { rate } => rate,
            Newton::Failed => return Ok(self.failure()),
        };
        let judged_2 = Self::judged_rate(rate_2, self.contraction);

        // The BDF2 stage to t + h.
        let wh = W * h;
        let start = self.x.iter().zip(self.f0.iter().zip(&self.k2));
        for ((base, x_new), (&x, (&f0, &k2))) in
            self.base.iter_mut().zip(&mut self.x_new).zip(start)
        {
            *base = x + wh * (f0 + k2);
            *x_new = *base + dh * k2;
        }
        let stage = Method::solve_stage(
            system,
            t_end_eval,
            dh,
            (&self.weights, &self.base, &mut self.x_new),
            (&mut self.residual, &mut self.increment, &mut self.slope),
            (&mut self.iteration, &mut self.contraction),
            &mut self.k3,
            statistics,
        )?;
        let rate_3 = match stage {
            Newton::Converged { rate } => rate,
            Newton::Failed => return Ok(self.failure()),
        };
        self.stage_rates = (judged_2, Self::judged_rate(rate_3, self.contraction));
        self.last_rate = rate_2.max(rate_3);
        ensure_finite(&self.x_new, t + h)?;

        let slopes = self.f0.iter().zip(self.k2.iter().zip(&self.k3));
        for (residual, (&f0, (&k2, &k3))) in self.residual.iter_mut().zip(slopes) {
            *residual = h * (E1 * f0 + E2 * k2 + E3 * k3);
        }
        self.iteration.solve(&self.residual, &mut self.estimate);
        let (error, worst) = error_norm(
            self.estimate.iter().copied(),
            &self.x,
            &self.x_new,
            self.options.relative_tolerance,
            self.options.absolute_tolerance,
        );
        Ok(Attempt::Computed { error, worst })
    }

    fn complete<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t_end_eval: f64,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        // Stiffly accurate: the last stage's slope is the derivative at the new point.
        self.t_k3 = t_end_eval;
        if let Some(sensitivities) = &mut self.sensitivities {
            let (t, h) = self.attempted;
            let dh = D * h;
            let stages = (
                Stage {
                    time: t + GAMMA * h,
                    point: &self.z2,
                    dh,
                    rate: self.stage_rates.0,
                },
                Stage {
                    time: t_end_eval,
                    point: &self.x_new,
                    dh,
                    rate: self.stage_rates.1,
                },
            );
            let tolerances = Tolerances {
                relative: self.options.relative_tolerance,
                absolute: self.options.absolute_tolerance,
            };
            sensitivities.advance_step(
                system,
                stages,
                W * h,
                &mut self.iteration,
                tolerances,
                statistics,
            )?;
        }
        Ok(())
    }

    fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]) {
        hermite((&self.x, &self.x_new), (&self.f0, &self.k3), theta, h, out);
    }

    fn sensitivities(&self) -> Option<&[f64]> {
        self.sensitivities.as_ref().map(Sensitivities::current)
    }

    fn new_sensitivities(&self) -> Option<&[f64]> {
        self.sensitivities.as_ref().map(Sensitivities::new_point)
    }

    fn interpolate_sensitivities(&self, theta: f64, h: f64, out: &mut [f64]) -> bool {
        match &self.sensitivities {
            Some(sensitivities) => {
                sensitivities.interpolate(theta, h, out);
                true
            }
            None => false,
        }
    }

    fn advance(&mut self) {
        std::mem::swap(&mut self.x, &mut self.x_new);
        std::mem::swap(&mut self.f0, &mut self.k3);
        self.t_f0 = self.t_k3;
        if let Some(sensitivities) = &mut self.sensitivities {
            sensitivities.advance();
        }
    }

    fn switched<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        crossed: &[(usize, f64)],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let start = self.attempted.0;
        match &mut self.sensitivities {
            Some(sensitivities) => sensitivities.jump(
                system,
                (start, &self.x),
                (time.min(self.t_k3), &self.x_new),
                crossed,
                statistics,
            ),
            None => Ok(()),
        }
    }

    fn regime_changed(&mut self) {
        if !self.jacobian_fresh || self.jacobian_age > 0 {
            self.jacobian_due = true;
        }
    }

    fn restart<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        system.rhs(time, &self.x, &mut self.f0);
        statistics.rhs_evaluations += 1;
        self.t_f0 = time;
        ensure_finite(&self.f0, time)?;
        match &mut self.sensitivities {
            Some(sensitivities) => sensitivities.slopes_at(system, time, &self.x, statistics),
            None => Ok(()),
        }
    }

    fn accepted(&mut self, _time: f64, _step: f64, _error: f64, next: f64) -> f64 {
        self.jacobian_age += 1;
        self.jacobian_fresh = false;
        if self.last_rate > SLOW_RATE || self.jacobian_age >= self.options.jacobian_max_age {
            self.jacobian_due = true;
        }
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tableau_has_order_two_and_its_embedded_weights_order_three() {
        let nodes = [0.0, GAMMA, 1.0];
        let a = [[0.0, 0.0, 0.0], [D, D, 0.0], [W, W, D]];
        let b = [W, W, D];
        let b_hat = [(1.0 - W) / 3.0, (3.0 * W + 1.0) / 3.0, D / 3.0];
        let close = |x: f64, y: f64| (x - y).abs() < 1e-15;
        for (row, &c) in a.iter().zip(&nodes) {
            assert!(close(row.iter().sum(), c));
        }
        // Stiffly accurate.
        assert_eq!(a[2], b);
        let dot = |w: &[f64; 3], v: &dyn Fn(usize) -> f64| (0..3).map(|i| w[i] * v(i)).sum();
        let ac = |i: usize| (0..3).map(|j| a[i][j] * nodes[j]).sum::<f64>();
        for w in [&b, &b_hat] {
            assert!(close(dot(w, &|_| 1.0), 1.0));
            assert!(close(dot(w, &|i| nodes[i]), 0.5));
        }
        // Order 3 of the embedded weights only: the main weights miss Σbc² = 1/3.
        assert!(close(dot(&b_hat, &|i| nodes[i] * nodes[i]), 1.0 / 3.0));
        assert!(close(dot(&b_hat, &ac), 1.0 / 6.0));
        assert!((dot(&b, &|i| nodes[i] * nodes[i]) - 1.0 / 3.0).abs() > 1e-3);
        for (e, (bi, bh)) in [E1, E2, E3].iter().zip(b.iter().zip(&b_hat)) {
            assert!(close(*e, bi - bh));
        }
    }

    /// The stability function R(z) of the tableau, from the stage equations of `y' = λy`.
    fn stability(z: (f64, f64)) -> f64 {
        use std::ops::{Add, Div, Mul, Sub};
        #[derive(Clone, Copy)]
        struct C(f64, f64);
        impl Add for C {
            type Output = C;
            fn add(self, o: C) -> C {
                C(self.0 + o.0, self.1 + o.1)
            }
        }
        impl Sub for C {
            type Output = C;
            fn sub(self, o: C) -> C {
                C(self.0 - o.0, self.1 - o.1)
            }
        }
        impl Mul for C {
            type Output = C;
            fn mul(self, o: C) -> C {
                C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
            }
        }
        impl Div for C {
            type Output = C;
            fn div(self, o: C) -> C {
                let norm = o.0 * o.0 + o.1 * o.1;
                C(
                    (self.0 * o.0 + self.1 * o.1) / norm,
                    (self.1 * o.0 - self.0 * o.1) / norm,
                )
            }
        }
        let z = C(z.0, z.1);
        let one = C(1.0, 0.0);
        let d = C(D, 0.0);
        let w = C(W, 0.0);
        // Y2 = 1 + d z (1 + Y2); Y3 = 1 + z (w + w Y2 + d Y3).
        let y2 = (one + d * z) / (one - d * z);
        let y3 = (one + z * w * (one + y2)) / (one - d * z);
        (y3.0 * y3.0 + y3.1 * y3.1).sqrt()
    }

    #[test]
    fn the_method_is_l_stable() {
        assert!(stability((-1e8, 0.0)) < 1e-7);
        assert!((stability((-0.01, 0.0)) - (-0.01f64).exp()).abs() < 1e-6);
        for decade in -20..=60 {
            let radius = 10f64.powf(f64::from(decade) / 10.0);
            for degrees in (90..=270).step_by(5) {
                let (sin, cos) = f64::from(degrees).to_radians().sin_cos();
                let r = stability((radius * cos, radius * sin));
                assert!(r <= 1.0 + 1e-12, "|R| = {r} at {radius}∠{degrees}°");
            }
        }
    }
}
