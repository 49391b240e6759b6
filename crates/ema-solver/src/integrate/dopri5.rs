//! Dormand–Prince 5(4): the explicit Runge–Kutta pair of J. R. Dormand and P. J. Prince (1980),
//! with the coefficients, the error estimate, the step-size controller and the dense output of
//! E. Hairer's code DOPRI5 (Hairer, Nørsett & Wanner, "Solving Ordinary Differential Equations
//! I", 2nd ed., section II.4–II.6).
//!
//! * Tableau: seven stages with nodes 0, 1/5, 3/10, 4/5, 8/9, 1, 1. The step is advanced with the
//!   fifth-order weights (local extrapolation). The seventh stage is the derivative at the new
//!   point (FSAL, "first same as last"), so an accepted step costs six evaluations of the
//!   right-hand side and a rejected one six as well.
//! * Error estimate: the difference between the fifth- and the embedded fourth-order solutions,
//!   measured as the root mean square of `err_i / (atol + rtol·max(|x_i|, |x_new_i|))`; the step
//!   is accepted when that norm is at most 1.
//! * Step-size control: the PI controller of Gustafsson as used in DOPRI5,
//!   `h_new = h · 0.9 · err^(−α) · err_old^β` with β = 0.04, α = 0.2 − 0.75·β, the factor kept
//!   within [0.2, 10], and no growth on the step right after a rejection. A rejected step is
//!   retried with the plain (I) controller.
//! * Initial step: Hairer's estimate from the size of the state, of its derivative and of a
//!   finite-difference second derivative (one extra evaluation), unless given.
//! * Dense output: Hairer's fourth-order continuous extension, built from the stages of the
//!   accepted step at no extra evaluation; it supplies every sample between step ends.
//! * Breakpoints: the step is shortened to land exactly on each; the stages at the end of that
//!   step are evaluated just before it, and the derivative is evaluated afresh just after it,
//!   so no stage straddles the jump of the right-hand side.

use super::driver::{AdaptiveOptions, AdaptiveStepper, Attempt, Controller, Limits, StepMethod};
use super::{
    Integrator, NonFinite, SolverError, Start, Statistics, ensure_finite, hairer_initial_step,
};
use crate::system::OdeSystem;
use wide::f64x4;

// Nodes.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

// Coupling coefficients.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// Fifth-order weights (also the seventh row of the tableau: FSAL); b2 = b7 = 0.
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;

// Fifth- minus fourth-order weights: the error estimate; e2 = 0.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Hairer's dense-output coefficients; d2 = 0.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// PI controller. Hairer's DOPRI5 uses β = 0.04 and suggests larger values, up to about 0.1,
// where the step is held at the edge of the stability region: on the EMA's step (held there by
// the nut's mode) 0.08 cut the rejected steps from 1 485 to 382 and the evaluations by 16 %,
// and by 12–13 % at rtol 3e-4 and 1e-4 (docs/performance.md).
const BETA: f64 = 0.08;
const ALPHA: f64 = 0.2 - 0.75 * BETA;
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;

/// The adaptive Dormand–Prince 5(4) method with PI step-size control and dense output.
#[derive(Debug, Clone)]
pub struct DormandPrince {
    options: AdaptiveOptions,
}

impl DormandPrince {
    /// Checks `options` and builds the method.
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] naming the first option out of range.
    pub fn new(options: AdaptiveOptions) -> Result<Self, SolverError> {
        options.validate()?;
        Ok(Self { options })
    }

    /// The options the method was built with.
    pub fn options(&self) -> &AdaptiveOptions {
        &self.options
    }
}

/// The buffers of one solve, allocated once before the step loop: each a vector of blocks
/// of four states, the last block padded with zeros, so that the stage sums run over whole
/// SIMD vectors with no remainder loop and no bounds check (each entry sees the same
/// operations in the same order as one at a time, so the results are the same to the bit).
/// The system sees the first `n` entries ([`states`]).
struct Work {
    /// Number of states.
    n: usize,
    /// State at the start of the step.
    x: Vec<f64x4>,
    /// State at the end of the step (fifth order).
    x_new: Vec<f64x4>,
    k1: Vec<f64x4>,
    k2: Vec<f64x4>,
    k3: Vec<f64x4>,
    k4: Vec<f64x4>,
    k5: Vec<f64x4>,
    k6: Vec<f64x4>,
    /// Derivative at the end of the step: the next step's `k1`.
    k7: Vec<f64x4>,
    /// Argument of the stage being evaluated.
    stage: Vec<f64x4>,
}

/// The first `n` entries of a vector of blocks.
fn states(blocks: &[f64x4], n: usize) -> &[f64] {
    let entries: &[f64] = bytemuck::cast_slice(blocks);
    &entries[..n.min(entries.len())]
}

/// As [`states`], to write.
fn states_mut(blocks: &mut [f64x4], n: usize) -> &mut [f64] {
    let entries: &mut [f64] = bytemuck::cast_slice_mut(blocks);
    let n = n.min(entries.len());
    &mut entries[..n]
}

/// Outcome of one trial step: its weighted error norm and the component that dominates it.
struct Trial {
    error: f64,
    worst: usize,
}

impl Work {
    fn new(initial: &[f64]) -> Self {
        let n = initial.len();
        let zeros = vec![f64x4::ZERO; n.div_ceil(4)];
        let mut x = zeros.clone();
        states_mut(&mut x, n).copy_from_slice(initial);
        Self {
            n,
            x,
            x_new: zeros.clone(),
            k1: zeros.clone(),
            k2: zeros.clone(),
            k3: zeros.clone(),
            k4: zeros.clone(),
            k5: zeros.clone(),
            k6: zeros.clone(),
            k7: zeros.clone(),
            stage: zeros,
        }
    }

    /// Computes stages 2–7 of a step of size `h` from `t` (with `k1` already the derivative at
    /// `(t, x)`), the new state and the error estimate. The stages with node 1 are evaluated at
    /// `t_end_eval`, which is the step end or, when that is a breakpoint, just before it.
    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        options: &AdaptiveOptions,
        evaluations: &mut usize,
    ) -> Result<Trial, NonFinite> {
        let Self {
            n,
            x,
            x_new,
            k1,
            k2,
            k3,
            k4,
            k5,
            k6,
            k7,
            stage,
        } = self;
        let n = *n;
        let (x, k1) = (&*x, &*k1);
        let hv = f64x4::splat(h);
        let a = f64x4::splat;

        for (s, (&x, &k1)) in stage.iter_mut().zip(x.iter().zip(k1)) {
            *s = x + hv * (a(A21) * k1);
        }
        system.rhs(t + C2 * h, states(stage, n), states_mut(k2, n));
        *evaluations += 1;

        for (s, (&x, (&k1, &k2))) in stage.iter_mut().zip(x.iter().zip(k1.iter().zip(&*k2))) {
            *s = x + hv * (a(A31) * k1 + a(A32) * k2);
        }
        system.rhs(t + C3 * h, states(stage, n), states_mut(k3, n));
        *evaluations += 1;

        let earlier = x.iter().zip(k1).zip(k2.iter().zip(&*k3));
        for (s, ((&x, &k1), (&k2, &k3))) in stage.iter_mut().zip(earlier) {
            *s = x + hv * (a(A41) * k1 + a(A42) * k2 + a(A43) * k3);
        }
        system.rhs(t + C4 * h, states(stage, n), states_mut(k4, n));
        *evaluations += 1;

        let earlier = x.iter().zip(k1).zip(k2.iter().zip(&*k3).zip(&*k4));
        for (s, ((&x, &k1), ((&k2, &k3), &k4))) in stage.iter_mut().zip(earlier) {
            *s = x + hv * (a(A51) * k1 + a(A52) * k2 + a(A53) * k3 + a(A54) * k4);
        }
        system.rhs(t + C5 * h, states(stage, n), states_mut(k5, n));
        *evaluations += 1;

        let earlier = x
            .iter()
            .zip(k1)
            .zip(k2.iter().zip(&*k3).zip(k4.iter().zip(&*k5)));
        for (s, ((&x, &k1), ((&k2, &k3), (&k4, &k5)))) in stage.iter_mut().zip(earlier) {
            *s = x + hv * (a(A61) * k1 + a(A62) * k2 + a(A63) * k3 + a(A64) * k4 + a(A65) * k5);
        }
        system.rhs(t_end_eval, states(stage, n), states_mut(k6, n));
        *evaluations += 1;

        let earlier = x
            .iter()
            .zip(k1)
            .zip(k3.iter().zip(&*k4).zip(k5.iter().zip(&*k6)));
        for (s, ((&x, &k1), ((&k3, &k4), (&k5, &k6)))) in x_new.iter_mut().zip(earlier) {
            *s = x + hv * (a(A71) * k1 + a(A73) * k3 + a(A74) * k4 + a(A75) * k5 + a(A76) * k6);
        }
        system.rhs(t_end_eval, states(x_new, n), states_mut(k7, n));
        *evaluations += 1;

        // The error estimate, in blocks into `stage` (free now), then judged entry by entry.
        let slopes = k1
            .iter()
            .zip(k3.iter().zip(&*k4))
            .zip(k5.iter().zip(&*k6).zip(&*k7));
        for (e, ((&k1, (&k3, &k4)), ((&k5, &k6), &k7))) in stage.iter_mut().zip(slopes) {
            *e = hv * (a(E1) * k1 + a(E3) * k3 + a(E4) * k4 + a(E5) * k5 + a(E6) * k6 + a(E7) * k7);
        }
        let mut sum = 0.0;
        let mut worst = 0;
        let mut worst_ratio = -1.0;
        let entries = states(stage, n).iter().zip(states(x, n));
        for (i, ((&estimate, &old), &new)) in entries.zip(states(x_new, n)).enumerate() {
            let scale =
                options.absolute_tolerance + options.relative_tolerance * old.abs().max(new.abs());
            let ratio = (estimate / scale).abs();
            if ratio > worst_ratio {
                worst_ratio = ratio;
                worst = i;
            }
            sum += ratio * ratio;
        }
        let x_new = states(x_new, n);
        if !sum.is_finite() || x_new.iter().any(|v| !v.is_finite()) {
            // A NaN or infinity anywhere propagates into the new state or the error estimate;
            // only then are the stages searched, in order, for where it first appeared, so
            // the hot path checks once per step instead of once per stage.
            let nodes = [t + C2 * h, t + C3 * h, t + C4 * h, t + C5 * h, t_end_eval];
            for (stage, time) in [&*k2, &*k3, &*k4, &*k5, &*k6].into_iter().zip(nodes) {
                ensure_finite(states(stage, n), time)?;
            }
            ensure_finite(x_new, t + h)?;
            ensure_finite(states(k7, n), t_end_eval)?;
        }
        Ok(Trial {
            error: (sum / n.max(1) as f64).sqrt(),
            worst,
        })
    }

    /// Writes the continuous extension at `t + theta·h` of the step just computed into `out`.
    fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]) {
        let one_minus = 1.0 - theta;
        let n = self.n;
        // Zipped over the entries, not indexed: a sample is taken several times a step, and
        // nine bounds checks per state were a third of its cost. (The compiler vectorises this
        // loop itself; in blocks of four with the padding it cost twice as much.)
        let stages = states(&self.k3, n)
            .iter()
            .zip(states(&self.k4, n))
            .zip(states(&self.k5, n))
            .zip(states(&self.k6, n));
        let ends = states(&self.x, n)
            .iter()
            .zip(states(&self.x_new, n))
            .zip(states(&self.k1, n))
            .zip(states(&self.k7, n));
        for ((o, (((&x0, &x1), &k1), &k7)), (((&k3, &k4), &k5), &k6)) in
            out.iter_mut().zip(ends).zip(stages)
        {
            let difference = x1 - x0;
            let b = h * k1 - difference;
            let c = difference - h * k7 - b;
            let d = h * (D1 * k1 + D3 * k3 + D4 * k4 + D5 * k5 + D6 * k6 + D7 * k7);
            *o = x0 + theta * (difference + one_minus * (b + theta * (c + one_minus * d)));
        }
    }
}

super::resume::resumable_wrapper! {
    /// [`DormandPrince`] started (see [`Resumable`](super::Resumable)).
    pub struct DormandPrinceStepper(AdaptiveStepper<Method>);
}

impl Integrator for DormandPrince {
    type Stepper = DormandPrinceStepper;

    fn start<S: OdeSystem + ?Sized>(
        &self,
        system: &S,
        start: Start<'_>,
    ) -> Result<DormandPrinceStepper, SolverError> {
        let options = &self.options;
        let method = Method {
            work: Work::new(start.state),
            options: options.clone(),
        };
        AdaptiveStepper::start(method, Limits::of(options), system, start).map(DormandPrinceStepper)
    }
}

/// The method as the shared loop drives it: its buffers and its tolerances.
struct Method {
    work: Work,
    options: AdaptiveOptions,
}

impl StepMethod for Method {
    fn start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        initial: &[f64],
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        states_mut(&mut self.work.x, self.work.n).copy_from_slice(initial);
        self.restart(system, time, statistics)
    }

    fn state(&self) -> &[f64] {
        states(&self.work.x, self.work.n)
    }

    fn new_state(&self) -> &[f64] {
        states(&self.work.x_new, self.work.n)
    }

    fn locates_switching(&self) -> bool {
        // On the EMA's 1 mm step, landing on the flanks took 5 698 attempts against 5 572
        // stepping across them.
        false
    }

    fn derivative(&self) -> &[f64] {
        states(&self.work.k1, self.work.n)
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
        let n = work.n;
        hairer_initial_step(
            system,
            time,
            (states(&work.x, n), states(&work.k1, n)),
            (states_mut(&mut work.stage, n), states_mut(&mut work.k2, n)),
            room,
            (
                self.options.relative_tolerance,
                self.options.absolute_tolerance,
                max_step,
            ),
            |v| v.powf(0.2),
            &mut statistics.rhs_evaluations,
        )
    }

    fn controller(&self) -> Controller {
        Controller {
            alpha: ALPHA,
            beta: BETA,
            // DOPRI5 retries with the same exponent as it grows.
            reject_exponent: ALPHA,
            safety: SAFETY,
            min_factor: MIN_FACTOR,
            max_factor: MAX_FACTOR,
        }
    }

    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        t_end_eval: f64,
        statistics: &mut Statistics,
    ) -> Result<Attempt, NonFinite> {
        let trial = self.work.trial(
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
        _system: &S,
        _t_end_eval: f64,
        _statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        // FSAL: the derivative at the new point is the seventh stage, already evaluated.
        Ok(())
    }

    fn interpolate(&self, theta: f64, h: f64, out: &mut [f64]) {
        self.work.interpolate(theta, h, out);
    }

    fn advance(&mut self) {
        std::mem::swap(&mut self.work.x, &mut self.work.x_new);
        std::mem::swap(&mut self.work.k1, &mut self.work.k7);
    }

    fn restart<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        statistics: &mut Statistics,
    ) -> Result<(), NonFinite> {
        let work = &mut self.work;
        system.rhs(
            time,
            states(&work.x, work.n),
            states_mut(&mut work.k1, work.n),
        );
        statistics.rhs_evaluations += 1;
        ensure_finite(states(&work.k1, work.n), time)
    }
}
