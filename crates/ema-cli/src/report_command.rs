//! `ema report`: every study of the article on the current parameters, as figures (SVG and
//! PNG), `index.html` (self-contained) and `summary.md`.
//!
//! The command only parses, shows progress and writes: the studies run in
//! `ema_system::studies`, the document is built by `ema_report::studies::study_report`.

use crate::commands::{CliError, ParameterArgs, SolverArgs};
use clap::Args;
use ema_report::studies::study_report;
use ema_system::studies::{StudyOptions, run_studies};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `ema report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Where to write index.html, summary.md and figures/.
    #[arg(long, default_value = "report")]
    out_dir: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    parameters: ParameterArgs,
    #[command(flatten)]
    solver: SolverArgs,
}

/// Runs every study and writes the report.
pub fn report(args: &ReportArgs) -> Result<(), CliError> {
    let base = args.parameters.load()?;
    if let Some(config) = &args.parameters.config {
        for name in ["index.html", "summary.md"] {
            ema_system::output::refuse_overwriting_inputs(
                &args.out_dir.join(name),
                &[("parameter file", config.as_path())],
            )?;
        }
    }
    std::fs::create_dir_all(args.out_dir.join("figures")).map_err(|e| {
        format!(
            "cannot create output directory {}: {e}",
            args.out_dir.display()
        )
    })?;
    let bar = if args.quiet || !std::io::stdout().is_terminal() {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(0);
        if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed}") {
            bar.set_style(style);
        }
        bar
    };
    let started = Instant::now();
    let options = StudyOptions {
        simulation: args.solver.try_options()?,
        ..StudyOptions::default()
    };
    let studies = run_studies(&base, &options, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    let fault_studies = ema_system::fault_studies::run_fault_studies(&base, &options.simulation)?;
    let mut document = study_report(&studies, started.elapsed().as_secs_f64());
    document
        .sections
        .push(ema_report::fault_report::fault_section(&fault_studies));
    document.write(&args.out_dir)?;
    if !args.quiet {
        outln!(
            "report written to {} (index.html, summary.md, figures/) in {:.1} s",
            args.out_dir.display(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
