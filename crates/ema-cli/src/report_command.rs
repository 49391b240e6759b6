//! `ema report`: every study of the article on the current parameters, as figures (SVG and
//! PNG), `index.html` (self-contained) and `summary.md`; with `--model`, the studies that
//! apply to the model's design (`ema_system::design_studies`).
//!
//! The command only parses, shows progress and writes: the studies run in
//! `ema_system::studies`, the document is built by `ema_report::studies::study_report`.

use crate::options::{CliError, ParameterArgs, SolverArgs};
use clap::Args;
use ema_report::studies::study_report;
use ema_system::error::shown;
use ema_system::studies::{StudyOptions, run_studies};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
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
    let inputs = args.parameters.inputs();
    for name in ["index.html", "summary.md"] {
        inputs.check(&args.out_dir.join(name))?;
    }
    if args.parameters.model.is_some() {
        return design_report(args, &inputs);
    }
    let base = args.parameters.load()?;
    prepare_directories(&args.out_dir)?;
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
    let calibration = ema_system::calibration::run_calibration_study(&base, 1)?;
    document
        .sections
        .push(ema_report::calibration::calibration_section(&calibration));
    document.write_guarded(&args.out_dir, &inputs)?;
    if !args.quiet {
        outln!(
            "report written to {} (index.html, summary.md, figures/) in {:.1} s",
            args.out_dir.display(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// The report of `--model`'s design: the studies that apply to any design.
fn design_report(
    args: &ReportArgs,
    inputs: &ema_system::output::RunInputs,
) -> Result<(), CliError> {
    let design = args.parameters.design()?;
    prepare_directories(&args.out_dir)?;
    let started = Instant::now();
    let studies =
        ema_system::design_studies::run_design_studies(&design, &args.solver.try_options()?)?;
    let document =
        ema_report::design_report::design_report(&studies, started.elapsed().as_secs_f64());
    document.write_guarded(&args.out_dir, inputs)?;
    if !args.quiet {
        outln!(
            "report of {} written to {} (index.html, summary.md, figures/) in {:.1} s",
            studies.name,
            args.out_dir.display(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// Creates `out_dir` and its `figures/`, naming the file that stands where a directory must
/// be (`figures` a file, or a file on the way to `out_dir`).
fn prepare_directories(out_dir: &Path) -> Result<(), CliError> {
    let figures = out_dir.join("figures");
    let blocking = figures.ancestors().find(|path| {
        !path.as_os_str().is_empty() && std::fs::metadata(path).is_ok_and(|m| !m.is_dir())
    });
    if let Some(file) = blocking {
        return Err(format!(
            "{} exists and is not a directory: the report writes index.html, summary.md and \
             figures/ under {} (remove it, or give another --out-dir)",
            shown(&file.display().to_string()),
            shown(&out_dir.display().to_string())
        )
        .into());
    }
    std::fs::create_dir_all(&figures).map_err(|e| {
        format!(
            "cannot create the output directory {}: {e}",
            shown(&figures.display().to_string())
        )
    })?;
    Ok(())
}
