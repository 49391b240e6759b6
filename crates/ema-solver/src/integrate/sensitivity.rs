//! Forward sensitivities carried alongside the state by TR-BDF2 (staggered, as CVODES's
//! staggered corrector).
//!
//! A system that states parameters ([`OdeSystem::sensitivity_count`]) gives, for each, the
//! right-hand side of its sensitivity equation `dsⱼ/dt = ∂f/∂x·sⱼ + ∂f/∂pⱼ`
//! ([`OdeSystem::sensitivity_rhs`], one dual-number pass in a declared model). Once the state's
//! step is accepted, each `sⱼ` is advanced over the same step by the same tableau, whose
//! stage equations are linear in `sⱼ`:
//!
//! ```text
//! S₂ = sₙ + d·h·(G₁ + G₂),            G₂ = g(t + γh, z₂, S₂)
//! S₃ = sₙ + w·h·(G₁ + G₂) + d·h·G₃,   G₃ = g(t + h, xₙ₊₁, S₃)
//! ```
//!
//! each solved by the state's simplified Newton iteration with its matrix `W`, which converges
//! as fast as the state's did; an iteration that stalls (the Jacobian in `W` is old, or `W`
//! was factorised for another step) is replaced by the exact solve with `I − d·h·J` at the
//! stage point, `J` evaluated there. The slopes are taken from the stage equations, as the
//! state's are. Dense output: the cubic Hermite interpolant through `sₙ`, `G₁`, `sₙ₊₁`, `G₃`.
//!
//! The sensitivities' errors do not enter the step control: the steps, and so the state, are
//! those of the same run without them, to the bit. Their accuracy is that of the method on
//! the linear sensitivity equation along the state's steps.

use super::dense::{IterationMatrix, JacobianWork};
use super::{LinearSolver, NonFinite, Statistics, ensure_finite};
use crate::system::OdeSystem;

/// Simplified Newton iterations on one sensitivity stage before the exact solve takes over.
const MAX_ITERATIONS: usize = 4;
/// A stage is solved once its increment is below this, in its error norm: the sensitivities
/// are not error-controlled, so their iteration error is kept well under the tolerance.
const TOLERANCE: f64 = 1e-2;
/// A contraction rate above this hands the stage to the exact solve.
const SLOW_RATE: f64 = 0.3;

/// The sensitivities of a TR-BDF2 run and their work buffers.
#[derive(Debug, Clone)]
pub(super) struct Sensitivities {
    count: usize,
    n: usize,
    /// At the start of the step, parameter by parameter (`count·n`), and their slopes there.
    s: Vec<f64>,
    g0: Vec<f64>,
    /// The trapezoidal stage's slopes, per parameter.
    g2: Vec<f64>,
    /// At the new point, and their slopes.
    s_new: Vec<f64>,
    g3: Vec<f64>,
    base: Vec<f64>,
    residual: Vec<f64>,
    increment: Vec<f64>,
    slope: Vec<f64>,
    zeros: Vec<f64>,
    /// The exact Jacobian at a stage point and `I − d·h·J` factorised, for the stages the
    /// state's `W` does not solve.
    jacobian: JacobianWork,
    exact: IterationMatrix,
    exact_ready: bool,
}

/// One stage of every parameter: where it is evaluated, and its factor `d·h`.
#[derive(Clone, Copy)]
pub(super) struct Stage<'a> {
    pub(super) time: f64,
    pub(super) point: &'a [f64],
    pub(super) dh: f64,
}

/// The tolerances the sensitivities' norm uses.
#[derive(Clone, Copy)]
pub(super) struct Tolerances {
    pub(super) relative: f64,
    pub(super) absolute: f64,
}

impl Sensitivities {
    /// Zero sensitivities of `count` parameters of a system of `n` states.
    pub(super) fn new(count: usize, n: usize, linear_solver: LinearSolver) -> Self {
        let zeros = vec![0.0; count * n];
        let one = vec![0.0; n];
        Self {
            count,
            n,
            s: zeros.clone(),
            g0: zeros.clone(),
            g2: zeros.clone(),
            s_new: zeros.clone(),
            g3: zeros,
            base: one.clone(),
            residual: one.clone(),
            increment: one.clone(),
            slope: one.clone(),
            zeros: one,
            jacobian: JacobianWork::new(n, None),
            exact: IterationMatrix::new(n, linear_solver),
            exact_ready: false,
        }
    }

    /// The sensitivities at the start of the current step (`count·n`, parameter by parameter).
    pub(super) fn current(&self) -> &[f64] {
        &self.s
    }

    /// The sensitivities at the end of the step just completed.
    pub(super) fn new_point(&self) -> &[f64] {
        &self.s_new
    }

    /// Resets them to zero at `(time, state)`: the start of a run from a state that does not
    /// depend on the parameters.
    pub(super) fn start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        state: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        self.s.fill(0.0);
        self.slopes_at(system, time, state, statistics)
    }

    /// Re-evaluates their slopes at `(time, state)` (just after a breakpoint).
    pub(super) fn slopes_at<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        state: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let n = self.n;
        for j in 0..self.count {
            let (s, g) = (
                &self.s[j * n..(j + 1) * n],
                &mut self.g0[j * n..(j + 1) * n],
            );
            rhs(system, time, state, s, j, g, statistics)?;
        }
        Ok(())
    }

    /// Advances every parameter's sensitivity over the step just accepted: the trapezoidal
    /// stage `two` at the state's stage `z₂`, then the BDF2 stage `three` at the new point;
    /// `w_h` is `w·h`. `iteration` is the state's `W`.
    pub(super) fn advance_step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        (two, three): (Stage<'_>, Stage<'_>),
        w_h: f64,
        iteration: &mut IterationMatrix,
        tolerances: Tolerances,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let n = self.n;
        self.exact_ready = false;
        for j in 0..self.count {
            let range = j * n..(j + 1) * n;
            for ((base, z), (&s, &g0)) in self
                .base
                .iter_mut()
                .zip(&mut self.s_new[range.clone()])
                .zip(self.s[range.clone()].iter().zip(&self.g0[range.clone()]))
            {
                *base = s + two.dh * g0;
                *z = *base + two.dh * g0;
            }
            self.solve_stage(system, two, j, iteration, tolerances, statistics)?;
            self.g2[range.clone()].copy_from_slice(&self.slope);
        }
        self.exact_ready = false;
        for j in 0..self.count {
            let range = j * n..(j + 1) * n;
            for ((base, z), ((&s, &g0), &g2)) in self
                .base
                .iter_mut()
                .zip(&mut self.s_new[range.clone()])
                .zip(
                    self.s[range.clone()]
                        .iter()
                        .zip(&self.g0[range.clone()])
                        .zip(&self.g2[range.clone()]),
                )
            {
                *base = s + w_h * (g0 + g2);
                *z = *base + three.dh * g2;
            }
            self.solve_stage(system, three, j, iteration, tolerances, statistics)?;
            self.g3[range.clone()].copy_from_slice(&self.slope);
            ensure_finite(&self.s_new[range], three.time)?;
        }
        Ok(())
    }

    /// Solves `z = base + d·h·g(stage, z)` for parameter `j`'s `z` (in `s_new`, holding its
    /// start value), leaving the slope `(z − base)/(d·h)` in `slope`.
    fn solve_stage<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        stage: Stage<'_>,
        j: usize,
        iteration: &mut IterationMatrix,
        tolerances: Tolerances,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let n = self.n;
        let Stage { time, point, dh } = stage;
        let mut previous = f64::INFINITY;
        let mut converged = false;
        for _ in 0..MAX_ITERATIONS {
            let z = &self.s_new[j * n..(j + 1) * n];
            rhs(system, time, point, z, j, &mut self.slope, statistics)?;
            for (((r, &b), &g), &value) in self
                .residual
                .iter_mut()
                .zip(&self.base)
                .zip(&self.slope)
                .zip(z)
            {
                *r = b + dh * g - value;
            }
            iteration.solve(&self.residual, &mut self.increment);
            let z = &mut self.s_new[j * n..(j + 1) * n];
            let mut sum = 0.0;
            for (entry, &delta) in z.iter_mut().zip(&self.increment) {
                *entry += delta;
                let scaled = delta / (tolerances.absolute + tolerances.relative * entry.abs());
                sum += scaled * scaled;
            }
            let norm = (sum / n.max(1) as f64).sqrt();
            if !norm.is_finite() {
                break;
            }
            if norm <= TOLERANCE {
                converged = true;
                break;
            }
            if norm > SLOW_RATE * previous {
                break;
            }
            previous = norm;
        }
        if !converged {
            self.solve_exactly(system, stage, j, statistics)?;
        }
        let inverse = 1.0 / dh;
        let z = &self.s_new[j * n..(j + 1) * n];
        for (out, (&value, &b)) in self.slope.iter_mut().zip(z.iter().zip(&self.base)) {
            *out = (value - b) * inverse;
        }
        Ok(())
    }

    /// The stage's linear equation `(I − d·h·J)·z = base + d·h·∂f/∂pⱼ` solved directly, `J`
    /// the exact Jacobian at the stage point (evaluated and factorised once per stage for
    /// every parameter).
    fn solve_exactly<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        stage: Stage<'_>,
        j: usize,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let n = self.n;
        let Stage { time, point, dh } = stage;
        if !self.exact_ready {
            self.jacobian
                .evaluate(system, time, point, None, &mut statistics.rhs_evaluations)?;
            statistics.jacobian_evaluations += 1;
            statistics.sensitivity_factorisations += 1;
            if !self.exact.factorise(&self.jacobian.matrix, dh) {
                return Err(NonFinite { index: 0, time });
            }
            self.exact_ready = true;
        }
        // g(z = 0) is ∂f/∂pⱼ alone.
        rhs(
            system,
            time,
            point,
            &self.zeros,
            j,
            &mut self.slope,
            statistics,
        )?;
        for ((r, &b), &g) in self.residual.iter_mut().zip(&self.base).zip(&self.slope) {
            *r = b + dh * g;
        }
        let z = &mut self.s_new[j * n..(j + 1) * n];
        self.exact.solve(&self.residual, z);
        ensure_finite(z, time)
    }

    /// Makes the new point's sensitivities and slopes the current ones.
    pub(super) fn advance(&mut self) {
        std::mem::swap(&mut self.s, &mut self.s_new);
        std::mem::swap(&mut self.g0, &mut self.g3);
    }

    /// The dense output at `t + theta·h` of the step just completed, every parameter.
    pub(super) fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]) {
        super::driver::hermite((&self.s, &self.s_new), (&self.g0, &self.g3), theta, h, out);
    }
}

/// `g = ∂f/∂x·s + ∂f/∂pⱼ` at `(time, state)` from the system, counted; a system that does
/// not give it, or gives a non-finite value, is a non-finite sensitivity.
fn rhs<S: OdeSystem + ?Sized>(
    system: &S,
    time: f64,
    state: &[f64],
    direction: &[f64],
    parameter: usize,
    out: &mut [f64],
    statistics: &mut Statistics,
) -> Result<(), NonFinite> {
    statistics.sensitivity_evaluations += 1;
    if !system.sensitivity_rhs(time, state, direction, parameter, out) {
        return Err(NonFinite { index: 0, time });
    }
    ensure_finite(out, time)
}
