//! The fit: weighted least squares over the trace's rows by Levenberg–Marquardt with bounds,
//! from one or several starts, the channels' weights estimated from the residuals.
//!
//! * **Optimiser**: the `levenberg-marquardt` crate (rust-cv), a port of MINPACK's `lmder`
//!   that reproduces its output and handles rank-deficient Jacobians, with its trust region
//!   and scaling. Each point it tries is a run with sensitivities (exact,
//!   [`super::simulation`]): it most often accepts the point and then asks its Jacobian, which
//!   that run already holds.
//! * **Globalisation**: Levenberg–Marquardt's step is bounded by the local curvature. Where a
//!   key moves the time of a sharp event (a friction torque that flips as the speed reverses
//!   under load, a contact that closes), the cost far from the optimum grows like the
//!   distance, not its square, and the local curvature is far steeper than the cost's: from
//!   40 % off, the transmission stiffness moved about 1 % per iteration. So the optimiser runs
//!   three iterations at a time; a run that has not converged is followed by a
//!   search along the displacement it made, doubled while the cost falls (plain runs), and
//!   the next run starts from the best point found.
//! * **Bounds**: each key `p ∈ [lo, hi]` is optimised as `q` with
//!   `p = lo + (hi − lo)·(1 + sin q)/2` (MINUIT's and lmfit's transformation): every trial is
//!   inside the bounds, and the Jacobian is `∂r/∂p·dp/dq`.
//! * **Weights**: each channel's residuals are weighted by `1/σ²`. A channel whose weight is
//!   not given starts from the noise its samples show, `σ² = mean((yₖ₊₁ − 2yₖ + yₖ₋₁)²)/6`
//!   (white noise on a signal smooth at the sampling rate), then `σ²` is estimated from the
//!   residuals at the estimate and the fit repeated from there until the weights move by
//!   less than 10 % (at most four passes): the maximum-likelihood weights of channels with
//!   independent Gaussian noise of unknown variances.
//! * **Starts**: the parameter set's values, and `starts − 1` more from a Latin hypercube in
//!   the bounds (seeded); the first pass runs from each, the best continues.
//! * **Result**: the estimate, its statistics ([`super::statistics`]) from the exact Jacobian
//!   at the estimate, the residuals' RMS per channel, whether it converged and why it stopped.

use super::exactness::check_exact_derivatives;
use super::inputs::TraceInputs;
use super::request::{CheckedKey, FitRequest, check_keys};
use super::simulation::{TraceModel, TraceRun};
use super::statistics::{EstimateStatistics, estimate_statistics};
use super::trace::Trace;
use crate::design::{BuildOptions, Design, ParameterSets};
use crate::error::{EmaError, format_number};
use crate::scenario::SimulationOptions;
use ema_solver::model::Quantity;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use std::cell::RefCell;
use std::time::Instant;

/// Weighting passes at most.
const MAX_PASSES: usize = 4;
/// The weights have settled when none moves by more than this fraction.
const WEIGHTS_SETTLED: f64 = 0.1;
/// A failed trial run's residuals: far above any the fit meets, so that the step is
/// rejected and the trust region shrinks.
const FAILED_RUN_RESIDUAL: f64 = 1e10;
/// Levenberg–Marquardt iterations (Jacobians) in one run, before the search along its way.
const RUN_JACOBIANS: usize = 3;
/// The search along a run's displacement doubles it at most this often.
const MAX_DOUBLINGS: usize = 6;
/// Runs kept for the optimiser's next questions.
const KEPT_RUNS: usize = 4;
/// States of the first run at which the derivatives are checked.
const CHECK_POINTS: usize = 6;

/// One fitted key (serialised without its key, by which a summary files it).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The key.
    #[serde(skip)]
    pub key: String,
    /// The estimate.
    pub value: f64,
    /// Its standard error (infinite where the data do not inform it).
    pub std_error: f64,
    /// The 95 % interval.
    pub ci95_low: f64,
    /// See `ci95_low`.
    pub ci95_high: f64,
    /// Where the fit started.
    pub start: f64,
    /// Its bounds.
    pub bounds: (f64, f64),
}

/// How a channel's weight was set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightSource {
    /// Given (`--weight`).
    Given,
    /// `1/σ²` with `σ²` the residuals' variance at the estimate.
    Estimated,
}

/// A channel of the fit: its name, weight, and the measured and fitted values at the rows.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedChannel {
    /// The channel (`rod_position`).
    pub name: String,
    /// Its weight `1/σ²`.
    pub weight: f64,
    /// How the weight was set.
    pub weight_source: WeightSource,
    /// RMS of `fitted − measured`, in the channel's unit.
    pub residual_rms: f64,
    /// The measured values.
    pub measured: Vec<f64>,
    /// The model's at the estimate.
    pub fitted: Vec<f64>,
}

/// The outcome of a fit (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Per key, in the request's order.
    pub estimates: Vec<Estimate>,
    /// The correlation matrix of the estimates, row by row in the keys' order (NaN where a
    /// key is not informed).
    pub correlation: Vec<Vec<f64>>,
    /// Whether the last pass converged.
    pub converged: bool,
    /// Why it stopped, in words.
    pub stop_reason: String,
    /// Levenberg–Marquardt iterations (Jacobians), over every start and pass.
    pub iterations: usize,
    /// Each optimisation run: the weighting pass (0 for the starts'), its iterations and why
    /// it stopped.
    pub passes: Vec<(usize, usize, String)>,
    /// Runs of the model: plain and with sensitivities.
    pub simulations: usize,
    /// Of `simulations`, those with sensitivities.
    pub sensitivity_runs: usize,
    /// Wall time of the whole fit, s.
    pub wall_time_s: f64,
    /// Identifiability: every pair with |ρ| > 0.95, every key the data do not inform, every
    /// estimate on a bound.
    pub warnings: Vec<String>,
    /// The trace's times, s.
    pub times: Vec<f64>,
    /// Every channel fitted.
    pub channels: Vec<FittedChannel>,
    /// The design's parameter sets with the estimates in.
    pub parameters: ParameterSets,
    /// The starts tried (the parameter set's values first).
    pub starts: Vec<Vec<f64>>,
    /// The evaluation path the model's runs took.
    pub evaluation_path: String,
    /// The statistics behind the errors.
    pub statistics: EstimateStatistics,
}

/// Everything fixed for the fit.
struct Context<'a> {
    design: &'a Design,
    trace: &'a Trace,
    keys: Vec<CheckedKey>,
    inputs: TraceInputs,
    channels: Vec<Quantity>,
    channel_names: Vec<String>,
    measured: Vec<Vec<f64>>,
    simulation: SimulationOptions,
    counters: RefCell<Counters>,
    /// The latest runs, at their keys' values.
    cache: RefCell<Vec<(Vec<f64>, TraceRun)>>,
    /// The evaluation path the runs took.
    path: RefCell<String>,
}

#[derive(Debug, Default)]
struct Counters {
    simulations: usize,
    sensitivity_runs: usize,
    iterations: usize,
}

impl Context<'_> {
    /// The design's sets with the keys at `values`.
    fn sets_at(&self, values: &[f64]) -> Result<ParameterSets, EmaError> {
        let mut sets = self.design.parameters().clone();
        for (key, &value) in self.keys.iter().zip(values) {
            sets.set_number(&key.key, value)?;
        }
        Ok(sets)
    }

    /// A run at `values`, with sensitivities when asked, capturing the states at `capture`.
    ///
    /// The latest runs are kept: the optimiser asks for the residuals and then the Jacobian
    /// at the points it accepts, and a run with sensitivities gives both.
    fn run(
        &self,
        values: &[f64],
        sensitivities: bool,
        capture: &[usize],
    ) -> Result<(TraceRun, String), EmaError> {
        if capture.is_empty() {
            let cache = self.cache.borrow();
            let hit = cache.iter().find(|(at, run)| {
                at == values && (!sensitivities || !run.sensitivities.is_empty())
            });
            if let Some((_, run)) = hit {
                return Ok((run.clone(), self.path.borrow().clone()));
            }
        }
        let sets = self.sets_at(values)?;
        let declared = self
            .design
            .with_parameters(sets)
            .build(&BuildOptions::default())?;
        let seeds: Vec<(String, f64)> = if sensitivities {
            self.keys
                .iter()
                .map(|k| (k.key.clone(), k.scale()))
                .collect()
        } else {
            Vec::new()
        };
        let model =
            TraceModel::of_declared(&declared, self.inputs.clone(), &self.channels, &seeds)?;
        let path = model.evaluator().path().to_string();
        let mut counters = self.counters.borrow_mut();
        counters.simulations += 1;
        counters.sensitivity_runs += usize::from(sensitivities);
        drop(counters);
        let run = model.run_capturing(self.trace, &self.simulation, capture)?;
        let mut cache = self.cache.borrow_mut();
        if cache.len() >= KEPT_RUNS {
            cache.remove(0);
        }
        cache.push((values.to_vec(), run.clone()));
        self.path.replace(path.clone());
        Ok((run, path))
    }

    fn rows(&self) -> usize {
        self.trace.times().len()
    }
}

/// The bounded transformation of one key.
#[derive(Debug, Clone, Copy)]
struct Bounded {
    low: f64,
    high: f64,
}

impl Bounded {
    fn value(self, q: f64) -> f64 {
        (self.low + (self.high - self.low) * 0.5 * (1.0 + q.sin())).clamp(self.low, self.high)
    }
    fn slope(self, q: f64) -> f64 {
        0.5 * (self.high - self.low) * q.cos()
    }
    fn inner(self, p: f64) -> f64 {
        // Just inside a bound: on it, the slope would vanish and the key never move.
        let x =
            (2.0 * (p - self.low) / (self.high - self.low) - 1.0).clamp(-1.0 + 1e-9, 1.0 - 1e-9);
        x.asin()
    }
}

/// The least-squares problem the optimiser sees, in the transformed keys.
struct Problem<'c, 'a> {
    context: &'c Context<'a>,
    bounded: Vec<Bounded>,
    /// `√w` per channel.
    roots: Vec<f64>,
    q: DVector<f64>,
    /// The sensitivity run at the latest Jacobian's point, for the statistics.
    last_jacobian: RefCell<Option<(DVector<f64>, TraceRun)>>,
    /// Why the latest trial run failed, if one did.
    failure: RefCell<Option<String>>,
    budget: usize,
    jacobians: RefCell<usize>,
}

impl Problem<'_, '_> {
    fn values(&self, q: &DVector<f64>) -> Vec<f64> {
        self.bounded
            .iter()
            .zip(q.iter())
            .map(|(b, &q)| b.value(q))
            .collect()
    }

    fn weighted(&self, run: &TraceRun) -> DVector<f64> {
        let rows = self.context.rows();
        let mut r = DVector::zeros(rows * self.roots.len());
        for (c, (values, measured)) in run.values.iter().zip(&self.context.measured).enumerate() {
            let root = self.roots[c];
            for (k, (y, m)) in values.iter().zip(measured).enumerate() {
                r[c * rows + k] = root * (y - m);
            }
        }
        r
    }
}

impl Problem<'_, '_> {
    /// The cost `½·|r|²` at `q` from a plain run; `None` where the run fails.
    fn cost_at(&self, q: &DVector<f64>) -> Option<f64> {
        let values = self.values(q);
        let (run, _) = self.context.run(&values, false, &[]).ok()?;
        Some(0.5 * self.weighted(&run).norm_squared())
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, '_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, q: &DVector<f64>) {
        self.q.copy_from(q);
    }

    fn params(&self) -> DVector<f64> {
        self.q.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let values = self.values(&self.q);
        // With sensitivities: the point is most often accepted, and its Jacobian then asked.
        match self.context.run(&values, true, &[]) {
            Ok((run, _)) => Some(self.weighted(&run)),
            Err(error) => {
                *self.failure.borrow_mut() = Some(format!(
                    "the run at {} failed: {error}",
                    describe_values(&self.context.keys, &values)
                ));
                Some(DVector::from_element(
                    self.context.rows() * self.roots.len(),
                    FAILED_RUN_RESIDUAL,
                ))
            }
        }
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        {
            let mut jacobians = self.jacobians.borrow_mut();
            if *jacobians >= self.budget {
                return None;
            }
            *jacobians += 1;
        }
        self.context.counters.borrow_mut().iterations += 1;
        let values = self.values(&self.q);
        let (run, _) = match self.context.run(&values, true, &[]) {
            Ok(run) => run,
            Err(error) => {
                *self.failure.borrow_mut() = Some(format!(
                    "the run with sensitivities at {} failed: {error}",
                    describe_values(&self.context.keys, &values)
                ));
                return None;
            }
        };
        let rows = self.context.rows();
        let mut jacobian = DMatrix::zeros(rows * self.roots.len(), self.bounded.len());
        for (j, (key, (bounded, &q))) in self
            .context
            .keys
            .iter()
            .zip(self.bounded.iter().zip(self.q.iter()))
            .enumerate()
        {
            let factor = bounded.slope(q) / key.scale();
            for (c, per_channel) in run.sensitivities[j].iter().enumerate() {
                let root = self.roots[c];
                for (k, s) in per_channel.iter().enumerate() {
                    jacobian[(c * rows + k, j)] = root * s * factor;
                }
            }
        }
        *self.last_jacobian.borrow_mut() = Some((self.q.clone(), run));
        Some(jacobian)
    }
}

/// `key = value, …` for messages.
fn describe_values(keys: &[CheckedKey], values: &[f64]) -> String {
    keys.iter()
        .zip(values)
        .map(|(k, v)| format!("{} = {}", k.key, format_number(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The outcome of one optimisation.
struct Pass {
    values: Vec<f64>,
    cost: f64,
    converged: bool,
    reason: String,
}

/// An optimisation's outcome, with the sensitivity run at its estimate when the last
/// Jacobian was taken there.
type Outcome = (Pass, Option<(DVector<f64>, TraceRun)>);

/// Why the optimiser stopped, in words, and whether that is convergence.
fn termination(
    reason: &TerminationReason,
    failure: Option<String>,
    budget: usize,
) -> (bool, String) {
    match reason {
        TerminationReason::Converged { ftol, xtol } => (
            true,
            match (ftol, xtol) {
                (true, true) => "converged: the cost and the parameters stopped changing",
                (true, false) => "converged: the cost stopped changing (ftol)",
                _ => "converged: the parameters stopped changing (xtol)",
            }
            .to_owned(),
        ),
        TerminationReason::Orthogonal => (
            true,
            "converged: the residuals are orthogonal to the Jacobian's columns (gtol)".into(),
        ),
        TerminationReason::ResidualsZero => (true, "converged: the residuals are zero".into()),
        TerminationReason::NoImprovementPossible(what) => (
            true,
            format!("converged: no further improvement is possible at working precision ({what})"),
        ),
        TerminationReason::LostPatience => (
            false,
            "stopped: the optimiser's budget of residual evaluations was spent".into(),
        ),
        TerminationReason::User(_) => (
            false,
            failure.unwrap_or_else(|| {
                format!("stopped: the iteration limit ({budget} Jacobians) was reached")
            }),
        ),
        TerminationReason::Numerical(what) => {
            (false, format!("stopped: a non-finite value in the {what}"))
        }
        other => (false, format!("stopped: {other:?}")),
    }
}

/// One optimisation from `start` with the channels' `weights` (see the module
/// documentation): Levenberg–Marquardt runs of [`RUN_JACOBIANS`] iterations, each not
/// converged followed by the search along its displacement, until one converges, fails, or
/// `budget` Jacobians are spent.
fn optimise(context: &Context<'_>, start: &[f64], weights: &[f64], budget: usize) -> Outcome {
    let bounded: Vec<Bounded> = context
        .keys
        .iter()
        .map(|k| Bounded {
            low: k.low,
            high: k.high,
        })
        .collect();
    let mut q = DVector::from_iterator(
        start.len(),
        bounded.iter().zip(start).map(|(b, &p)| b.inner(p)),
    );
    let mut spent = 0;
    loop {
        let allowed = RUN_JACOBIANS.min(budget - spent);
        let problem = Problem {
            context,
            bounded: bounded.clone(),
            roots: weights.iter().map(|w| w.sqrt()).collect(),
            q: q.clone(),
            last_jacobian: RefCell::new(None),
            failure: RefCell::new(None),
            budget: allowed,
            jacobians: RefCell::new(0),
        };
        // Tolerances above round-off: each residual is a run whose steps, and so whose last
        // digits, change with the parameters. The cost of N weighted residuals is about N/2
        // at the optimum: a relative change of 1e-6 of it is a step of a fifth of a standard
        // error, and a relative change of 1e-5 of the (scaled) keys, a tenth of the smallest
        // relative standard error a rig's trace gives (1e-4).
        let (problem, report) = LevenbergMarquardt::new()
            .with_ftol(1e-6)
            .with_xtol(1e-5)
            .with_gtol(1e-8)
            .with_patience(30)
            .minimize(problem);
        let used = *problem.jacobians.borrow();
        spent += used;
        let failure = problem.failure.borrow_mut().take();
        let out_of_run_budget = matches!(report.termination, TerminationReason::User(_))
            && failure.is_none()
            && used >= allowed;
        if !out_of_run_budget || spent >= budget {
            let (converged, reason) = termination(&report.termination, failure, budget);
            let pass = Pass {
                values: problem.values(&problem.q),
                cost: report.objective_function,
                converged,
                reason,
            };
            let at_estimate = problem
                .last_jacobian
                .into_inner()
                .filter(|(at, _)| *at == problem.q);
            return (pass, at_estimate);
        }
        // Not converged within the run: further along the way it went, doubling while the
        // cost falls.
        let displacement = &problem.q - &q;
        let mut best = (report.objective_function, problem.q.clone());
        let mut factor = 1.0;
        for _ in 0..MAX_DOUBLINGS {
            factor *= 2.0;
            let trial = &q + &displacement * factor;
            match problem.cost_at(&trial) {
                Some(cost) if cost < best.0 => best = (cost, trial),
                _ => break,
            }
        }
        q = best.1;
    }
}

/// The variance of the white noise on the samples `y` of a signal smooth at the sampling
/// rate: a second difference cancels the signal and holds the noise with a variance six
/// times its own. A channel without noise (a constant) gets its mean square, or 1.
fn sample_noise_variance(y: &[f64]) -> f64 {
    let differences = y.windows(3).map(|w| (w[2] - 2.0 * w[1] + w[0]).powi(2));
    let count = y.len().saturating_sub(2).max(1) as f64;
    let variance = differences.sum::<f64>() / (6.0 * count);
    if variance > 0.0 && variance.is_finite() {
        return variance;
    }
    let mean_square = y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64;
    if mean_square > 0.0 { mean_square } else { 1.0 }
}

/// A small counter-based generator for the Latin hypercube: SplitMix64.
fn uniform(seed: u64, counter: u64) -> f64 {
    let bits = crate::monte_carlo::mix(crate::monte_carlo::mix(seed) ^ counter);
    ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// `count` points of a Latin hypercube in the keys' bounds: in each key's range, one point in
/// each of `count` equal strata, the strata paired at random across keys (seeded).
fn latin_hypercube(keys: &[CheckedKey], count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut points = vec![vec![0.0; keys.len()]; count];
    for (d, key) in keys.iter().enumerate() {
        let mut strata: Vec<usize> = (0..count).collect();
        // Fisher–Yates with the generator.
        for i in (1..count).rev() {
            let draw = uniform(seed, (d as u64) << 40 | (i as u64) << 20);
            let j = ((draw * (i + 1) as f64) as usize).min(i);
            strata.swap(i, j);
        }
        for (i, point) in points.iter_mut().enumerate() {
            let jitter = uniform(seed, (d as u64) << 40 | (i as u64) << 20 | 1);
            let fraction = (strata[i] as f64 + jitter) / count as f64;
            point[d] = key.low + (key.high - key.low) * fraction;
        }
    }
    points
}

/// Fits the keys of `request` of `design` to `trace` (see the module documentation).
///
/// # Errors
/// Every refusal before a run: an unknown or non-numeric key, bounds that exclude the start
/// or leave the parameter's range, a key the model cannot be differentiated by exactly, a
/// trace column that is neither an input nor a quantity of the model, a channel or weight
/// the trace lacks, a method that carries no sensitivities; a start at which the model does
/// not run. A fit that does not converge is no error: the report says so and why.
pub fn fit(design: &Design, trace: &Trace, request: &FitRequest) -> Result<FitReport, EmaError> {
    let started = Instant::now();
    let keys = check_keys(design, request)?;
    let declared = design.build(&BuildOptions::default())?;
    let roles = trace.columns_for(&declared.model, &request.channels)?;
    let inputs = TraceInputs::new(&declared.model, trace, &roles)?;
    let channel_names: Vec<String> = roles
        .channels
        .iter()
        .map(|&(k, _)| trace.columns()[k].name.clone())
        .collect();
    for given in &request.weights {
        if !channel_names.contains(&given.channel) {
            return Err(EmaError::InvalidOption {
                name: "weight".into(),
                value: given.channel.clone(),
                allowed: format!(
                    "a channel of the fit: {}{}",
                    channel_names.join(", "),
                    crate::error::nearest(&given.channel, channel_names.iter().map(String::as_str))
                        .map(|n| format!(" (did you mean `{n}`?)"))
                        .unwrap_or_default()
                ),
            });
        }
    }
    let context = Context {
        design,
        trace,
        keys,
        inputs,
        channels: roles.channels.iter().map(|&(_, q)| q).collect(),
        measured: roles
            .channels
            .iter()
            .map(|&(k, _)| trace.columns()[k].values.clone())
            .collect(),
        channel_names,
        simulation: request.simulation,
        counters: RefCell::new(Counters::default()),
        cache: RefCell::new(Vec::new()),
        path: RefCell::new(String::new()),
    };
    let rows = context.rows();
    // The first run, at the start, also gives the states at which the derivatives are
    // checked: spread over the trace.
    let capture: Vec<usize> = (1..=CHECK_POINTS)
        .map(|i| i * (rows - 1) / CHECK_POINTS)
        .collect();
    let start: Vec<f64> = context.keys.iter().map(|k| k.start).collect();
    let (first, evaluation_path) = context.run(&start, false, &capture)?;
    check_exact_derivatives(
        design,
        &declared,
        &context.keys,
        &context.inputs,
        &first.captured,
    )?;

    let given = |c: usize| {
        request
            .weights
            .iter()
            .find(|w| w.channel == context.channel_names[c])
            .map(|w| w.weight)
    };
    let mut weights: Vec<f64> = context
        .measured
        .iter()
        .enumerate()
        .map(|(c, m)| given(c).unwrap_or_else(|| 1.0 / sample_noise_variance(m)))
        .collect();

    let mut starts = vec![start.clone()];
    starts.extend(latin_hypercube(
        &context.keys,
        request.starts - 1,
        request.seed,
    ));
    let budget = request.max_iterations;
    let mut passes = Vec::new();
    let mut best: Option<Outcome> = None;
    for point in &starts {
        let before = context.counters.borrow().iterations;
        let outcome = optimise(&context, point, &weights, budget);
        passes.push((
            0,
            context.counters.borrow().iterations - before,
            outcome.0.reason.clone(),
        ));
        if best.as_ref().is_none_or(|(b, _)| outcome.0.cost < b.cost) {
            best = Some(outcome);
        }
    }
    let Some((mut pass, mut at_estimate)) = best else {
        return Err(EmaError::InvalidOption {
            name: "starts".into(),
            value: "0".into(),
            allowed: "at least 1".into(),
        });
    };
    let p = context.keys.len();
    for number in 1..MAX_PASSES {
        let run = match &at_estimate {
            Some((_, run)) => run.clone(),
            None => context.run(&pass.values, false, &[])?.0,
        };
        let mut settled = true;
        for (c, (values, measured)) in run.values.iter().zip(&context.measured).enumerate() {
            if given(c).is_some() {
                continue;
            }
            let dof = (rows as f64) * (1.0 - p as f64 / (rows * context.channels.len()) as f64);
            let variance = values
                .iter()
                .zip(measured)
                .map(|(y, m)| (y - m).powi(2))
                .sum::<f64>()
                / dof.max(1.0);
            if variance > 0.0 && variance.is_finite() {
                let weight = 1.0 / variance;
                settled &= (weight / weights[c] - 1.0).abs() <= WEIGHTS_SETTLED;
                weights[c] = weight;
            }
        }
        if settled {
            break;
        }
        let values = pass.values.clone();
        let before = context.counters.borrow().iterations;
        (pass, at_estimate) = optimise(&context, &values, &weights, budget);
        passes.push((
            number,
            context.counters.borrow().iterations - before,
            pass.reason.clone(),
        ));
    }
    let run = match at_estimate {
        Some((_, run)) => run,
        None => context.run(&pass.values, true, &[])?.0,
    };
    // The statistics, in the keys themselves: √w·∂y/∂p.
    let mut residuals = Vec::with_capacity(rows * context.channels.len());
    for (c, (values, measured)) in run.values.iter().zip(&context.measured).enumerate() {
        let root = weights[c].sqrt();
        residuals.extend(values.iter().zip(measured).map(|(y, m)| root * (y - m)));
    }
    let jacobian: Vec<Vec<f64>> = context
        .keys
        .iter()
        .enumerate()
        .map(|(j, key)| {
            run.sensitivities[j]
                .iter()
                .enumerate()
                .flat_map(|(c, column)| {
                    let factor = weights[c].sqrt() / key.scale();
                    column.iter().map(move |s| s * factor)
                })
                .collect()
        })
        .collect();
    // A key at zero is judged by its absolute effect.
    let scales: Vec<f64> = pass
        .values
        .iter()
        .map(|v| if *v == 0.0 { 1.0 } else { v.abs() })
        .collect();
    let statistics = estimate_statistics(&residuals, &jacobian, &scales);
    let estimates: Vec<Estimate> = context
        .keys
        .iter()
        .enumerate()
        .map(|(j, key)| Estimate {
            key: key.key.clone(),
            value: pass.values[j],
            std_error: statistics.std_errors[j],
            ci95_low: pass.values[j] - statistics.ci95_half_widths[j],
            ci95_high: pass.values[j] + statistics.ci95_half_widths[j],
            start: key.start,
            bounds: (key.low, key.high),
        })
        .collect();
    let mut warnings = Vec::new();
    for &(i, j, rho) in &statistics.correlated {
        warnings.push(format!(
            "`{}` and `{}` are correlated (ρ = {:.3}): the data determine a combination of \
             them rather than each",
            estimates[i].key, estimates[j].key, rho
        ));
    }
    for &i in &statistics.uninformed {
        warnings.push(format!(
            "`{}` is not informed by the data: its column of the Jacobian vanishes or is a \
             combination of the others' (add a channel or an excitation that it moves)",
            estimates[i].key
        ));
    }
    for estimate in &estimates {
        let (low, high) = estimate.bounds;
        let margin = 1e-6 * (high - low);
        if estimate.value <= low + margin || estimate.value >= high - margin {
            warnings.push(format!(
                "`{}` = {} is on a bound of [{}, {}]: the best fit may lie beyond it",
                estimate.key,
                format_number(estimate.value),
                format_number(low),
                format_number(high)
            ));
        }
    }
    let channels = context
        .channel_names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let fitted = run.values[c].clone();
            let measured = context.measured[c].clone();
            let residual_rms = (fitted
                .iter()
                .zip(&measured)
                .map(|(y, m)| (y - m).powi(2))
                .sum::<f64>()
                / rows as f64)
                .sqrt();
            FittedChannel {
                name: name.clone(),
                weight: weights[c],
                weight_source: if given(c).is_some() {
                    WeightSource::Given
                } else {
                    WeightSource::Estimated
                },
                residual_rms,
                measured,
                fitted,
            }
        })
        .collect();
    let parameters = context.sets_at(&pass.values)?;
    let counters = context.counters.into_inner();
    Ok(FitReport {
        estimates,
        correlation: statistics.correlation.clone(),
        converged: pass.converged,
        stop_reason: pass.reason,
        iterations: counters.iterations,
        passes,
        simulations: counters.simulations,
        sensitivity_runs: counters.sensitivity_runs,
        wall_time_s: started.elapsed().as_secs_f64(),
        warnings,
        times: trace.times().to_vec(),
        channels,
        parameters,
        starts,
        evaluation_path,
        statistics,
    })
}
