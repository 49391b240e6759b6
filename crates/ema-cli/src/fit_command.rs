//! `ema fit`: the model's parameters estimated from a measured trace.

use crate::options::{CliError, ParameterArgs};
use clap::Args;
use ema_system::calibration::{ChannelWeight, FitKey, FitReport, FitRequest, Trace, fit};
use ema_system::documents::FitSummary;
use ema_system::{Design, EmaError};
use std::path::PathBuf;

/// Options of `ema fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The measured trace: a CSV with a header, `time_s` first (strictly increasing), the
    /// inputs under the model's input names (`position_command` in m, `external_force` in N
    /// if present; linear between rows), every other column a measured channel named as
    /// `ema simulate --out` names it (`rod_position`, `motor_current`,
    /// `transmission_force`, …), SI units. The fit starts at the first row, at rest.
    #[arg(long, value_name = "FILE")]
    trace: PathBuf,
    /// A key to fit, with its bounds or without (then [p/10, 10·p] about the start):
    /// `--fit prsm.coulomb_torque=0.01:0.2` (repeatable; scoped with --model).
    #[arg(long = "fit", value_name = "KEY[=LO:HI]", required = true)]
    keys: Vec<String>,
    /// A measured channel to fit (repeatable; default: every measured column of the trace).
    #[arg(long = "channel", value_name = "NAME")]
    channels: Vec<String>,
    /// A channel's weight 1/σ² in its unit to the power −2 (repeatable; the others are
    /// estimated from the residuals).
    #[arg(long = "weight", value_name = "NAME=W")]
    weights: Vec<String>,
    /// Starts: the parameter set's values, and N − 1 more from a Latin hypercube in the
    /// bounds.
    #[arg(long, default_value_t = 1)]
    starts: usize,
    /// Seed of the Latin hypercube.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Most Levenberg–Marquardt iterations per start and weighting pass.
    #[arg(long, default_value_t = 50)]
    max_iterations: usize,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
    /// Write the fitted parameter file here (atomically, never over an input; not written
    /// when the fit does not converge).
    #[arg(long, value_name = "FILE")]
    out_params: Option<PathBuf>,
    /// Write the figures of measured against fitted per channel and of the residuals, with
    /// the table, into this directory (`index.html`, `summary.md`, `figures/`; created if
    /// missing).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    parameters: ParameterArgs,
}

impl FitArgs {
    /// The request, every option parsed and checked.
    fn request(&self) -> Result<FitRequest, EmaError> {
        let keys = self
            .keys
            .iter()
            .map(|k| FitKey::parse(k))
            .collect::<Result<Vec<_>, _>>()?;
        let weights = self
            .weights
            .iter()
            .map(|w| ChannelWeight::parse(w))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(FitRequest {
            channels: self.channels.clone(),
            weights,
            starts: self.starts,
            seed: self.seed,
            max_iterations: self.max_iterations,
            ..FitRequest::new(keys)
        })
    }
}

/// The fitted parameter file: the design's sets with the estimates in.
fn parameter_file(design: &Design, report: &FitReport) -> Result<String, EmaError> {
    design
        .with_parameters(report.parameters.clone())
        .parameters()
        .to_commented_toml()
}

/// Fits the keys to the trace and prints the estimates.
pub fn fit_command(args: &FitArgs) -> Result<(), CliError> {
    let mut inputs = args.parameters.inputs();
    inputs.add("trace", &args.trace);
    // Refused before the fit runs, not after.
    if let Some(path) = &args.out_params {
        inputs.check(path)?;
    }
    if let Some(dir) = &args.plot {
        for name in ["index.html", "summary.md"] {
            inputs.check(&dir.join(name))?;
        }
    }
    let request = args.request()?;
    let design = args.parameters.design()?;
    let trace = Trace::from_path(&args.trace)?;
    let report = fit(&design, &trace, &request)?;

    if args.json {
        let object = serde_json::to_value(FitSummary::new(&report))?;
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        print_table(&report)?;
    }
    if !report.converged {
        return Err(format!(
            "the fit did not converge ({}); its last estimate is above, and no parameter file \
             or figure was written",
            report.stop_reason
        )
        .into());
    }
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir).map_err(|source| EmaError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        let document = ema_report::Document {
            title: format!("ema fit: {}", args.trace.display()),
            intro: Vec::new(),
            sections: vec![ema_report::calibration::fit_section(&report)],
        };
        document.write_guarded(dir, &inputs)?;
    }
    if let Some(path) = &args.out_params {
        inputs.write(path, parameter_file(&design, &report)?.as_bytes())?;
    }
    Ok(())
}

/// The text table of the estimates, the channels and the warnings.
fn print_table(report: &FitReport) -> Result<(), CliError> {
    outln!(
        "fit: {} ({} iterations, {} runs of which {} with sensitivities, {:.2} s)",
        report.stop_reason,
        report.iterations,
        report.simulations,
        report.sensitivity_runs,
        report.wall_time_s
    );
    outln!(
        "  {:<36} {:>13} {:>13} {:>11} {:>27}",
        "key",
        "start",
        "estimate",
        "std error",
        "95 % interval"
    );
    for e in &report.estimates {
        outln!(
            "  {:<36} {:>13.6e} {:>13.6e} {:>11.3e} [{:>12.6e}, {:>12.6e}]",
            e.key,
            e.start,
            e.value,
            e.std_error,
            e.ci95_low,
            e.ci95_high
        );
    }
    outln!(
        "  {:<36} {:>13} {:>13}",
        "channel",
        "residual RMS",
        "weight 1/σ²"
    );
    for c in &report.channels {
        outln!(
            "  {:<36} {:>13.4e} {:>13.4e}",
            c.name,
            c.residual_rms,
            c.weight
        );
    }
    if report.estimates.len() > 1 {
        outln!("  correlation:");
        for (e, row) in report.estimates.iter().zip(&report.correlation) {
            let cells: Vec<String> = row.iter().map(|r| format!("{r:>7.3}")).collect();
            outln!("  {:<36} {}", e.key, cells.join(" "));
        }
    }
    for warning in &report.warnings {
        outln!("  warning: {warning}");
    }
    Ok(())
}
