//! `ema sweep`: one or two parameters over lists or ranges, in parallel.

use crate::options::{CliError, ParameterArgs, SolverArgs};
use clap::Args;
use ema_system::EmaError;
use ema_system::documents::SweepSummary;
use ema_system::error::{format_number, shown};
use ema_system::sweep::{SweepAxis, SweepOptions, SweepScenario, row_metrics, run_design_sweep};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Options of `ema sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The swept parameter's dotted key, e.g. `prsm.clearance` (with --model, scoped:
    /// `right.prsm.clearance`).
    #[arg(long)]
    param: String,
    /// Its values: `v1,v2,...`, `lin:START:STOP:COUNT` or `log:START:STOP:COUNT` (SI units).
    #[arg(long, allow_hyphen_values = true)]
    values: String,
    /// A second parameter for a grid.
    #[arg(long, requires = "values2")]
    param2: Option<String>,
    /// The second parameter's values.
    #[arg(long, requires = "param2", allow_hyphen_values = true)]
    values2: Option<String>,
    /// What each point runs: `step`, `profile` or `modes`.
    #[arg(long)]
    scenario: String,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print CSV.
    #[arg(long)]
    csv: bool,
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

/// Most points of one sweep (both axes together).
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// Most worker threads.
pub const MAX_THREADS: usize = 1024;

/// Refuses a `--threads` outside 1 to [`MAX_THREADS`].
pub fn check_threads(threads: Option<usize>) -> Result<(), EmaError> {
    match threads {
        Some(threads) if !(1..=MAX_THREADS).contains(&threads) => Err(EmaError::InvalidOption {
            name: "--threads".into(),
            value: threads.to_string(),
            allowed: format!("1 to {MAX_THREADS}"),
        }),
        _ => Ok(()),
    }
}

/// A progress bar over `total` items called `unit` on stderr, or a hidden one unless `shown`.
pub fn progress_bar(shown: bool, total: u64, unit: &str) -> ProgressBar {
    if !shown {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{bar:40}} {{pos}}/{{len}} {unit}  {{elapsed}} elapsed, ~{{eta}} left"
    )) {
        bar.set_style(style);
    }
    bar
}

/// Runs the sweep and prints its rows.
pub fn sweep(args: &SweepArgs) -> Result<(), CliError> {
    let design = args.parameters.design()?;
    let scenario: SweepScenario = args.scenario.parse()?;
    let mut axes = vec![SweepAxis::parse_for(&design, &args.param, &args.values)?];
    if let (Some(key), Some(values)) = (&args.param2, &args.values2) {
        if key.trim() == args.param.trim() {
            return Err(format!(
                "--param2 {} is --param's key too: a grid needs two different keys (one key \
                 against itself would be set twice per point, the second value winning)",
                shown(key)
            )
            .into());
        }
        axes.push(SweepAxis::parse_for(&design, key, values)?);
    }
    for axis in &axes {
        design.parameters().check_values(&axis.key, &axis.values)?;
    }
    let total = axes
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
        .unwrap_or(usize::MAX);
    if total > MAX_SWEEP_POINTS {
        return Err(EmaError::InvalidOption {
            name: "sweep points".into(),
            value: total.to_string(),
            allowed: format!("at most {MAX_SWEEP_POINTS} runs (both axes together)"),
        }
        .into());
    }
    check_threads(args.threads)?;
    let simulation = args.solver.try_options()?;
    let bar = progress_bar(
        !args.quiet && std::io::stdout().is_terminal(),
        total as u64,
        "runs",
    );
    let options = SweepOptions {
        simulation,
        threads: args.threads,
        ..SweepOptions::default()
    };
    let rows = run_design_sweep(&design, &axes, scenario, &options, &|done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    // A sweep where every point failed has no result to print: it fails, with the first
    // point's error (the rows of a partly failed sweep carry theirs).
    if let Some(first) = rows.first()
        && let (Err(message), true) = (&first.outcome, rows.iter().all(|r| r.outcome.is_err()))
    {
        let point: Vec<String> = axes
            .iter()
            .zip(&first.values)
            .map(|(a, v)| format!("{} = {}", a.key, format_number(*v)))
            .collect();
        return Err(format!(
            "all {} sweep points failed; the first ({}): {message}",
            rows.len(),
            point.join(", ")
        )
        .into());
    }

    if args.json {
        let object = serde_json::to_value(SweepSummary::new(&axes, scenario, &rows))?;
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        // CSV (also the readable default): a header from the first successful row.
        let names: Vec<&str> = rows
            .iter()
            .find_map(|r| r.outcome.as_ref().ok())
            .map(|r| row_metrics(r).into_iter().map(|(n, _)| n).collect())
            .unwrap_or_default();
        let mut header = vec![args.param.clone()];
        if let Some(key) = &args.param2 {
            header.push(key.clone());
        }
        header.extend(names.iter().map(|n| (*n).to_owned()));
        header.push("error".into());
        outln!("{}", header.join(","));
        for row in &rows {
            let mut cells: Vec<String> = row.values.iter().map(|v| format!("{v:e}")).collect();
            match &row.outcome {
                Ok(result) => {
                    cells.extend(
                        row_metrics(result)
                            .into_iter()
                            // An undefined metric (NaN) is an empty cell, never "NaN".
                            .map(|(_, v)| {
                                v.filter(|v| v.is_finite())
                                    .map_or(String::new(), |v| format!("{v:e}"))
                            }),
                    );
                    cells.push(String::new());
                }
                Err(message) => {
                    cells.extend(names.iter().map(|_| String::new()));
                    cells.push(format!("\"{}\"", message.replace('"', "'")));
                }
            }
            outln!("{}", cells.join(","));
        }
    }
    Ok(())
}
