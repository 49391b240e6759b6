//! A scenario's run on a declared model: checked, solved, its metrics accumulated chain by
//! chain from the metric grid, its samples sent to a trace.

use super::accumulators::MetricAccumulator;
use super::metrics::{MetricNames, Metrics};
use super::options::SimulationOptions;
use super::setup::{Scenario, ScenarioSetup, scenario_setup};
use super::solve::solve_scenario_with_breakpoints;
use super::trace::TraceSink;
use crate::command::ProfileTable;
use crate::design::{BuildOptions, DeclaredModel, Design};
use crate::error::EmaError;
use crate::evaluation::{DrivenModel, EvaluationPath};
use crate::parameters::EmaParameters;
use crate::stimulus::{InputBindings, ModelInputs};
use ema_solver::integrate::{Observer, Statistics};
use std::time::Instant;

/// One scenario run: its metrics and what the solver did (serialised as one flat object: the
/// metrics' fields, the statistics' and the wall time).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunReport {
    /// The scenario's metrics.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Steps and right-hand-side evaluations, as counted by the solver.
    #[serde(flatten)]
    pub statistics: Statistics,
    /// Wall-clock time of the solve, s.
    pub wall_time_s: f64,
}

/// Runs `scenario` on `parameters`; `profile` replaces the built-in profile. Every metric sample
/// goes to `trace`.
pub fn run_scenario(
    parameters: &EmaParameters,
    scenario: Scenario,
    profile: Option<&ProfileTable>,
    options: &SimulationOptions,
    trace: &mut dyn TraceSink,
) -> Result<RunReport, EmaError> {
    let design = Design::reference(parameters);
    Ok(run_design_scenario(&design, scenario, profile, options, trace)?.report)
}

/// The metrics of one chain of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainMetrics {
    /// The chain's scope (`left`; empty for the top level's).
    pub chain: String,
    /// The quantities the metrics read.
    pub names: MetricNames,
    /// The metrics.
    pub metrics: Metrics,
}

/// A run of a declared model: the report (with the first chain's metrics), every chain's
/// metrics, and the evaluation path the run took.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelRun {
    /// Metrics of the first chain, statistics and wall time.
    pub report: RunReport,
    /// Every chain's metrics, in declaration order.
    pub chains: Vec<ChainMetrics>,
    /// How the right-hand side was evaluated.
    pub path: EvaluationPath,
}

/// Runs `scenario` on `design` (no fault); `profile` replaces the built-in profile.
///
/// # Errors
/// A set with `thermal.enabled` (the heating runs in a mission,
/// [`crate::mission::run_design_mission`]); as [`run_declared`].
pub fn run_design_scenario(
    design: &Design,
    scenario: Scenario,
    profile: Option<&ProfileTable>,
    options: &SimulationOptions,
    trace: &mut dyn TraceSink,
) -> Result<ModelRun, EmaError> {
    let sets = design.parameters();
    for scope in sets.scopes() {
        crate::sanity::check_plain_run(sets.get(scope)?).map_err(|e| e.scoped(scope))?;
    }
    let setup = scenario_setup(scenario, profile)?;
    let declared = design.build(&BuildOptions::default())?;
    run_declared(
        &declared,
        scenario,
        &setup,
        options,
        &InputBindings::standard(),
        trace,
    )
}

/// Runs the declared model `declared` over `setup` (the metrics of `scenario`), its inputs
/// from `bindings` and its faults, every chain's metrics read on its own quantities; every
/// metric sample goes to `trace`.
///
/// # Errors
/// An input without a source or a binding to a name the model lacks; a run that cannot
/// start (a fixed step beyond stability, a step limit beyond the budget); a solver failure; a
/// diverged run; a metric that is not finite.
pub fn run_declared(
    declared: &DeclaredModel,
    scenario: Scenario,
    setup: &ScenarioSetup,
    options: &SimulationOptions,
    bindings: &InputBindings,
    trace: &mut dyn TraceSink,
) -> Result<ModelRun, EmaError> {
    let model = &declared.model;
    crate::sanity::check_before_model_run(model, setup, options)?;
    let inputs = ModelInputs::new(declared, setup.command.clone(), bindings)?;
    let system = DrivenModel::for_declared(declared, inputs);
    let mut chains = Vec::with_capacity(declared.chains.len());
    let mut accumulators = Vec::with_capacity(declared.chains.len());
    for chain in &declared.chains {
        let names = chain.metric_names(model)?;
        accumulators.push(MetricAccumulator::new(
            scenario,
            &setup.command,
            names.resolve(model)?,
        ));
        chains.push((chain.scope.clone(), names));
    }
    if accumulators.is_empty() {
        declared.first_chain()?;
    }
    trace.begin(model);
    let wants_signals = trace.wants_signals();
    let wants_samples = trace.wants_samples();
    let observer = ScenarioObserver {
        system: &system,
        accumulators: &mut accumulators,
        trace,
        wants_signals,
        wants_samples,
        derivative: vec![0.0; model.state_count()],
        signals: vec![0.0; model.signal_count()],
    };
    let bounds = crate::sanity::model_state_bounds(declared, &setup.command);
    let mut observer = crate::sanity::DivergenceWatch::new(bounds, observer);
    // The profile's nodes are jumps of the right-hand side only when a controller reads the
    // command's slope (velocity feed-forward); otherwise the solver steps across them.
    let options = SimulationOptions {
        command_rate_used: declared
            .chains
            .iter()
            .any(|c| c.parameters.controller.velocity_feedforward),
        ..*options
    };
    let started = Instant::now();
    let solved = solve_scenario_with_breakpoints(
        &system,
        setup,
        &declared.faults.onsets(),
        &options,
        &mut observer,
    );
    let solution = observer.verdict(solved)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let chains: Vec<ChainMetrics> = chains
        .into_iter()
        .zip(accumulators)
        .map(|((chain, names), accumulator)| ChainMetrics {
            chain,
            names,
            metrics: accumulator.finish(),
        })
        .collect();
    for chain in &chains {
        crate::sanity::check_metrics(&chain.metrics)?;
    }
    let metrics = chains
        .first()
        .map(|c| c.metrics)
        .ok_or_else(|| EmaError::InvalidOption {
            name: "model".into(),
            value: "no drive chain".into(),
            allowed: "a model with a drive chain, whose metrics the run reports".into(),
        })?;
    Ok(ModelRun {
        report: RunReport {
            metrics,
            statistics: solution.statistics,
            wall_time_s,
        },
        chains,
        path: system.evaluator().path(),
    })
}

/// What a run shows the solver: the metric grid feeds the metrics and the trace, the step
/// ends between grid points feed the maxima.
struct ScenarioObserver<'a> {
    system: &'a DrivenModel<ModelInputs>,
    accumulators: &'a mut [MetricAccumulator],
    trace: &'a mut dyn TraceSink,
    wants_signals: bool,
    wants_samples: bool,
    derivative: Vec<f64>,
    signals: Vec<f64>,
}

impl Observer for ScenarioObserver<'_> {
    fn observe(&mut self, time: f64, state: &[f64]) {
        let command = self.system.inputs().command().value_and_rate(time).0;
        for accumulator in self.accumulators.iter_mut() {
            accumulator.add(time, state, command);
        }
        if self.wants_signals {
            // The metrics need only the command; the signals' extra evaluation is for the
            // trace.
            let (derivative, signals) = (&mut self.derivative, &mut self.signals);
            let trace = &mut *self.trace;
            self.system.at_time(time, |inputs| {
                self.system
                    .evaluator()
                    .evaluate(state, inputs, derivative, signals);
                trace.record(time, state, inputs, signals);
            });
        } else if self.wants_samples {
            // A sink that reads no signal still sees every sample, without their evaluation.
            let trace = &mut *self.trace;
            self.system
                .at_time(time, |inputs| trace.record(time, state, inputs, &[]));
        }
    }

    fn observe_step(&mut self, time: f64, state: &[f64]) {
        let command = self.system.inputs().command().value_and_rate(time).0;
        for accumulator in self.accumulators.iter_mut() {
            accumulator.add_peaks(time, state, command);
        }
    }
}
