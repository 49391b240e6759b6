//! Parameter sweeps: any numeric key over a list or a range, one or two parameters, for any
//! scenario (`step`, `profile`, `modes`), in parallel across cores.
//!
//! Every point is an independent, deterministic run, and the rows come back in grid order, so
//! the results are bit-identical whatever the number of threads. A point that fails (a solver
//! limit, a parameter out of range) does not stop the sweep: its row carries the error.
//!
//! Two entry points share one runner:
//! - [`run_typed_sweep`] fixes the scenario by the metrics type it returns
//!   ([`StepMetrics`], [`ProfileMetrics`], [`ModeMetrics`]), so the caller reads fields:
//!
//! ```
//! use ema_system::{EmaParameters, StepMetrics};
//! use ema_system::sweep::{SweepAxis, SweepOptions, run_typed_sweep};
//!
//! let clearance = SweepAxis::parse("prsm.clearance", "2e-6,5e-5")?;
//! let points = run_typed_sweep::<StepMetrics>(
//!     &EmaParameters::default(), &[clearance], &SweepOptions::default(), &|_, _| {})?;
//! let overshoot: Vec<f64> = points
//!     .iter()
//!     .map(|p| p.outcome.as_ref().map_or(f64::NAN, |m| m.overshoot_percent))
//!     .collect();
//! assert!(overshoot[1] > overshoot[0]);
//! # Ok::<(), ema_system::EmaError>(())
//! ```
//! - [`run_sweep`] takes the scenario at run time (the `ema sweep` command) and returns
//!   [`PointResult`]s, whose typed accessors ([`PointResult::step`], …) give the same structs;
//!   [`row_metrics`] names their fields for CSV and JSON output.

use crate::design::{BuildOptions, Design};
use crate::error::EmaError;
use crate::linear::LinearOptions;
use crate::parameters::EmaParameters;
use crate::scenario::{
    Metrics, NoTrace, ProfileMetrics, RunReport, Scenario, SimulationOptions, StepMetrics,
    run_declared, scenario_setup,
};
use crate::stimulus::InputBindings;
use ema_solver::integrate::Statistics;
use ema_solver::linear::Mode;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

pub use crate::scenario::scenario_metrics;

/// What each point of a sweep runs (serialised by its name, `step`, `profile` or `modes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepScenario {
    /// The step scenario and its metrics.
    Step,
    /// The profile scenario and its metrics.
    Profile,
    /// The structural and closed-loop first modes.
    Modes,
}

impl std::str::FromStr for SweepScenario {
    type Err = EmaError;
    fn from_str(text: &str) -> Result<Self, EmaError> {
        match text {
            "step" => Ok(Self::Step),
            "profile" => Ok(Self::Profile),
            "modes" => Ok(Self::Modes),
            other => Err(EmaError::InvalidOption {
                name: "scenario".into(),
                value: other.into(),
                allowed: "step | profile | modes".into(),
            }),
        }
    }
}

/// One swept parameter: its dotted key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// Dotted parameter key (`prsm.clearance`).
    pub key: String,
    /// Values, SI.
    pub values: Vec<f64>,
}

impl SweepAxis {
    /// An axis from a key and a value specification: `v1,v2,...`, `lin:START:STOP:COUNT` or
    /// `log:START:STOP:COUNT` (log-spaced, both ends > 0). The key must be a numeric parameter.
    pub fn parse(key: &str, specification: &str) -> Result<Self, EmaError> {
        Self::parse_for(
            &Design::reference(&EmaParameters::default()),
            key,
            specification,
        )
    }

    /// [`SweepAxis::parse`] for a key of `design` (`right.prsm.clearance`): a number of one
    /// of its parameter sets that a part of its model reads.
    ///
    /// # Errors
    /// An unknown or non-numeric key, a key that changes nothing in the model, a bad
    /// specification.
    pub fn parse_for(design: &Design, key: &str, specification: &str) -> Result<Self, EmaError> {
        design.parameters().number(key)?;
        design.check_key_acts(key)?;
        let bad = |reason: String| EmaError::InvalidOption {
            name: format!("values of {key}"),
            value: specification.to_owned(),
            allowed: reason,
        };
        let values = if let Some(range) = specification
            .strip_prefix("lin:")
            .map(|r| (r, false))
            .or_else(|| specification.strip_prefix("log:").map(|r| (r, true)))
        {
            let (text, logarithmic) = range;
            let parts: Vec<&str> = text.split(':').collect();
            let [start, stop, count] = parts[..] else {
                return Err(bad("lin:START:STOP:COUNT or log:START:STOP:COUNT".into()));
            };
            let number = |t: &str| -> Result<f64, EmaError> {
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(format!("`{t}` is not a finite number")))
            };
            let (start, stop) = (number(start)?, number(stop)?);
            let count: usize = count
                .trim()
                .parse()
                .ok()
                .filter(|n| (2..=100_000).contains(n))
                .ok_or_else(|| bad("COUNT between 2 and 100000".into()))?;
            if logarithmic && (start <= 0.0 || stop <= 0.0) {
                return Err(bad("log ranges need START > 0 and STOP > 0".into()));
            }
            (0..count)
                .map(|k| {
                    let fraction = k as f64 / (count - 1) as f64;
                    if logarithmic {
                        (start.ln() + fraction * (stop.ln() - start.ln())).exp()
                    } else {
                        start + fraction * (stop - start)
                    }
                })
                .collect()
        } else {
            specification
                .split(',')
                .map(|t| {
                    t.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            bad(format!("comma-separated finite numbers; `{t}` is not one"))
                        })
                })
                .collect::<Result<Vec<f64>, EmaError>>()?
        };
        if values.is_empty() {
            return Err(bad("at least one value".into()));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(bad(
                "a range whose span STOP − START is finite (it overflows)".into(),
            ));
        }
        Ok(Self {
            key: key.to_owned(),
            values,
        })
    }
}

/// First modes of a `modes` sweep point.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeMetrics {
    /// Lowest structural mode (motor clamped).
    pub structural: Option<Mode>,
    /// Lowest closed-loop mode.
    pub closed_loop: Option<Mode>,
    /// Every structural mode, lowest first.
    pub structural_modes: Vec<Mode>,
    /// Every closed-loop mode, lowest first.
    pub closed_loop_modes: Vec<Mode>,
    /// The article's series-formula estimate, Hz.
    pub series_formula_hz: Option<f64>,
}

/// What one sweep point produced.
#[derive(Debug, Clone, PartialEq)]
pub enum PointResult {
    /// A step or profile run.
    Run(RunReport),
    /// The first modes.
    Modes(ModeMetrics),
}

impl PointResult {
    /// The step metrics, if this point ran the step scenario.
    pub fn step(&self) -> Option<&StepMetrics> {
        match self {
            Self::Run(RunReport {
                metrics: Metrics::Step(m),
                ..
            }) => Some(m),
            _ => None,
        }
    }

    /// The profile metrics, if this point ran the profile scenario.
    pub fn profile(&self) -> Option<&ProfileMetrics> {
        match self {
            Self::Run(RunReport {
                metrics: Metrics::Profile(m),
                ..
            }) => Some(m),
            _ => None,
        }
    }

    /// The first modes, if this point ran the modes analysis.
    pub fn modes(&self) -> Option<&ModeMetrics> {
        match self {
            Self::Modes(m) => Some(m),
            Self::Run(_) => None,
        }
    }

    /// What the solver did, for a step or profile point.
    pub fn statistics(&self) -> Option<&Statistics> {
        match self {
            Self::Run(report) => Some(&report.statistics),
            Self::Modes(_) => None,
        }
    }
}

/// The metrics one scenario of a sweep produces per point; the type chooses the scenario in
/// [`run_typed_sweep`].
pub trait SweepMetrics: Sized {
    /// The scenario every point runs.
    const SCENARIO: SweepScenario;
    /// These metrics out of a point's result (`None` if it ran another scenario).
    fn from_point(result: &PointResult) -> Option<Self>;
}

impl SweepMetrics for StepMetrics {
    const SCENARIO: SweepScenario = SweepScenario::Step;
    fn from_point(result: &PointResult) -> Option<Self> {
        result.step().copied()
    }
}

impl SweepMetrics for ProfileMetrics {
    const SCENARIO: SweepScenario = SweepScenario::Profile;
    fn from_point(result: &PointResult) -> Option<Self> {
        result.profile().copied()
    }
}

impl SweepMetrics for ModeMetrics {
    const SCENARIO: SweepScenario = SweepScenario::Modes;
    fn from_point(result: &PointResult) -> Option<Self> {
        result.modes().cloned()
    }
}

/// One point of a typed sweep: the swept values and the scenario's metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint<M> {
    /// The swept values, one per axis, SI.
    pub values: Vec<f64>,
    /// The metrics, or the error's message.
    pub outcome: Result<M, String>,
}

/// [`run_sweep`] with the scenario fixed by the metrics type `M`: every point's outcome is an
/// `M` (or the point's error).
///
/// # Errors
/// As [`run_sweep`].
pub fn run_typed_sweep<M: SweepMetrics>(
    base: &EmaParameters,
    axes: &[SweepAxis],
    options: &SweepOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SweepPoint<M>>, EmaError> {
    let rows = run_sweep(base, axes, M::SCENARIO, options, progress)?;
    Ok(rows
        .into_iter()
        .map(|row| SweepPoint {
            outcome: row.outcome.and_then(|result| {
                M::from_point(&result)
                    .ok_or_else(|| format!("the point did not run {:?}", M::SCENARIO))
            }),
            values: row.values,
        })
        .collect())
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The swept values, one per axis, SI.
    pub values: Vec<f64>,
    /// The result, or the error's message.
    pub outcome: Result<PointResult, String>,
}

/// How a sweep runs.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Integration options of the `step` and `profile` runs.
    pub simulation: SimulationOptions,
    /// Linearisation options of the `modes` runs.
    pub linear: LinearOptions,
    /// Worker threads; `None` = one per core.
    pub threads: Option<usize>,
}

/// Runs `scenario` at every point of the grid spanned by `axes` (one or two), starting each
/// from `base`. `progress(done, total)` is called after each point (from worker threads).
/// Rows come in grid order: the first axis varies slowest.
///
/// # Errors
/// [`EmaError::InvalidOption`] for no axis or more than two, or a thread pool that cannot
/// start. A failing point is not an error of the sweep: its row carries the message.
pub fn run_sweep(
    base: &EmaParameters,
    axes: &[SweepAxis],
    scenario: SweepScenario,
    options: &SweepOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SweepRow>, EmaError> {
    run_design_sweep(&Design::reference(base), axes, scenario, options, progress)
}

/// [`run_sweep`] over the instance-scoped keys of `design` (`right.prsm.clearance`).
///
/// # Errors
/// As [`run_sweep`]; the same key on both axes.
pub fn run_design_sweep(
    design: &Design,
    axes: &[SweepAxis],
    scenario: SweepScenario,
    options: &SweepOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SweepRow>, EmaError> {
    if axes.is_empty() || axes.len() > 2 {
        return Err(EmaError::InvalidOption {
            name: "sweep axes".into(),
            value: axes.len().to_string(),
            allowed: "1 or 2 parameters".into(),
        });
    }
    let points: Vec<Vec<f64>> = match axes {
        [a] => a.values.iter().map(|v| vec![*v]).collect(),
        [a, b] => a
            .values
            .iter()
            .flat_map(|va| b.values.iter().map(move |vb| vec![*va, *vb]))
            .collect(),
        _ => Vec::new(),
    };
    let total = points.len();
    let done = AtomicUsize::new(0);
    let run_point = |values: &Vec<f64>| -> SweepRow {
        // An interrupted sweep skips the points it has not started.
        let outcome = if ema_solver::integrate::interrupt::requested() {
            Err("interrupted before it started".into())
        } else {
            run_point(design, axes, values, scenario, options).map_err(|e| e.to_string())
        };
        let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress(finished, total);
        SweepRow {
            values: values.clone(),
            outcome,
        }
    };
    let pool = thread_pool(options.threads)?;
    Ok(pool.install(|| points.par_iter().map(run_point).collect()))
}

fn run_point(
    design: &Design,
    axes: &[SweepAxis],
    values: &[f64],
    scenario: SweepScenario,
    options: &SweepOptions,
) -> Result<PointResult, EmaError> {
    let mut parameters = design.parameters().clone();
    for (axis, value) in axes.iter().zip(values) {
        parameters.set_number(&axis.key, *value)?;
    }
    let declared = design
        .with_parameters(parameters)
        .build(&BuildOptions::default())?;
    match scenario {
        SweepScenario::Step | SweepScenario::Profile => {
            let kind = if scenario == SweepScenario::Step {
                Scenario::Step
            } else {
                Scenario::Profile
            };
            let setup = scenario_setup(kind, None)?;
            Ok(PointResult::Run(
                run_declared(
                    &declared,
                    kind,
                    &setup,
                    &options.simulation,
                    &InputBindings::standard(),
                    &mut NoTrace,
                )?
                .report,
            ))
        }
        SweepScenario::Modes => {
            let report = crate::analysis::modes(&declared.model, &options.linear)?;
            Ok(PointResult::Modes(ModeMetrics {
                structural: report.structural.modes.first().cloned(),
                closed_loop: report.closed_loop.modes.first().cloned(),
                structural_modes: report.structural.modes,
                closed_loop_modes: report.closed_loop.modes,
                series_formula_hz: declared.series_formula_hz(),
            }))
        }
    }
}

/// A rayon pool of `threads` workers (at least one), or one per core for `None`.
pub(crate) fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, EmaError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = threads {
        builder = builder.num_threads(threads.max(1));
    }
    builder.build().map_err(|e| EmaError::InvalidOption {
        name: "threads".into(),
        value: format!("{threads:?}"),
        allowed: format!("a thread pool that can start ({e})"),
    })
}

/// The metrics of a sweep row under the CLI's names (`overshoot_percent`, `first_mode_hz`, …),
/// in a fixed order: what a CSV or a JSON row holds. Code that reads a metric uses the typed
/// accessors ([`PointResult::step`], …) or [`run_typed_sweep`] instead.
pub fn row_metrics(result: &PointResult) -> Vec<(&'static str, Option<f64>)> {
    match result {
        PointResult::Run(report) => {
            let mut metrics = scenario_metrics(&report.metrics);
            metrics.push(("steps", Some(report.statistics.accepted_steps as f64)));
            metrics.push((
                "rhs_evaluations",
                Some(report.statistics.rhs_evaluations as f64),
            ));
            metrics
        }
        PointResult::Modes(m) => vec![
            (
                "structural_first_mode_hz",
                m.structural.as_ref().map(|x| x.freq_hz),
            ),
            (
                "structural_first_mode_damping",
                m.structural.as_ref().map(|x| x.damping_ratio),
            ),
            ("first_mode_hz", m.closed_loop.as_ref().map(|x| x.freq_hz)),
            (
                "first_mode_damping",
                m.closed_loop.as_ref().map(|x| x.damping_ratio),
            ),
            ("series_formula_hz", m.series_formula_hz),
        ],
    }
}
