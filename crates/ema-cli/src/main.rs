//! `ema`: simulate, linearise and report the reference electro-mechanical actuator.
//!
//! Argument parsing and printing only: everything the commands do is a library call into
//! `ema-system` and `ema-solver`, `ema-report` (`report`) or `ema-fmi` (`fmu`). Errors go to
//! stderr as one line (`--verbose` adds the chain of causes) with a non-zero exit.
#![warn(missing_docs)]

/// `print!` that returns an error instead of panicking when stdout is closed (`ema … | head`).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)?
    }};
}

/// `println!` that returns an error instead of panicking when stdout is closed.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?
    }};
}

mod fault_command;
mod fit_command;
mod fmu_command;
mod linear_commands;
mod monte_carlo_command;
mod options;
mod params_command;
mod report_command;
mod run_output;
mod signals;
mod simulate_command;
mod stderr;
mod sweep_command;

use clap::{Parser, Subcommand};
use std::process::ExitCode;
use stderr::report;

/// Dynamics of an aircraft electro-mechanical actuator with a planetary roller screw.
#[derive(Debug, Parser)]
#[command(name = "ema", version, about, propagate_version = true)]
struct Cli {
    /// Print the chain of causes of an error, and on stderr how a run was evaluated (the
    /// model's evaluation path and the implicit methods' linear solver).
    #[arg(long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the full parameter set as TOML, with the unit of every key.
    Params(params_command::ParamsArgs),
    /// Run a scenario (step or profile) of the nonlinear model.
    Simulate(simulate_command::SimulateArgs),
    /// Structural and closed-loop modes of the linearised actuator, with where each lives.
    Modes(linear_commands::ModesArgs),
    /// Closed-loop frequency response of one input-output pair.
    Bode(linear_commands::BodeArgs),
    /// Gain and phase margins of the position loop.
    Margins(linear_commands::MarginsArgs),
    /// Sweep one or two parameters over a scenario, in parallel.
    Sweep(sweep_command::SweepArgs),
    /// Tolerance Monte Carlo: parameters drawn from their distributions, one run per sample.
    Montecarlo(monte_carlo_command::MonteCarloArgs),
    /// Every study of the article: figures, index.html and summary.md.
    Report(report_command::ReportArgs),
    /// Write the actuator as an FMI 3.0 FMU (Model Exchange and Co-Simulation).
    Fmu(fmu_command::FmuArgs),
    /// Estimate parameters from a measured trace: exact sensitivities, errors, intervals and
    /// correlations.
    Fit(fit_command::FitArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => {
            use clap::error::ErrorKind;
            if matches!(
                error.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                // --help, --version and a bare `ema`: clap's full text is the answer (and an
                // unwritable stream is ignored, as for every message).
                let _ = error.print();
                return if error.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // One line, like every other error: clap's first line and where to look.
            // (the missing-argument message lists the arguments on the lines below its first).
            let rendered = error.to_string();
            let message: Vec<&str> = rendered
                .lines()
                .take_while(|line| !line.trim().is_empty() && !line.starts_with("Usage:"))
                .map(str::trim)
                .collect();
            report(&format!("{} (see `ema --help`)", message.join(" ")));
            return ExitCode::from(2);
        }
    };
    signals::install();
    let result = match cli.command {
        Command::Params(args) => params_command::params(&args),
        Command::Simulate(args) => simulate_command::simulate(&args, cli.verbose),
        Command::Modes(args) => linear_commands::modes(&args),
        Command::Bode(args) => linear_commands::bode(&args),
        Command::Margins(args) => linear_commands::margins(&args),
        Command::Sweep(args) => sweep_command::sweep(&args),
        Command::Montecarlo(args) => monte_carlo_command::montecarlo(&args),
        Command::Report(args) => report_command::report(&args),
        Command::Fmu(args) => fmu_command::fmu(&args),
        Command::Fit(args) => fit_command::fit_command(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) if is_broken_pipe(error.as_ref()) => ExitCode::SUCCESS,
        Err(error) => {
            report(&format!("error: {error}"));
            if cli.verbose {
                let mut source = std::error::Error::source(error.as_ref());
                while let Some(cause) = source {
                    report(&format!("  caused by: {cause}"));
                    source = cause.source();
                }
            }
            ExitCode::FAILURE
        }
    }
}

/// Whether the error is stdout closed by the reader (`ema … | head`): not a failure of `ema`.
fn is_broken_pipe(error: &(dyn std::error::Error + 'static)) -> bool {
    error
        .downcast_ref::<std::io::Error>()
        .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
}
