//! `ema simulate`: a scenario's run of the reference or of a model file's design, plain or as
//! a mission (`fault_command`), its metrics printed and its time series written.

use crate::fault_command::{MissionArgs, mission_text};
use crate::options::{CliError, ParameterArgs, SolverArgs, with_hint};
use crate::run_output::report_text;
use clap::Args;
use ema_system::documents::RunSummary;
use ema_system::error::shown;
use ema_system::output::{CsvTrace, RunInputs};
use ema_system::{EmaError, NoTrace, ProfileTable, RunReport, Scenario, TraceSink};
use std::path::PathBuf;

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
    mission: MissionArgs,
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
            crate::stderr::report(&format!(
                "evaluation: {}; {}",
                report.path,
                linear_solver_used(&report.statistics)
            ));
        }
        if args.json {
            let json = report.to_json();
            outln!("{}", serde_json::to_string_pretty(&json)?);
        } else {
            let threshold = mission.detection_threshold;
            out!("{}", mission_text(scenario, &report, threshold));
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
        crate::stderr::report(&format!(
            "evaluation: {} ({}); {}",
            evaluator.path(),
            evaluator.path_reason(),
            linear_solver_used(&run.report.statistics)
        ));
    }
    let several = run.chains.len() > 1;
    if args.json {
        let object = serde_json::to_value(RunSummary::new(&run))?;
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
