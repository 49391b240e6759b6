//! `ema montecarlo`: parameters drawn from their tolerances, one run per sample, in parallel.

use crate::options::{CliError, ParameterArgs, SolverArgs};
use crate::sweep_command::{check_threads, progress_bar};
use clap::Args;
use ema_system::EmaError;
use ema_system::documents::MonteCarloSummary;
use ema_system::monte_carlo::{
    MAX_SAMPLES, MonteCarloOptions, MonteCarloSample, ToleranceSet, metric_names,
    run_design_monte_carlo, sample_metrics,
};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Options of `ema montecarlo`.
#[derive(Debug, Args)]
pub struct MonteCarloArgs {
    /// The tolerance file: one quoted table per dotted key (scoped with --model:
    /// `["right.prsm.clearance"]`), e.g. `["prsm.clearance"]` with
    /// `distribution = "uniform"`, `lower`, `upper`; or `distribution = "normal"` with `sigma`
    /// (SI) or `relative_sigma`, optional `mean` (default: the nominal value) and
    /// `truncate = [lower, upper]`.
    #[arg(long, value_name = "FILE")]
    tolerances: PathBuf,
    /// Number of samples (indices 0 to N−1).
    #[arg(long)]
    samples: u64,
    /// Seed of the draws: a sample's values depend only on (seed, index, key).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// What each sample runs: `profile` or `step` (plus the closed-loop modes).
    #[arg(long, default_value = "profile")]
    scenario: String,
    /// Write `samples.csv` (one row per sample: index, drawn values, metrics, error) and
    /// `summary.json` into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    parameters: ParameterArgs,
    #[command(flatten)]
    solver: SolverArgs,
}

fn csv_cell(value: f64) -> String {
    if value.is_finite() {
        format!("{value:e}")
    } else {
        String::new()
    }
}

fn samples_csv(keys: &[String], names: &[&str], samples: &[MonteCarloSample]) -> String {
    let mut text = String::from("index");
    for column in keys.iter().map(String::as_str).chain(names.iter().copied()) {
        text.push(',');
        text.push_str(column);
    }
    text.push_str(",error\n");
    for sample in samples {
        let mut cells = vec![sample.index.to_string()];
        cells.extend(sample.values.iter().map(|v| csv_cell(*v)));
        match &sample.outcome {
            Ok(metrics) => {
                cells.extend(sample_metrics(metrics).into_iter().map(csv_cell));
                cells.push(String::new());
            }
            Err(message) => {
                cells.extend(names.iter().map(|_| String::new()));
                cells.push(format!("\"{}\"", message.replace('"', "'")));
            }
        }
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text
}

/// Runs the Monte Carlo study and prints its summary.
pub fn montecarlo(args: &MonteCarloArgs) -> Result<(), CliError> {
    let mut inputs = args.parameters.inputs();
    inputs.add("tolerance file", &args.tolerances);
    // Refused before the study runs, not after.
    if let Some(dir) = &args.out {
        for name in ["samples.csv", "summary.json"] {
            inputs.check(&dir.join(name))?;
        }
    }
    let design = args.parameters.design()?;
    // An I/O error names the file already; one about the content does not.
    let tolerances = ToleranceSet::from_path_for(&args.tolerances, design.parameters()).map_err(
        |error| -> CliError {
            match error {
                EmaError::Io { .. } => error.into(),
                other => format!("tolerance file {}: {other}", args.tolerances.display()).into(),
            }
        },
    )?;
    ema_system::sanity::check_tolerance_bounds_for(design.parameters(), &tolerances)?;
    let scenario: ema_system::Scenario = args.scenario.parse()?;
    if !(1..=MAX_SAMPLES).contains(&args.samples) {
        return Err(EmaError::InvalidOption {
            name: "--samples".into(),
            value: args.samples.to_string(),
            allowed: format!("1 to {MAX_SAMPLES}"),
        }
        .into());
    }
    check_threads(args.threads)?;
    let options = MonteCarloOptions {
        scenario,
        seed: args.seed,
        simulation: args.solver.try_options()?,
        threads: args.threads,
        ..MonteCarloOptions::default()
    };
    let bar = progress_bar(
        !args.quiet && std::io::stderr().is_terminal(),
        args.samples,
        "samples",
    );
    let started = std::time::Instant::now();
    let samples = run_design_monte_carlo(
        &design,
        &tolerances,
        &options,
        0..args.samples,
        &|done, _| bar.set_position(done as u64),
    )?;
    let wall_time_s = started.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let keys = tolerances.keys();
    let names = metric_names(scenario);
    let summary = MonteCarloSummary::new(&keys, scenario, args.seed, &samples, wall_time_s);
    let summary_json = serde_json::to_value(&summary)?;
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|source| EmaError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        inputs.write(
            &dir.join("samples.csv"),
            samples_csv(&keys, &names, &samples).as_bytes(),
        )?;
        inputs.write(
            &dir.join("summary.json"),
            serde_json::to_string_pretty(&summary_json)?.as_bytes(),
        )?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary_json)?);
        return Ok(());
    }
    // Nothing to summarise when every sample failed: the first failure says why.
    if summary.failed == samples.len() {
        let first = samples
            .first()
            .and_then(|s| s.outcome.as_ref().err().map(|e| (s.index, e.as_str())));
        return Err(match first {
            Some((index, message)) => format!(
                "all {} samples failed; the first (sample {index}): {message}",
                samples.len()
            ),
            None => format!("all {} samples failed", samples.len()),
        }
        .into());
    }

    outln!(
        "monte carlo: {} samples of `{}` (seed {}), {} failed, {:.1} s wall",
        args.samples,
        args.scenario,
        args.seed,
        summary.failed,
        wall_time_s
    );
    outln!(
        "  {:<34} {:>12} {:>12} {:>12} {:>12}",
        "quantity",
        "mean",
        "sd",
        "min",
        "max"
    );
    // A figure that is absent had no finite value; one that is not finite overflowed.
    let show = |figure: Option<f64>| match figure {
        None => "no finite".to_owned(),
        Some(x) if !x.is_finite() => "overflows".to_owned(),
        Some(x) => format!("{x:.5e}"),
    };
    let spreads = || summary.parameters.iter().chain(summary.metrics.iter());
    for (name, spread) in spreads() {
        outln!(
            "  {:<34} {:>12} {:>12} {:>12} {:>12}",
            name,
            show(spread.mean),
            show(spread.sd),
            show(spread.min),
            show(spread.max)
        );
    }
    for (name, spread) in spreads() {
        if spread.non_finite > 0 {
            outln!(
                "  note: {name}: {} value(s) not finite (NaN or ±inf: undefined or \
                 diverged), left out of its statistics",
                spread.non_finite
            );
        }
    }
    if let Some(first) = samples.iter().find(|s| s.outcome.is_err())
        && let Err(message) = &first.outcome
    {
        outln!("  first failure: sample {}: {message}", first.index);
    }
    Ok(())
}
