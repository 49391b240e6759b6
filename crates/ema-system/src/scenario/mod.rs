//! The spec's scenarios (`step`, `profile`), their metrics, and how a run is configured.
//!
//! Metrics are evaluated while the solver runs, from its dense output on a uniform grid
//! (0.1 ms for `step`, 1 ms for `profile`), so a run of any length needs constant memory.

use crate::command::{Command, ProfileTable};
use crate::design::{BuildOptions, DeclaredModel, Design};
use crate::error::{EmaError, format_number};
use crate::evaluation::{DrivenModel, EvaluationPath};
use crate::parameters::EmaParameters;
use crate::stimulus::{InputBindings, ModelInputs};
use ema_solver::integrate::{
    AdaptiveOptions, Automatic, DormandPrince, FixedStepOptions, Integrator, LinearSolver,
    LinearlyImplicit, LinearlyImplicitOptions, Observer, Problem, Rk4, Rosenbrock,
    RosenbrockOptions, Sampling, Solution, SolverError, Statistics, TrBdf2, TrBdf2Options,
};
use ema_solver::model::Model;
use ema_solver::system::OdeSystem;
use std::time::Instant;

/// Time of the step command, s.
pub const STEP_TIME: f64 = 0.1;
/// Height of the step command, m (1 mm).
pub const STEP_AMPLITUDE: f64 = 1e-3;
/// Simulated time of the step scenario, s.
pub const STEP_DURATION: f64 = 2.0;
/// Window of the residual peak-to-peak of the step, s.
pub const RESIDUAL_WINDOW: (f64, f64) = (1.5, 2.0);
/// Metric grid of the step scenario, s.
pub const STEP_SAMPLE_INTERVAL: f64 = 1e-4;
/// Metric grid of the profile scenario, s.
pub const PROFILE_SAMPLE_INTERVAL: f64 = 1e-3;
/// Half-width of the settling band, as a fraction of the step.
pub const SETTLING_BAND: f64 = 0.05;
/// Longest profile that is simulated, s (about 2.8 h): ten million metric samples on the 1 ms
/// grid, a CSV trace of about 3 GB. A longer table (or a time typed in ms) is refused before
/// the run rather than left to fill a disk.
pub const MAX_PROFILE_DURATION_S: f64 = 1e4;
/// Default step budget of [`SimulationOptions`] (accepted + rejected steps): 370 times the
/// reference profile's 135 000, twice what the step scenario needs with the most extreme
/// parameters tested (`structure.nut_mass = 1e-3` with `prsm.contact_stiffness = 1e12`:
/// 22.6 million), yet spent in about a minute (1.2–1.7 µs per step at the dev profile's
/// opt-level 1), so that no run with the defaults goes on for long. A run that needs more
/// fails with [`SolverError::StepBudgetExceeded`].
pub const DEFAULT_MAX_STEPS: usize = 50_000_000;

/// A scenario of the spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    /// 1 mm rod-position step at t = 0.1 s, 2 s simulated.
    Step,
    /// The command profile, linearly interpolated, over its length (40 s built in).
    Profile,
}

impl std::str::FromStr for Scenario {
    type Err = EmaError;
    fn from_str(text: &str) -> Result<Self, EmaError> {
        match text {
            "step" => Ok(Scenario::Step),
            "profile" => Ok(Scenario::Profile),
            other => Err(EmaError::InvalidOption {
                name: "scenario".into(),
                value: other.into(),
                allowed: "step | profile".into(),
            }),
        }
    }
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Scenario::Step => "step",
            Scenario::Profile => "profile",
        })
    }
}

/// Which integrator runs the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// The method is chosen per run (the default, [`ema_solver::integrate::Automatic`]):
    /// TR-BDF2 when the Jacobian at the start makes the run stiff over its span (the EMA's
    /// nut mode does for the 40 s profile), Dormand–Prince otherwise (the 2 s step); with
    /// the tolerances of [`SimulationOptions`].
    Auto,
    /// Dormand–Prince 5(4) with the tolerances of [`SimulationOptions`]; its converged
    /// tolerances are those of [`SimulationOptions::dormand_prince`].
    Adaptive,
    /// Classical RK4 with a fixed step, s.
    FixedStep(f64),
    /// The linearly implicit ROS34PW2 (L-stable W-method, order 3(2)) with the tolerances of
    /// [`SimulationOptions`]; its converged tolerances are those of
    /// [`SimulationOptions::rosenbrock`].
    Rosenbrock,
    /// TR-BDF2 (L-stable, order 2 with an embedded order-3 estimate, simplified Newton) with
    /// the tolerances of [`SimulationOptions`].
    TrBdf2,
    /// The fixed-step, linearly implicit, L-stable ROS2 with a new Jacobian every step, with a
    /// fixed step, s: one step per metric sample (1 ms for the profile) stays stable where RK4
    /// needs 0.1 ms.
    LinearlyImplicit(f64),
}

impl Method {
    /// The name `--method` and Python's `method=` take ([`crate::solver_choice`]).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Adaptive => "adaptive",
            Self::FixedStep(_) => "rk4",
            Self::Rosenbrock => "rosenbrock",
            Self::TrBdf2 => "trbdf2",
            Self::LinearlyImplicit(_) => "ros2",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How a scenario is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// The integrator.
    pub method: Method,
    /// Relative tolerance of the adaptive method.
    pub relative_tolerance: f64,
    /// Absolute tolerance of the adaptive method (states are SI: m, rad, A, V, N).
    pub absolute_tolerance: f64,
    /// Largest step, s.
    pub max_step: f64,
    /// Step budget (accepted + rejected; for the fixed-step method, checked before the run).
    pub max_steps: usize,
    /// Wall-clock budget, s (`None`: none; the step budget still bounds the run). A run that
    /// hits either budget fails with [`ema_solver::integrate::SolverError::StepBudgetExceeded`]
    /// or [`ema_solver::integrate::SolverError::WallClockExceeded`].
    pub wall_clock_limit_s: Option<f64>,
    /// Whether the right-hand side reads the command's slope (velocity feed-forward). Then the
    /// nodes of a profile are jumps of the right-hand side and the solver stops at each;
    /// otherwise they are kinks of a continuous command and it steps across them, stopping
    /// only where the command itself jumps. `true` by default (always correct);
    /// [`run_scenario`] sets it from the controller's parameters.
    pub command_rate_used: bool,
    /// How the implicit methods solve their iteration matrix: dense, sparse, or chosen from
    /// the model's size and structure (the default; the statistics' `sparse_factorisations`
    /// say which ran).
    pub linear_solver: LinearSolver,
}

impl Default for SimulationOptions {
    /// The automatic method at tolerances at which every reported metric is converged:
    /// tightening both tenfold changes none by more than 0.1 % (checked by a test): rtol 1e-3,
    /// atol 1e-6, no largest step (breakpoints and the metric grid's dense output need none).
    /// Step budget [`DEFAULT_MAX_STEPS`]; no wall-clock budget, so that whether a run succeeds
    /// does not depend on the machine (the `ema` command adds one).
    fn default() -> Self {
        Self {
            method: Method::Auto,
            relative_tolerance: 1e-3,
            absolute_tolerance: 1e-6,
            max_step: f64::INFINITY,
            max_steps: DEFAULT_MAX_STEPS,
            wall_clock_limit_s: None,
            command_rate_used: true,
            linear_solver: LinearSolver::Automatic,
        }
    }
}

/// Metrics of the `step` scenario.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepMetrics {
    /// (max xs − 1 mm) / 1 mm × 100 over the whole run, %.
    pub overshoot_percent: f64,
    /// max − min of xs over [1.5 s, 2.0 s], m.
    pub residual_p2p_m: f64,
    /// Time from 10 % to 90 % of the step on xs, s (None if 90 % is never reached).
    pub rise_time_s: Option<f64>,
    /// From the step to the last exit of xs from the ±5 % band, s (None if outside at the end).
    pub settling_time_s: Option<f64>,
}

/// Metrics of the `profile` scenario.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProfileMetrics {
    /// max |x_cmd − xr| on the 1 ms grid, m.
    pub max_error_m: f64,
    /// max error / (max − min of the command); written as `null` where it is undefined
    /// (a constant command).
    #[serde(serialize_with = "finite_or_null")]
    pub relative_error: f64,
    /// RMS of x_cmd − xr on the 1 ms grid, m.
    pub rms_error_m: f64,
    /// Largest |i|, A.
    pub peak_current_a: f64,
    /// Largest |ωm|, rad/s.
    pub peak_speed_rad_s: f64,
}

/// `value`, or `null` where it is not finite.
fn finite_or_null<S: serde::Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        serializer.serialize_f64(*value)
    } else {
        serializer.serialize_none()
    }
}

/// The metrics of either scenario (serialised as the scenario's own fields).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum Metrics {
    /// Of `step`.
    Step(StepMetrics),
    /// Of `profile`.
    Profile(ProfileMetrics),
}

/// One scenario run: its metrics and what the solver did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunReport {
    /// The scenario's metrics.
    pub metrics: Metrics,
    /// Steps and right-hand-side evaluations, as counted by the solver.
    pub statistics: Statistics,
    /// Wall-clock time of the solve, s.
    pub wall_time_s: f64,
}

/// Receives every metric sample of a run (time, state, inputs, signals): a CSV writer, a
/// plot, a test. The names of all three come from the model, given once by
/// [`TraceSink::begin`].
pub trait TraceSink {
    /// The run's model, before the first sample (its state, input and signal names).
    fn begin(&mut self, model: &Model) {
        let _ = model;
    }

    /// One sample: `inputs` and `signals` in the order of the model's names.
    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]);

    /// Whether the sink reads the signals: computing them costs one evaluation of the
    /// right-hand side per sample. A sink that does not is given an empty slice.
    fn wants_signals(&self) -> bool {
        true
    }

    /// Whether the sink reads the samples at all (one that drops everything does not, and is
    /// not called).
    fn wants_samples(&self) -> bool {
        true
    }
}

impl<F: FnMut(f64, &[f64], &[f64], &[f64])> TraceSink for F {
    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]) {
        self(time, state, inputs, signals)
    }
}

/// A trace sink that drops everything.
pub struct NoTrace;

impl TraceSink for NoTrace {
    fn record(&mut self, _time: f64, _state: &[f64], _inputs: &[f64], _signals: &[f64]) {}

    fn wants_signals(&self) -> bool {
        false
    }

    fn wants_samples(&self) -> bool {
        false
    }
}

/// Which states the metrics read, by name: the reference EMA's by default; a variant names
/// its own (`left.rod_position`).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct MetricNames {
    /// The surface travel of the step metrics.
    pub surface_position: String,
    /// The rod position of the tracking error.
    pub rod_position: String,
    /// The motor current of the peak current.
    pub current: String,
    /// The motor speed of the peak speed.
    pub motor_speed: String,
}

impl Default for MetricNames {
    fn default() -> Self {
        Self {
            surface_position: "surface_position".into(),
            rod_position: "rod_position".into(),
            current: "motor_current".into(),
            motor_speed: "motor_speed".into(),
        }
    }
}

/// [`MetricNames`] resolved to state indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricStates {
    surface_position: usize,
    rod_position: usize,
    current: usize,
    motor_speed: usize,
}

impl MetricNames {
    /// The states of any `system` these names denote, looked up by its state names (for a
    /// system written by hand, such as a reference implementation).
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] naming a state the system does not have.
    pub fn resolve_system<S: OdeSystem + ?Sized>(
        &self,
        system: &S,
    ) -> Result<MetricStates, EmaError> {
        let find = |name: &str| {
            (0..system.dimension())
                .find(|&i| system.state_name(i) == name)
                .ok_or_else(|| EmaError::InvalidOption {
                    name: "metric state".into(),
                    value: name.into(),
                    allowed: "a state of the system".into(),
                })
        };
        Ok(MetricStates {
            surface_position: find(&self.surface_position)?,
            rod_position: find(&self.rod_position)?,
            current: find(&self.current)?,
            motor_speed: find(&self.motor_speed)?,
        })
    }

    /// The states of `model` these names denote.
    ///
    /// # Errors
    /// [`EmaError::Model`] naming a state the model does not have (with the nearest name).
    pub fn resolve(&self, model: &Model) -> Result<MetricStates, EmaError> {
        Ok(MetricStates {
            surface_position: model.state_index(&self.surface_position)?,
            rod_position: model.state_index(&self.rod_position)?,
            current: model.state_index(&self.current)?,
            motor_speed: model.state_index(&self.motor_speed)?,
        })
    }
}

/// What a scenario integrates: its command, its end time and its metric grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSetup {
    /// The rod-position command.
    pub command: Command,
    /// End of the run (it starts at 0 s from rest), s.
    pub end_time: f64,
    /// Interval of the metric grid, s.
    pub sample_interval: f64,
}

/// The setup of `scenario`; `profile` replaces the built-in profile.
pub fn scenario_setup(
    scenario: Scenario,
    profile: Option<&ProfileTable>,
) -> Result<ScenarioSetup, EmaError> {
    let setup = match scenario {
        Scenario::Step => ScenarioSetup {
            command: Command::Step {
                time: STEP_TIME,
                amplitude: STEP_AMPLITUDE,
            },
            end_time: STEP_DURATION,
            sample_interval: STEP_SAMPLE_INTERVAL,
        },
        Scenario::Profile => {
            let table = match profile {
                Some(table) => table.clone(),
                None => ProfileTable::builtin()?,
            };
            let end_time = table.end_time();
            ScenarioSetup {
                command: Command::Profile(table),
                end_time,
                sample_interval: PROFILE_SAMPLE_INTERVAL,
            }
        }
    };
    if !(setup.end_time > 0.0 && setup.end_time <= MAX_PROFILE_DURATION_S) {
        return Err(EmaError::InvalidOption {
            name: "profile end time".into(),
            value: format!(
                "{} s",
                crate::error::format_distinct(setup.end_time, MAX_PROFILE_DURATION_S)
            ),
            allowed: format!(
                "> 0 s and at most {} s (the run starts at 0 s; are the times in seconds?)",
                format_number(MAX_PROFILE_DURATION_S)
            ),
        });
    }
    Ok(setup)
}

impl SimulationOptions {
    /// The options of [`Method::Adaptive`] (Dormand–Prince) at which every metric is converged
    /// (tightening both tolerances tenfold changes none by more than 0.5 %, checked by a
    /// test): rtol 1e-6, atol 1e-9, largest step 1 ms.
    pub fn dormand_prince() -> Self {
        Self {
            method: Method::Adaptive,
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-9,
            max_step: 1e-3,
            ..Self::default()
        }
    }

    /// The options of [`Method::TrBdf2`]: those of the default, with the method named.
    pub fn trbdf2() -> Self {
        Self {
            method: Method::TrBdf2,
            ..Self::default()
        }
    }

    /// The options of [`Method::Rosenbrock`] at which every metric is converged (tightening
    /// both tolerances tenfold changes none by more than 0.5 %, checked by a test): rtol 3e-4,
    /// atol 3e-7, no largest step (the command's breakpoints bound it).
    pub fn rosenbrock() -> Self {
        Self {
            method: Method::Rosenbrock,
            relative_tolerance: 3e-4,
            absolute_tolerance: 3e-7,
            max_step: f64::INFINITY,
            ..Self::default()
        }
    }

    /// The Dormand–Prince options these simulation options describe.
    pub fn adaptive_options(&self) -> AdaptiveOptions {
        AdaptiveOptions {
            relative_tolerance: self.relative_tolerance,
            absolute_tolerance: self.absolute_tolerance,
            max_step: self.max_step,
            initial_step: None,
            max_steps: self.max_steps,
            wall_clock_limit_s: self.wall_clock_limit_s,
        }
    }
}

/// Solves `system` from rest over the setup's span, with the command's breakpoints, by the
/// method of `options`, showing `observer` the setup's uniform metric grid. [`run_declared`]
/// does this for any declared model; any other system (a reference implementation) is
/// solved exactly the same way, its metrics read by [`MetricNames`].
pub fn solve_scenario<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    system: &S,
    setup: &ScenarioSetup,
    options: &SimulationOptions,
    observer: &mut O,
) -> Result<Solution, EmaError> {
    solve_scenario_with_breakpoints(system, setup, &[], options, observer)
}

/// [`solve_scenario`] with the instants `extra_breakpoints` (s; a fault's onset) where the
/// right-hand side also jumps, besides the command's.
pub fn solve_scenario_with_breakpoints<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    system: &S,
    setup: &ScenarioSetup,
    extra_breakpoints: &[f64],
    options: &SimulationOptions,
    observer: &mut O,
) -> Result<Solution, EmaError> {
    let initial = vec![0.0; system.dimension()];
    let span = (0.0, setup.end_time);
    solve_scenario_span(
        system,
        setup,
        span,
        &initial,
        extra_breakpoints,
        options,
        observer,
    )
}

/// [`solve_scenario_with_breakpoints`] over `(start_time, end_time)` from `initial` (a run
/// resumed at an instant where its driver changes an input, such as a sensor's sample).
pub fn solve_scenario_span<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    system: &S,
    setup: &ScenarioSetup,
    (start_time, end_time): (f64, f64),
    initial: &[f64],
    extra_breakpoints: &[f64],
    options: &SimulationOptions,
    observer: &mut O,
) -> Result<Solution, EmaError> {
    if let Method::FixedStep(step) | Method::LinearlyImplicit(step) = options.method {
        // The fixed-step methods' step count is known: refuse at once rather than after
        // spending the whole budget.
        let needed = ((end_time - start_time) / step).ceil();
        if step.is_finite() && step > 0.0 && needed > options.max_steps as f64 {
            return Err(EmaError::Solver(SolverError::StepBudgetExceeded {
                time: start_time,
                step,
                max_steps: options.max_steps,
            }));
        }
    }
    let mut breakpoints = setup.command.discontinuities(options.command_rate_used);
    if !extra_breakpoints.is_empty() {
        breakpoints.extend(
            extra_breakpoints
                .iter()
                .filter(|&&t| t > start_time && t < end_time),
        );
        breakpoints.sort_by(f64::total_cmp);
        breakpoints.dedup();
    }
    let problem = Problem {
        start_time,
        end_time,
        initial_state: initial,
        breakpoints: &breakpoints,
    };
    // The grid for every metric, and every accepted step's end for the maxima (spec §6: a
    // peak between two grid points is not missed). An observer that ignores step ends sees
    // the grid alone.
    let sampling = Sampling::UniformAndSteps {
        interval: setup.sample_interval,
    };
    let adaptive = options.adaptive_options();
    Ok(match options.method {
        Method::Auto => Automatic::with_linear_solver(adaptive, options.linear_solver)?
            .solve(system, &problem, &sampling, observer)?,
        Method::Adaptive => {
            DormandPrince::new(adaptive)?.solve(system, &problem, &sampling, observer)?
        }
        Method::FixedStep(step) => Rk4::new(FixedStepOptions {
            step,
            max_steps: options.max_steps,
            wall_clock_limit_s: options.wall_clock_limit_s,
        })?
        .solve(system, &problem, &sampling, observer)?,
        Method::LinearlyImplicit(step) => LinearlyImplicit::new(LinearlyImplicitOptions {
            step,
            max_steps: options.max_steps,
            wall_clock_limit_s: options.wall_clock_limit_s,
            // A Jacobian kept for 5 or more 1 ms steps lets the EMA diverge (the contact and
            // the friction band change it): a new one every step.
            jacobian_interval: Some(1),
        })?
        .solve(system, &problem, &sampling, observer)?,
        Method::Rosenbrock => Rosenbrock::new(RosenbrockOptions {
            // The scenarios' breakpoints are the command's nodes: the command enters the
            // right-hand side additively, so ∂f/∂x does not change there and the Jacobian is
            // kept across them.
            refresh_jacobian_at_breakpoints: false,
            linear_solver: options.linear_solver,
            ..RosenbrockOptions::from_adaptive(&adaptive)
        })?
        .solve(system, &problem, &sampling, observer)?,
        Method::TrBdf2 => TrBdf2::new(TrBdf2Options {
            linear_solver: options.linear_solver,
            ..TrBdf2Options::from_adaptive(&adaptive)
        })?
        .solve(system, &problem, &sampling, observer)?,
    })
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

/// A scenario's metrics, accumulated sample by sample from the metric grid (constant memory).
pub struct MetricAccumulator {
    states: MetricStates,
    kind: AccumulatorKind,
}

enum AccumulatorKind {
    Step(StepAccumulator),
    Profile(ProfileAccumulator),
}

impl MetricAccumulator {
    /// An empty accumulator for `scenario` following `command`, reading `states`.
    pub fn new(scenario: Scenario, command: &Command, states: MetricStates) -> Self {
        let kind = match scenario {
            Scenario::Step => AccumulatorKind::Step(StepAccumulator::new()),
            Scenario::Profile => AccumulatorKind::Profile(ProfileAccumulator::new(command.range())),
        };
        Self { states, kind }
    }

    /// One sample: the state at `time` and the command there (m).
    pub fn add(&mut self, time: f64, state: &[f64], position_command: f64) {
        let read = |i: usize| state.get(i).copied().unwrap_or(f64::NAN);
        let s = self.states;
        match &mut self.kind {
            AccumulatorKind::Step(a) => a.add(time, read(s.surface_position)),
            AccumulatorKind::Profile(a) => a.add(
                position_command - read(s.rod_position),
                read(s.current),
                read(s.motor_speed),
            ),
        }
    }

    /// The end of an accepted step between grid points: only the maxima see it (overshoot,
    /// the residual window's extremes, max error, peak current and speed), not the grid's
    /// crossings, settling or RMS.
    pub fn add_peaks(&mut self, time: f64, state: &[f64], position_command: f64) {
        let read = |i: usize| state.get(i).copied().unwrap_or(f64::NAN);
        let s = self.states;
        match &mut self.kind {
            AccumulatorKind::Step(a) => a.add_peak(time, read(s.surface_position)),
            AccumulatorKind::Profile(a) => a.add_peaks(
                position_command - read(s.rod_position),
                read(s.current),
                read(s.motor_speed),
            ),
        }
    }

    /// The metrics.
    pub fn finish(self) -> Metrics {
        match self.kind {
            AccumulatorKind::Step(a) => Metrics::Step(a.finish()),
            AccumulatorKind::Profile(a) => Metrics::Profile(a.finish()),
        }
    }
}

/// Step metrics from the surface travel, sample by sample.
#[derive(Debug, Clone)]
pub struct StepAccumulator {
    maximum: f64,
    residual_min: f64,
    residual_max: f64,
    previous: Option<(f64, f64)>,
    rise_start: Option<f64>,
    rise_end: Option<f64>,
    /// Time of the first sample back inside the band after the last one outside it.
    settled_since: Option<f64>,
}

impl StepAccumulator {
    fn new() -> Self {
        Self {
            maximum: f64::NEG_INFINITY,
            residual_min: f64::INFINITY,
            residual_max: f64::NEG_INFINITY,
            previous: None,
            rise_start: None,
            rise_end: None,
            settled_since: None,
        }
    }

    fn add_peak(&mut self, time: f64, surface: f64) {
        self.maximum = self.maximum.max(surface);
        if time >= RESIDUAL_WINDOW.0 - 1e-12 && time <= RESIDUAL_WINDOW.1 + 1e-12 {
            self.residual_min = self.residual_min.min(surface);
            self.residual_max = self.residual_max.max(surface);
        }
    }

    fn add(&mut self, time: f64, surface: f64) {
        self.maximum = self.maximum.max(surface);
        if time >= RESIDUAL_WINDOW.0 - 1e-12 && time <= RESIDUAL_WINDOW.1 + 1e-12 {
            self.residual_min = self.residual_min.min(surface);
            self.residual_max = self.residual_max.max(surface);
        }
        if let Some((t0, x0)) = self.previous {
            let crossing = |level: f64| -> Option<f64> {
                (x0 < level && surface >= level)
                    .then(|| t0 + (level - x0) / (surface - x0) * (time - t0))
            };
            if self.rise_start.is_none() {
                self.rise_start = crossing(0.1 * STEP_AMPLITUDE);
            }
            if self.rise_end.is_none() {
                self.rise_end = crossing(0.9 * STEP_AMPLITUDE);
            }
        }
        let inside = (surface - STEP_AMPLITUDE).abs() <= SETTLING_BAND * STEP_AMPLITUDE;
        if !inside {
            self.settled_since = None;
        } else if self.settled_since.is_none() {
            self.settled_since = Some(time);
        }
        self.previous = Some((time, surface));
    }

    fn finish(self) -> StepMetrics {
        StepMetrics {
            overshoot_percent: (self.maximum - STEP_AMPLITUDE) / STEP_AMPLITUDE * 100.0,
            residual_p2p_m: (self.residual_max - self.residual_min).max(0.0),
            rise_time_s: match (self.rise_start, self.rise_end) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            },
            settling_time_s: self.settled_since.map(|t| (t - STEP_TIME).max(0.0)),
        }
    }
}

/// Profile metrics from the rod position, current and speed, sample by sample.
#[derive(Debug, Clone)]
pub struct ProfileAccumulator {
    command_range: f64,
    max_error: f64,
    sum_squared_error: f64,
    samples: usize,
    peak_current: f64,
    peak_speed: f64,
}

impl ProfileAccumulator {
    fn new((low, high): (f64, f64)) -> Self {
        Self {
            command_range: high - low,
            max_error: 0.0,
            sum_squared_error: 0.0,
            samples: 0,
            peak_current: 0.0,
            peak_speed: 0.0,
        }
    }

    fn add(&mut self, error: f64, current: f64, speed: f64) {
        self.sum_squared_error += error * error;
        self.samples += 1;
        self.add_peaks(error, current, speed);
    }

    fn add_peaks(&mut self, error: f64, current: f64, speed: f64) {
        self.max_error = self.max_error.max(error.abs());
        self.peak_current = self.peak_current.max(current.abs());
        self.peak_speed = self.peak_speed.max(speed.abs());
    }

    fn finish(self) -> ProfileMetrics {
        ProfileMetrics {
            max_error_m: self.max_error,
            relative_error: if self.command_range > 0.0 {
                self.max_error / self.command_range
            } else {
                f64::NAN
            },
            rms_error_m: (self.sum_squared_error / self.samples.max(1) as f64).sqrt(),
            peak_current_a: self.peak_current,
            peak_speed_rad_s: self.peak_speed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_accumulator_on_a_known_trace() {
        // A first-order rise x = A(1 − e^{−(t−0.1)/τ}) has no overshoot, rise time τ·ln 9 and
        // settling time τ·ln 20.
        let tau = 0.05;
        let mut acc = StepAccumulator::new();
        let mut k = 0;
        loop {
            let t = k as f64 * STEP_SAMPLE_INTERVAL;
            if t > STEP_DURATION + 1e-12 {
                break;
            }
            let x = if t < STEP_TIME {
                0.0
            } else {
                STEP_AMPLITUDE * (1.0 - (-(t - STEP_TIME) / tau).exp())
            };
            acc.add(t, x);
            k += 1;
        }
        let m = acc.finish();
        assert!(m.overshoot_percent <= 0.0 && m.overshoot_percent > -1e-6);
        assert!((m.rise_time_s.unwrap() - tau * 9f64.ln()).abs() < 2e-6);
        assert!((m.settling_time_s.unwrap() - tau * 20f64.ln()).abs() < 1.1e-4);
        assert!(m.residual_p2p_m < 1e-15);
    }

    #[test]
    fn maxima_see_the_step_ends_between_grid_points_and_nothing_else_does() {
        // A surface that peaks between two grid samples: the grid alone misses the peak.
        let mut grid_only = StepAccumulator::new();
        let mut with_steps = StepAccumulator::new();
        for (t, x) in [(0.0, 0.0), (1.6, STEP_AMPLITUDE), (1.7, STEP_AMPLITUDE)] {
            grid_only.add(t, x);
            with_steps.add(t, x);
        }
        with_steps.add_peak(1.65, 1.2 * STEP_AMPLITUDE);
        let (a, b) = (grid_only.finish(), with_steps.finish());
        assert!(a.overshoot_percent.abs() < 1e-9);
        assert!((b.overshoot_percent - 20.0).abs() < 1e-9);
        assert!((b.residual_p2p_m - 0.2 * STEP_AMPLITUDE).abs() < 1e-15);
        // Crossings and settling come from the grid alone.
        assert_eq!(a.rise_time_s, b.rise_time_s);
        assert_eq!(a.settling_time_s, b.settling_time_s);

        let mut profile = ProfileAccumulator::new((0.0, 1.0));
        profile.add(0.1, 2.0, 3.0);
        profile.add_peaks(-0.4, -5.0, 1.0);
        let m = profile.finish();
        assert_eq!(
            (m.max_error_m, m.peak_current_a, m.peak_speed_rad_s),
            (0.4, 5.0, 3.0)
        );
        // The RMS is over the grid: one sample of 0.1.
        assert!((m.rms_error_m - 0.1).abs() < 1e-15);
    }

    #[test]
    fn unsettled_step_reports_none() {
        let mut acc = StepAccumulator::new();
        acc.add(0.0, 0.0);
        acc.add(1.0, 2.0 * STEP_AMPLITUDE);
        let m = acc.finish();
        assert_eq!(m.settling_time_s, None);
        assert!((m.overshoot_percent - 100.0).abs() < 1e-9);
    }

    #[test]
    fn scenario_names_parse() {
        assert_eq!("step".parse::<Scenario>().unwrap(), Scenario::Step);
        assert_eq!("profile".parse::<Scenario>().unwrap(), Scenario::Profile);
        assert!(
            "ramp"
                .parse::<Scenario>()
                .unwrap_err()
                .to_string()
                .contains("step | profile")
        );
    }
}
