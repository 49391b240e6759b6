//! Forward sensitivities carried alongside the state by TR-BDF2 (staggered, as CVODES's
//! staggered corrector).
//!
//! A system that states parameters ([`OdeSystem::sensitivity_count`]) gives the right-hand
//! sides of their sensitivity equations `dsⱼ/dt = ∂f/∂x·sⱼ + ∂f/∂pⱼ`, all parameters in one
//! call ([`OdeSystem::sensitivity_rhs`]; a declared model evaluates them exactly, by dual
//! numbers). Once the state's step is accepted, each `sⱼ` is advanced over the same step by
//! the same tableau, whose stage equations are linear in `sⱼ`:
//!
//! ```text
//! S₂ = sₙ + d·h·(G₁ + G₂),            G₂ = g(t + γh, z₂, S₂)
//! S₃ = sₙ + w·h·(G₁ + G₂) + d·h·G₃,   G₃ = g(t + h, xₙ₊₁, S₃)
//! ```
//!
//! each solved by the state's simplified Newton iteration with its matrix `W`, which
//! contracts on it as it did on the state: a first increment is judged with the state's
//! contraction rate on that stage, as the state's own is. A stage whose iteration stalls
//! (the Jacobian in `W` is old, or `W` was factorised for another step) is solved exactly
//! instead, with `I − d·h·J` at the stage point, `J` evaluated there. The slopes are taken
//! from the stage equations, as the state's are. Dense output: the cubic Hermite interpolant
//! through `sₙ`, `G₁`, `sₙ₊₁`, `G₃`.
//!
//! Where the right-hand side jumps across a switching function `g` (a contact's damper
//! engaging), the crossing's time `τ` moves with the parameters, `dτ/dpⱼ = −g'·sⱼ/(g'·f⁻)`
//! (`g' = ∂g/∂x`), and each sensitivity jumps there by `(f⁺ − f⁻)·g'·sⱼ/(g'·f⁻)`. The short
//! step that crosses it (the loop ends a step just before a predicted crossing and crosses in
//! a sliver) is taken again for the sensitivities in three pieces: to `τ` (where `g`, linear
//! between the step's ends, changes sign) on the slopes at its start, the jump with `f⁻` at
//! its start and `f⁺` at its end, and on to its end on the slopes there, each evaluated on its
//! own side: exact for piecewise constant slopes, and within the sliver's length times their
//! change otherwise.
//!
//! The sensitivities' errors do not enter the step control: the steps, and so the state, are
//! those of the same run without them, to the bit. Their accuracy is that of the method on
//! the linear sensitivity equation along the state's steps.

use super::dense::{IterationMatrix, JacobianWork};
use super::trbdf2_tableau::D;
use super::{LinearSolver, NonFinite, Statistics, ensure_finite};
use crate::system::OdeSystem;

/// Simplified Newton iterations on one sensitivity stage before the exact solve takes over.
const MAX_ITERATIONS: usize = 6;
/// A stage is solved once its estimated iteration error is below this, in its error norm:
/// the state's Newton tolerance (see [`super::trbdf2`]), so that each sensitivity is solved
/// as closely as the state it follows.
const TOLERANCE: f64 = 0.3;
/// A contraction rate above this hands the stage to the exact solve: the iterations left
/// would cost more than the exact Jacobian and its factorisation.
const SLOW_RATE: f64 = 0.5;

/// Where a parameter's stage iteration stands.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Progress {
    /// Iterating, with the last increment's norm and the contraction rate judged so far.
    Iterating {
        previous: f64,
        rate: f64,
    },
    Converged,
    /// Too slow: to be solved exactly.
    Stalled,
}

/// The sensitivities of a TR-BDF2 run and their work buffers, every vector `count·n`,
/// parameter by parameter.
#[derive(Debug, Clone)]
pub(super) struct Sensitivities {
    count: usize,
    n: usize,
    /// At the start of the step, and their slopes there.
    s: Vec<f64>,
    g0: Vec<f64>,
    /// The trapezoidal stage's slopes, and where the last step's were taken (`None` after a
    /// start or a restart, where the slopes jumped): the history the stage-2 predictor
    /// extrapolates from.
    g2: Vec<f64>,
    g2_lag: Option<f64>,
    /// At the new point (the stage iterate while a stage is solved), and their slopes.
    s_new: Vec<f64>,
    g3: Vec<f64>,
    /// The stage's base, the system's right-hand sides at the iterate, the error weights
    /// `1/(atol + rtol·|sⱼ|)` from the step's start, zeros.
    base: Vec<f64>,
    slope: Vec<f64>,
    weights: Vec<f64>,
    zeros: Vec<f64>,
    /// Every parameter's residual and increment.
    residual: Vec<f64>,
    increment: Vec<f64>,
    progress: Vec<Progress>,
    /// The exact Jacobian at a stage point and `I − d·h·J` factorised, for the stages the
    /// state's `W` does not solve.
    jacobian: JacobianWork,
    exact: IterationMatrix,
    /// A switching function's gradient, and the derivatives on either side of its crossing,
    /// for the jumps.
    gradient: Vec<f64>,
    before: Vec<f64>,
    after: Vec<f64>,
}

/// One stage of every parameter: where it is evaluated, its factor `d·h`, and the
/// contraction rate the state's Newton iteration showed on it with the same `W`.
#[derive(Clone, Copy)]
pub(super) struct Stage<'a> {
    pub(super) time: f64,
    pub(super) point: &'a [f64],
    pub(super) dh: f64,
    pub(super) rate: f64,
}

/// A time and the state there.
pub(super) type Point<'a> = (f64, &'a [f64]);

/// The tolerances the sensitivities' norm uses.
#[derive(Clone, Copy)]
pub(super) struct Tolerances {
    pub(super) relative: f64,
    pub(super) absolute: f64,
}

impl Sensitivities {
    /// Zero sensitivities of `count` parameters of a system of `n` states.
    pub(super) fn new(count: usize, n: usize, linear_solver: LinearSolver) -> Self {
        let all = vec![0.0; count * n];
        Self {
            count,
            n,
            s: all.clone(),
            g0: all.clone(),
            g2: all.clone(),
            g2_lag: None,
            s_new: all.clone(),
            g3: all.clone(),
            base: all.clone(),
            slope: all.clone(),
            weights: all.clone(),
            residual: all.clone(),
            increment: all.clone(),
            zeros: all,
            progress: vec![Progress::Converged; count],
            jacobian: JacobianWork::new(n, None),
            exact: IterationMatrix::new(n, linear_solver),
            gradient: vec![0.0; n],
            before: vec![0.0; n],
            after: vec![0.0; n],
        }
    }

    /// The sensitivities at the start of the current step.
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
        self.g2_lag = None;
        rhs(system, time, state, &self.s, &mut self.g0, statistics)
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
        for (weight, &value) in self.weights.iter_mut().zip(&self.s) {
            *weight = 1.0 / (tolerances.absolute + tolerances.relative * value.abs());
        }
        // Each stage starts from its slope extrapolated linearly from the two latest (the
        // last step's trapezoidal stage and the start for the trapezoidal stage, the start and
        // that stage for the BDF2 stage): one increment then meets the tolerance where the
        // previous slope alone, an error of O(h²), would take two.
        let dh = two.dh;
        let h = two.dh / D;
        let t = three.time - h;
        let lead = match self.g2_lag {
            Some(lag) if lag > 0.0 => (two.time - t) / lag,
            _ => 0.0,
        };
        for ((((base, z), &s), &g0), &g2) in self
            .base
            .iter_mut()
            .zip(&mut self.s_new)
            .zip(&self.s)
            .zip(&self.g0)
            .zip(&self.g2)
        {
            *base = s + dh * g0;
            *z = *base + dh * (g0 + lead * (g0 - g2));
        }
        self.solve_stage(system, two, iteration, statistics)?;
        std::mem::swap(&mut self.g2, &mut self.slope);
        self.g2_lag = Some(three.time - two.time);
        let dh = three.dh;
        let lead = (three.time - two.time) / (two.time - t);
        for ((((base, z), &s), &g0), &g2) in self
            .base
            .iter_mut()
            .zip(&mut self.s_new)
            .zip(&self.s)
            .zip(&self.g0)
            .zip(&self.g2)
        {
            *base = s + w_h * (g0 + g2);
            *z = *base + dh * (g2 + lead * (g2 - g0));
        }
        self.solve_stage(system, three, iteration, statistics)?;
        std::mem::swap(&mut self.g3, &mut self.slope);
        ensure_finite(&self.s_new, three.time).map_err(|bad| NonFinite {
            index: bad.index % self.n.max(1),
            ..bad
        })
    }

    /// Solves `z = base + d·h·g(stage, z)` for every parameter's `z` (in `s_new`, holding its
    /// start value), leaving the slopes `(z − base)/(d·h)` in `slope`.
    fn solve_stage<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        stage: Stage<'_>,
        iteration: &mut IterationMatrix,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let n = self.n;
        let Stage {
            time,
            point,
            dh,
            rate,
        } = stage;
        self.progress.fill(Progress::Iterating {
            previous: f64::INFINITY,
            rate: rate.clamp(1e-3, SLOW_RATE),
        });
        for count in 0..MAX_ITERATIONS {
            rhs(
                system,
                time,
                point,
                &self.s_new,
                &mut self.slope,
                statistics,
            )?;
            for (((r, &b), &g), &value) in self
                .residual
                .iter_mut()
                .zip(&self.base)
                .zip(&self.slope)
                .zip(&self.s_new)
            {
                *r = b + dh * g - value;
            }
            iteration.solve_many(&self.residual, &mut self.increment);
            let mut iterating = false;
            for j in 0..self.count {
                let Progress::Iterating { previous, rate } = self.progress[j] else {
                    continue;
                };
                let range = j * n..(j + 1) * n;
                let mut sum = 0.0;
                for ((entry, &delta), &weight) in self.s_new[range.clone()]
                    .iter_mut()
                    .zip(&self.increment[range.clone()])
                    .zip(&self.weights[range])
                {
                    *entry += delta;
                    let scaled = delta * weight;
                    sum += scaled * scaled;
                }
                let norm = (sum / n.max(1) as f64).sqrt();
                // The error after an increment is θ/(1 − θ) of it, θ the contraction rate:
                // the state's at first, then the one measured here.
                let theta = if count > 0 { norm / previous } else { rate };
                self.progress[j] = if !norm.is_finite() || theta > SLOW_RATE {
                    Progress::Stalled
                } else if theta / (1.0 - theta) * norm <= TOLERANCE || norm == 0.0 {
                    Progress::Converged
                } else {
                    iterating = true;
                    Progress::Iterating {
                        previous: norm,
                        rate: theta,
                    }
                };
            }
            if !iterating {
                break;
            }
        }
        if self.progress.iter().any(|p| *p != Progress::Converged) {
            self.solve_exactly(system, stage, statistics)?;
        }
        let inverse = 1.0 / dh;
        for ((out, &value), &b) in self.slope.iter_mut().zip(&self.s_new).zip(&self.base) {
            *out = (value - b) * inverse;
        }
        Ok(())
    }

    /// The stage's linear equation `(I − d·h·J)·z = base + d·h·∂f/∂pⱼ` solved directly for
    /// every parameter not converged, `J` the exact Jacobian at the stage point (evaluated
    /// and factorised once for all).
    fn solve_exactly<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        stage: Stage<'_>,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let n = self.n;
        let Stage {
            time, point, dh, ..
        } = stage;
        self.jacobian
            .evaluate(system, time, point, None, &mut statistics.rhs_evaluations)?;
        statistics.jacobian_evaluations += 1;
        statistics.sensitivity_factorisations += 1;
        if !self.exact.factorise(&self.jacobian.matrix, dh) {
            return Err(NonFinite { index: 0, time });
        }
        // g(z = 0) is ∂f/∂pⱼ alone.
        rhs(
            system,
            time,
            point,
            &self.zeros,
            &mut self.slope,
            statistics,
        )?;
        for j in 0..self.count {
            if self.progress[j] == Progress::Converged {
                continue;
            }
            let range = j * n..(j + 1) * n;
            let residual = &mut self.residual[range.clone()];
            for ((r, &b), &g) in residual
                .iter_mut()
                .zip(&self.base[range.clone()])
                .zip(&self.slope[range.clone()])
            {
                *r = b + dh * g;
            }
            let z = &mut self.s_new[range];
            self.exact.solve(residual, z);
            ensure_finite(z, time)?;
        }
        Ok(())
    }

    /// Takes the step just completed, from `start` to `end` (each a time and a state), across
    /// the switching functions `crossed` (each with the fraction of the step at which it
    /// changed sign, in order; see the module documentation), and the new point's slopes
    /// after it. The derivatives and slopes on either side are evaluated at the step's ends,
    /// each on its own side: an implicit stage's slope at a flank may be the other side's.
    pub(super) fn jump<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        (t_start, x_start): Point<'_>,
        (t_end, x_end): Point<'_>,
        crossed: &[(usize, f64)],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let n = self.n;
        let h = t_end - t_start;
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        system.rhs(t_start, x_start, &mut self.before);
        system.rhs(t_end, x_end, &mut self.after);
        statistics.rhs_evaluations += 2;
        ensure_finite(&self.before, t_start)?;
        ensure_finite(&self.after, t_end)?;
        // From the start to the first crossing on the old side's slopes: sⱼ(τ⁻).
        rhs(
            system,
            t_start,
            x_start,
            &self.s,
            &mut self.slope,
            statistics,
        )?;
        let first = crossed.first().map_or(1.0, |c| c.1);
        for ((entry, &s), &g) in self.s_new.iter_mut().zip(&self.s).zip(&self.slope) {
            *entry = s + first * h * g;
        }
        for &(k, _) in crossed {
            if !system.switching_gradient(t_end, x_end, k, &mut self.gradient) {
                return Err(NonFinite {
                    index: 0,
                    time: t_end,
                });
            }
            // ∂g/∂x·f⁻: the rate at which the trajectory meets the surface. Zero only where it
            // grazes it, where the crossing's time has no first-order dependence to carry.
            let rate = dot(&self.gradient, &self.before);
            if !(rate.is_finite() && rate != 0.0) {
                continue;
            }
            for j in 0..self.count {
                let range = j * n..(j + 1) * n;
                // −dτ/dpⱼ: how much earlier the crossing comes per unit of pⱼ.
                let earlier = dot(&self.gradient, &self.s_new[range.clone()]) / rate;
                for ((entry, &b), &a) in self.s_new[range]
                    .iter_mut()
                    .zip(&self.before)
                    .zip(&self.after)
                {
                    *entry += (a - b) * earlier;
                }
            }
        }
        // From the last crossing to the end on the new side's slopes.
        rhs(
            system,
            t_end,
            x_end,
            &self.s_new,
            &mut self.slope,
            statistics,
        )?;
        let last = crossed.last().map_or(1.0, |c| c.1);
        for (entry, &g) in self.s_new.iter_mut().zip(&self.slope) {
            *entry += (1.0 - last) * h * g;
        }
        rhs(system, t_end, x_end, &self.s_new, &mut self.g3, statistics)?;
        ensure_finite(&self.s_new, t_end).map_err(|bad| NonFinite {
            index: bad.index % n.max(1),
            ..bad
        })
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

/// Every parameter's `gⱼ = ∂f/∂x·sⱼ + ∂f/∂pⱼ` at `(time, state)` from the system, counted
/// per parameter; a system that does not give them is a non-finite sensitivity (a
/// non-finite value carries into the stage's result, which is checked).
fn rhs<S: OdeSystem + ?Sized>(
    system: &S,
    time: f64,
    state: &[f64],
    directions: &[f64],
    out: &mut [f64],
    statistics: &mut Statistics,
) -> Result<(), NonFinite> {
    statistics.sensitivity_evaluations += system.sensitivity_count();
    if system.sensitivity_rhs(time, state, directions, out) {
        Ok(())
    } else {
        Err(NonFinite { index: 0, time })
    }
}
