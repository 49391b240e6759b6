//! The subcommands: each parses its options into library calls and prints the result.

use clap::Args;
use ema_solver::integrate::SolverError;
use ema_system::design::Design;
use ema_system::error::{format_number, shown};
use ema_system::model_file::ModelFile;
use ema_system::output::{CsvTrace, RunInputs};
use ema_system::sanity::relative_error_undefined_reason;
use ema_system::sweep::scenario_metrics;
use ema_system::{
    EmaError, EmaParameters, Method, Metrics, NoTrace, ProfileTable, RunReport, Scenario,
    SimulationOptions, TraceSink,
};
use serde_json::{Value, json};
use std::path::PathBuf;

/// Any error a command returns.
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

/// `--model FILE`, `--config FILE` and repeatable `--set KEY=VALUE`, shared by every command.
#[derive(Debug, Args, Clone, Default)]
pub struct ParameterArgs {
    /// A model file (docs/models.md, e.g. models/redundant_pair.toml) instead of the
    /// reference actuator; the keys of --config and --set are then scoped by the model's
    /// parameter sets (`--set right.prsm.clearance=5e-5`; `[right.prsm]` in a file).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// A (partial) TOML parameter file over the defaults (with --model: the shared set's
    /// sections at the top, `[right.prsm]` for a set's).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one parameter by its dotted key, e.g. `--set prsm.clearance=5e-5`
    /// (repeatable, applied after --config; with --model, scoped: `right.prsm.clearance=5e-5`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
}

impl ParameterArgs {
    /// The reference's parameters: the defaults, then the file, then each setting in order,
    /// validated as a whole. Refused with `--model`, whose parameters are sets
    /// ([`ParameterArgs::design`]).
    pub fn load(&self) -> Result<EmaParameters, EmaError> {
        if let Some(model) = &self.model {
            return Err(EmaError::InvalidOption {
                name: "--model".into(),
                value: model.display().to_string(),
                allowed: "no model file for this command: it runs the reference actuator only"
                    .into(),
            });
        }
        EmaParameters::from_layers(self.config.as_deref(), &self.settings)
    }

    /// What the command runs: the model file's design with --config and --set applied to its
    /// sets, or the reference on the layered parameters.
    pub fn design(&self) -> Result<Design, EmaError> {
        let Some(path) = &self.model else {
            return Ok(Design::reference(&self.load()?));
        };
        let file = ModelFile::load(path)?;
        let mut sets = file.parameters().clone();
        if let Some(config) = &self.config {
            sets.merge_toml_file(config)?;
        }
        let sets = sets.with_settings(&self.settings)?;
        Ok(file.design().with_parameters(sets))
    }

    /// The run's inputs so far: the model file and the parameter file, if any.
    pub fn inputs(&self) -> RunInputs {
        let mut inputs = RunInputs::new();
        if let Some(model) = &self.model {
            inputs.add("model file", model);
        }
        if let Some(config) = &self.config {
            inputs.add("parameter file", config);
        }
        inputs
    }
}

/// Options of `ema params`.
#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    parameters: ParameterArgs,
}

/// Prints the parameter set as commented TOML (every set of a model file, scoped).
pub fn params(args: &ParamsArgs) -> Result<(), CliError> {
    if args.parameters.model.is_some() {
        let design = args.parameters.design()?;
        out!("{}", design.parameters().to_commented_toml()?);
    } else {
        let parameters = args.parameters.load()?;
        out!("{}", parameters.to_commented_toml()?);
    }
    Ok(())
}

/// Wall-clock budget of every run the command line starts (each point of a sweep), s, unless
/// `--time-limit` says otherwise: five minutes, about five times what the default step budget
/// takes here, so that it only stops what the step budget cannot bound in time — a slow or
/// overloaded machine, a long profile written to a slow disk — with an error that says so,
/// instead of appearing to hang.
pub const DEFAULT_TIME_LIMIT_S: f64 = 300.0;

/// Integrator options shared by the commands that simulate.
#[derive(Debug, Args, Clone)]
pub struct SolverArgs {
    /// Integration method: `auto` (chosen per run: TR-BDF2 when the run is stiff, else
    /// Dormand–Prince), `adaptive` (Dormand–Prince 5(4)), `trbdf2` (L-stable TR-BDF2),
    /// `rosenbrock` (linearly implicit ROS34PW2), `rk4` (fixed step) or `ros2` (fixed-step,
    /// linearly implicit, L-stable; stable at a 1 ms step).
    #[arg(long, default_value = "auto")]
    pub method: String,
    /// Relative tolerance of the adaptive methods (default 1e-3; 1e-6 with adaptive, 3e-4 with
    /// rosenbrock).
    #[arg(long, allow_hyphen_values = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the adaptive methods, SI units of the states (default 1e-6; 1e-9
    /// with adaptive, 3e-7 with rosenbrock).
    #[arg(long, allow_hyphen_values = true)]
    pub atol: Option<f64>,
    /// Largest step of the adaptive methods, s (default none; 1e-3 with adaptive).
    #[arg(long, allow_hyphen_values = true)]
    pub max_step: Option<f64>,
    /// Step of the fixed-step methods (`rk4`, `ros2`), s.
    #[arg(long, default_value_t = 1e-4, allow_hyphen_values = true)]
    pub fixed_step: f64,
    /// Step budget, accepted + rejected steps (default 50000000); the run fails with an error
    /// saying so beyond it.
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// Wall-clock budget of each run, s (default 300; `inf` for none); the run fails with an
    /// error saying so beyond it.
    #[arg(long, allow_hyphen_values = true)]
    pub time_limit: Option<f64>,
}

impl SolverArgs {
    /// The simulation options these arguments describe, unchecked (the solver checks them
    /// again); see [`SolverArgs::try_options`].
    pub fn options(&self) -> SimulationOptions {
        let defaults = match self.method.as_str() {
            "rosenbrock" => SimulationOptions::rosenbrock(),
            "adaptive" => SimulationOptions::dormand_prince(),
            _ => SimulationOptions::default(),
        };
        SimulationOptions {
            method: match self.method.as_str() {
                "rk4" => Method::FixedStep(self.fixed_step),
                "ros2" => Method::LinearlyImplicit(self.fixed_step),
                "rosenbrock" => Method::Rosenbrock,
                "trbdf2" => Method::TrBdf2,
                "adaptive" => Method::Adaptive,
                _ => Method::Auto,
            },
            relative_tolerance: self.rtol.unwrap_or(defaults.relative_tolerance),
            absolute_tolerance: self.atol.unwrap_or(defaults.absolute_tolerance),
            max_step: self.max_step.unwrap_or(defaults.max_step),
            max_steps: self.max_steps.unwrap_or(defaults.max_steps),
            wall_clock_limit_s: Some(self.time_limit.unwrap_or(DEFAULT_TIME_LIMIT_S)),
            ..defaults
        }
    }

    /// The simulation options, each checked against its allowed range; errors name the
    /// option as it is written on the command line.
    pub fn try_options(&self) -> Result<SimulationOptions, EmaError> {
        let bad = |name: &str, value: String, allowed: &str| EmaError::InvalidOption {
            name: name.to_owned(),
            value,
            allowed: allowed.to_owned(),
        };
        if !["auto", "adaptive", "trbdf2", "rosenbrock", "rk4", "ros2"]
            .contains(&self.method.as_str())
        {
            return Err(bad(
                "--method",
                self.method.clone(),
                "adaptive | rosenbrock | rk4 | auto | trbdf2 | ros2",
            ));
        }
        let positive = |name: &str, value: Option<f64>, allowed: &str| match value {
            Some(v) if !(v > 0.0 && v.is_finite()) => Err(bad(name, format_number(v), allowed)),
            _ => Ok(()),
        };
        positive("--rtol", self.rtol, "finite and > 0")?;
        positive(
            "--atol",
            self.atol,
            "finite and > 0 (SI units of the states)",
        )?;
        positive("--fixed-step", Some(self.fixed_step), "finite and > 0 s")?;
        if let Some(v) = self.max_step
            && (v.is_nan() || v <= 0.0)
        {
            return Err(bad("--max-step", format_number(v), "> 0 s (may be inf)"));
        }
        if self.max_steps == Some(0) {
            return Err(bad("--max-steps", "0".into(), ">= 1"));
        }
        if let Some(v) = self.time_limit
            && (v.is_nan() || v <= 0.0)
        {
            return Err(bad(
                "--time-limit",
                format_number(v),
                "> 0 s (inf for no limit)",
            ));
        }
        Ok(self.options())
    }
}

/// A library error with a hint of what to do about it (which option raises the budget that
/// was hit): `ERROR; HINT` on one line.
#[derive(Debug)]
pub struct Hinted {
    error: EmaError,
    hint: String,
}

impl std::fmt::Display for Hinted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}; {}", self.error, self.hint)
    }
}

impl std::error::Error for Hinted {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.error)
    }
}

/// `error`, with a hint when it is a solver failure that an option can do something about,
/// and the library's names of the solver options replaced by their flags.
pub fn with_hint(error: EmaError, options: &SimulationOptions) -> CliError {
    let error = match error {
        EmaError::InvalidOption {
            name,
            value,
            allowed,
        } => EmaError::InvalidOption {
            name: match name.as_str() {
                "max_step" => "--max-step".to_owned(),
                "fixed_step" => "--fixed-step".to_owned(),
                _ => name,
            },
            value,
            allowed,
        },
        other => other,
    };
    if let EmaError::Diverged { .. } = error.root() {
        let hint = match options.method {
            Method::FixedStep(_) | Method::LinearlyImplicit(_) => {
                "use a smaller --fixed-step, or --method trbdf2"
            }
            Method::Auto | Method::Adaptive | Method::Rosenbrock | Method::TrBdf2 => {
                "tighten --rtol/--atol, or try --method trbdf2; check the parameters for \
                 extreme values"
            }
        };
        return Box::new(Hinted {
            error,
            hint: hint.to_owned(),
        });
    }
    let hint = match error.solver_error() {
        Some(stall) if ema_system::sanity::is_round_off_stall(stall) => Some(
            "raising --max-steps will not help: loosen --rtol/--atol, or check the parameters \
             for an extreme stiffness or mass"
                .to_owned(),
        ),
        Some(SolverError::StepBudgetExceeded { .. }) => Some(format!(
            "raise the budget with --max-steps (now {})",
            options.max_steps
        )),
        Some(SolverError::WallClockExceeded { .. }) => Some(format!(
            "raise the budget with --time-limit SECONDS (default {DEFAULT_TIME_LIMIT_S} s, \
             `inf` for none)"
        )),
        Some(SolverError::StepSizeUnderflow { .. }) => Some(
            "the tolerances cannot be met in floating point: loosen --rtol/--atol, or check \
             the parameters for an extreme stiffness or mass"
                .to_owned(),
        ),
        Some(SolverError::NonFiniteState { .. }) => Some(match options.method {
            Method::FixedStep(_) | Method::LinearlyImplicit(_) => {
                "the fixed step is probably too large for this system: use a smaller \
                 --fixed-step or --method auto"
                    .to_owned()
            }
            Method::Auto | Method::Adaptive | Method::Rosenbrock | Method::TrBdf2 => {
                "the model diverged: check the parameters for extreme values".to_owned()
            }
        }),
        _ => None,
    };
    match hint {
        Some(hint) => Box::new(Hinted { error, hint }),
        None => Box::new(error),
    }
}

/// Options of `ema simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The scenario: `step` (1 mm at 0.1 s, 2 s) or `profile` (the command profile).
    #[arg(long)]
    scenario: String,
    /// A command profile CSV (time in s, command in mm) instead of the built-in one.
    #[arg(long, value_name = "FILE")]
    profile: Option<PathBuf>,
    /// Write the time series (time, every state, command, demands, forces) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Print the metrics as one JSON object.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    parameters: ParameterArgs,
    #[command(flatten)]
    solver: SolverArgs,
    #[command(flatten)]
    mission: crate::fault_command::MissionArgs,
}

/// Runs a scenario and prints its metrics: of the reference, or of `--model`'s design with
/// every chain's metrics.
pub fn simulate(args: &SimulateArgs, verbose: bool) -> Result<(), CliError> {
    let scenario: Scenario = args.scenario.parse()?;
    if let (Scenario::Step, Some(_)) = (scenario, &args.profile) {
        return Err(EmaError::InvalidOption {
            name: "--profile".into(),
            value: shown(
                &args
                    .profile
                    .as_deref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default(),
            ),
            allowed: "only with --scenario profile (the step scenario does not read a profile)"
                .into(),
        }
        .into());
    }
    let mut inputs = args.parameters.inputs();
    if let Some(profile) = &args.profile {
        inputs.add("command profile", profile);
    }
    let config = args.parameters.config.as_deref();
    let design = args.parameters.design()?;
    let sets = design.parameters();
    let heated = sets
        .scopes()
        .filter_map(|scope| sets.get(scope).ok())
        .any(|set| set.thermal.enabled);
    // The faults are read first: a gust file they name is an input too. A parameter set with
    // the thermal network on is a mission run, as `--thermal` is.
    let faults = if args.mission.is_mission(config)? || heated {
        Some(args.mission.schedule(config)?)
    } else {
        None
    };
    for fault in faults.iter().flat_map(|f| f.faults()) {
        if let ema_system::faults::FaultKind::Gust(gust) = &fault.kind
            && let Some(path) = gust.path()
        {
            inputs.add("gust file", path);
        }
    }
    if let Some(out) = &args.out {
        inputs.check(out)?;
    }
    let profile = args
        .profile
        .as_deref()
        .map(ProfileTable::from_path)
        .transpose()?;
    let options = args.solver.try_options()?;
    if let Some(faults) = faults {
        let mission = args.mission.options();
        let run = |trace: &mut dyn TraceSink| {
            ema_system::mission::run_design_mission(
                &design,
                scenario,
                profile.as_ref(),
                &faults,
                &options,
                &mission,
                trace,
            )
            .map_err(|e| with_hint(e, &options))
        };
        let report = traced(&args.out, &inputs, run)?;
        if verbose {
            crate::report(&format!(
                "evaluation: {}; {}",
                report.path,
                linear_solver_used(&report.statistics)
            ));
        }
        if args.json {
            let json = crate::fault_command::mission_json(&report);
            outln!("{}", serde_json::to_string_pretty(&json)?);
        } else {
            let threshold = mission.detection_threshold;
            out!(
                "{}",
                crate::fault_command::mission_text(scenario, &report, threshold)
            );
        }
        return Ok(());
    }
    let run = |trace: &mut dyn TraceSink| {
        ema_system::scenario::run_design_scenario(
            &design,
            scenario,
            profile.as_ref(),
            &options,
            trace,
        )
        .map_err(|e| with_hint(e, &options))
    };
    let run = traced(&args.out, &inputs, run)?;
    if verbose {
        // The run built the same evaluator from the same declared model.
        let declared = design.build(&ema_system::design::BuildOptions::default())?;
        let evaluator = ema_system::evaluation::Evaluator::for_declared(&declared);
        crate::report(&format!(
            "evaluation: {} ({}); {}",
            evaluator.path(),
            evaluator.path_reason(),
            linear_solver_used(&run.report.statistics)
        ));
    }
    let several = run.chains.len() > 1;
    if args.json {
        let mut object = report_json(&run.report);
        if several && let Value::Object(map) = &mut object {
            let chains: serde_json::Map<String, Value> = run
                .chains
                .iter()
                .map(|c| (c.chain.clone(), metrics_json(&c.metrics)))
                .collect();
            map.insert("chains".into(), Value::Object(chains));
        }
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        out!("{}", report_text(scenario, &run.report));
        if several {
            for chain in &run.chains {
                let report = RunReport {
                    metrics: chain.metrics,
                    ..run.report
                };
                let text = report_text(scenario, &report);
                // The chain's metrics, without the scenario line and the solver's.
                outln!("chain {}", chain.chain);
                for line in text
                    .lines()
                    .skip(1)
                    .filter(|l| !l.trim_start().starts_with("solver"))
                {
                    outln!("{line}");
                }
            }
        }
    }
    Ok(())
}

/// Runs `run` with the trace of `--out` (written whole under a temporary name, then committed)
/// or none.
fn traced<R>(
    out: &Option<PathBuf>,
    inputs: &RunInputs,
    run: impl FnOnce(&mut dyn TraceSink) -> Result<R, CliError>,
) -> Result<R, CliError> {
    match out {
        Some(path) => {
            // Created before the run, so that an unusable path is refused before any work;
            // on any error below it is dropped, which removes the temporary file and leaves
            // an existing file at `path` untouched.
            let file = inputs.create(path)?;
            let mut trace = CsvTrace::new(file)?;
            let result = run(&mut trace)?;
            trace.finish()?.commit()?;
            Ok(result)
        }
        None => run(&mut NoTrace),
    }
}

/// Which linear solver the implicit methods factorised with, from a run's statistics.
fn linear_solver_used(statistics: &ema_solver::integrate::Statistics) -> String {
    let (all, sparse) = (statistics.factorisations, statistics.sparse_factorisations);
    match (all, sparse) {
        (0, _) => "no iteration matrix factorised (explicit steps)".to_owned(),
        (all, 0) => format!("{all} factorisations by the dense inverse"),
        (all, sparse) if sparse == all => format!("{all} factorisations by the sparse LU"),
        (all, sparse) => format!(
            "{all} factorisations, {sparse} by the sparse LU, {} by the dense inverse",
            all - sparse
        ),
    }
}

/// A scenario's metrics under the contract's names; a metric not reached, or a relative
/// error that is undefined, is `null`.
pub fn metrics_json(metrics: &Metrics) -> Value {
    Value::Object(
        scenario_metrics(metrics)
            .into_iter()
            .map(|(name, value)| (name.to_owned(), json!(value.filter(|v| v.is_finite()))))
            .collect(),
    )
}

/// The metrics of a run under the contract's names, then its solver statistics.
pub fn report_json(report: &RunReport) -> Value {
    let mut object = metrics_json(&report.metrics);
    if let Value::Object(map) = &mut object {
        if let Some(reason) = relative_error_undefined_reason(&report.metrics) {
            map.insert("relative_error_undefined".into(), json!(reason));
        }
        let statistics = report.statistics;
        for (key, value) in [
            ("steps", statistics.accepted_steps),
            ("rejected_steps", statistics.rejected_steps),
            ("rhs_evaluations", statistics.rhs_evaluations),
            ("jacobian_evaluations", statistics.jacobian_evaluations),
            ("factorisations", statistics.factorisations),
            ("sparse_factorisations", statistics.sparse_factorisations),
        ] {
            map.insert(key.into(), json!(value));
        }
        map.insert("wall_time_s".into(), json!(report.wall_time_s));
    }
    object
}

fn optional(value: Option<f64>, scale: f64, unit: &str) -> String {
    value.map_or_else(
        || "not reached".to_owned(),
        |v| format!("{:.4} {unit}", v * scale),
    )
}

pub(crate) fn report_text(scenario: Scenario, report: &RunReport) -> String {
    let mut text = format!("scenario {scenario}\n");
    match report.metrics {
        Metrics::Step(m) => {
            text += &format!("  overshoot            {:.3} %\n", m.overshoot_percent);
            text += &format!(
                "  residual p2p         {:.4} µm (1.5–2.0 s)\n",
                m.residual_p2p_m * 1e6
            );
            text += &format!(
                "  rise time (10–90 %)  {}\n",
                optional(m.rise_time_s, 1e3, "ms")
            );
            text += &format!(
                "  settling time (5 %)  {}\n",
                optional(m.settling_time_s, 1e3, "ms")
            );
        }
        Metrics::Profile(m) => {
            text += &format!("  max error            {:.4} mm\n", m.max_error_m * 1e3);
            text += &match relative_error_undefined_reason(&report.metrics) {
                Some(reason) => format!("  relative error       undefined: {reason}\n"),
                None => format!("  relative error       {:.3} %\n", m.relative_error * 100.0),
            };
            text += &format!("  RMS error            {:.4} mm\n", m.rms_error_m * 1e3);
            text += &format!("  peak current         {:.2} A\n", m.peak_current_a);
            text += &format!(
                "  peak speed           {:.1} rad/s ({:.0} rpm)\n",
                m.peak_speed_rad_s,
                m.peak_speed_rad_s * 60.0 / std::f64::consts::TAU
            );
        }
    }
    let s = report.statistics;
    text += &format!(
        "  solver               {} steps ({} rejected), {} rhs evaluations, {:.3} s wall\n",
        s.accepted_steps, s.rejected_steps, s.rhs_evaluations, report.wall_time_s
    );
    text
}
