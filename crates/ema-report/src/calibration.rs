//! The calibration's figures and tables, from an [`ema_system::calibration::FitReport`]:
//! each channel measured against fitted, the residuals in units of each channel's noise, the
//! estimates with their errors and intervals (beside the truth, for a trace the model made
//! itself). `ema fit --plot` writes them alone; `ema report` puts them in its calibration
//! section.

use crate::fault_report::figure;
use crate::{Block, LegendPosition, LineChart, LineStyle, Section, Series, Table};
use ema_system::calibration::study::{STUDY_KEYS, STUDY_TRUTH_FACTORS};
use ema_system::calibration::{CalibrationStudy, FitReport};

/// Points drawn per series at most: a trace of 12 000 rows is thinned to every sixth.
const MAX_POINTS: usize = 2000;

/// Every `stride`-th of the pairs `(t, y)`.
fn thinned(times: &[f64], values: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let stride = times.len().div_ceil(MAX_POINTS).max(1);
    times.iter().copied().zip(values).step_by(stride).collect()
}

/// The charts of a fit: one per channel (measured, fitted), then the residuals of every
/// channel divided by its noise `σ = 1/√w`.
pub fn fit_blocks(report: &FitReport) -> Vec<Block> {
    let mut blocks = Vec::new();
    for channel in &report.channels {
        let chart = LineChart::new(
            format!("{}: measured and fitted", channel.name),
            "Time (s)",
            format!("{} (SI)", channel.name),
        )
        .with_series(
            Series::new(
                "measured",
                thinned(&report.times, channel.measured.iter().copied()),
            )
            .with_style(LineStyle::Markers),
        )
        .with_series(Series::new(
            "fitted",
            thinned(&report.times, channel.fitted.iter().copied()),
        ));
        blocks.push(figure(
            &format!("fit_{}", channel.name.replace('.', "_")),
            chart,
            &format!(
                "{}: the trace (markers) and the model at the estimate (line); residual RMS \
                 {:.3e}.",
                channel.name, channel.residual_rms
            ),
        ));
    }
    let mut residuals = LineChart::new(
        "Residuals in units of each channel's noise",
        "Time (s)",
        "(fitted − measured)/σ",
    );
    residuals.legend = LegendPosition::OutsideRight;
    for channel in &report.channels {
        let sigma = 1.0 / channel.weight.sqrt();
        let scaled = channel
            .fitted
            .iter()
            .zip(&channel.measured)
            .map(|(y, m)| (y - m) / sigma);
        residuals = residuals.with_series(
            Series::new(channel.name.clone(), thinned(&report.times, scaled))
                .with_style(LineStyle::Markers),
        );
    }
    blocks.push(figure(
        "fit_residuals",
        residuals,
        "The residuals of every channel divided by its noise σ = 1/√w: white noise of unit \
         variance where the model fits.",
    ));
    blocks
}

/// The estimates: key, start, estimate, standard error, 95 % interval, and the true value
/// where one is known (`truth`, by key).
pub fn estimates_table(report: &FitReport, truth: &[(String, f64)]) -> Table {
    let with_truth = !truth.is_empty();
    let mut header = vec!["key", "start", "estimate", "std error", "95 % interval"];
    if with_truth {
        header.extend(["true", "error"]);
    }
    let mut table = Table::new(header);
    for e in &report.estimates {
        let mut row = vec![
            e.key.clone(),
            format!("{:.5e}", e.start),
            format!("{:.5e}", e.value),
            format!("{:.2e}", e.std_error),
            format!("[{:.5e}, {:.5e}]", e.ci95_low, e.ci95_high),
        ];
        if let Some((_, t)) = truth.iter().find(|(k, _)| *k == e.key) {
            row.push(format!("{t:.5e}"));
            row.push(format!("{:+.3} %", 100.0 * (e.value / t - 1.0)));
        } else if with_truth {
            row.extend([String::new(), String::new()]);
        }
        table = table.with_row(row);
    }
    table
}

/// A section of one fit alone: what `ema fit --plot` writes.
pub fn fit_section(report: &FitReport) -> Section {
    let mut blocks = vec![Block::Paragraph(format!(
        "{} after {} iterations ({} runs, {} with sensitivities), {:.2} s.",
        report.stop_reason,
        report.iterations,
        report.simulations,
        report.sensitivity_runs,
        report.wall_time_s
    ))];
    blocks.push(Block::Table(estimates_table(report, &[])));
    for warning in &report.warnings {
        blocks.push(Block::Paragraph(format!("Warning: {warning}")));
    }
    blocks.extend(fit_blocks(report));
    Section {
        heading: "Calibration".into(),
        blocks,
    }
}

/// The report's calibration section: the study's trace, its fit from the base parameters,
/// the estimates beside the truth, and the figures.
pub fn calibration_section(study: &CalibrationStudy) -> Section {
    let report = &study.report;
    let factors: Vec<String> = STUDY_KEYS
        .iter()
        .zip(STUDY_TRUTH_FACTORS)
        .map(|(key, factor)| format!("{key} × {factor}"))
        .collect();
    let mut blocks = vec![Block::Paragraph(format!(
        "A trace the model makes itself, where the truth is known: the first 12 s of the \
         command profile with a 1 mm chirp from 0.5 to 5 Hz added, sampled at 1 ms; the rod \
         position, the motor current and the transmission force with Gaussian noise of 0.5 % \
         of each channel's RMS (seed {}), made at the base parameters with {}. The fit starts \
         from the base parameters, 33–43 % away, with every bound [p/10, 10·p]: \
         Levenberg–Marquardt on the exact sensitivities (dual numbers through the blocks' \
         equations, carried by TR-BDF2), each channel weighted by its estimated noise. {} \
         after {} iterations, {} runs ({} with sensitivities), {:.1} s.",
        study.seed,
        factors.join(", "),
        report.stop_reason,
        report.iterations,
        report.simulations,
        report.sensitivity_runs,
        report.wall_time_s
    ))];
    blocks.push(Block::Table(estimates_table(report, &study.trace.truth)));
    let mut channels = Table::new(["channel", "residual RMS", "noise σ = 1/√w"]);
    for c in &report.channels {
        channels = channels.with_row([
            c.name.clone(),
            format!("{:.4e}", c.residual_rms),
            format!("{:.4e}", 1.0 / c.weight.sqrt()),
        ]);
    }
    blocks.push(Block::Table(channels));
    let relative: Vec<(String, f64)> = report
        .estimates
        .iter()
        .map(|e| (e.key.clone(), 100.0 * e.std_error / e.value.abs()))
        .collect();
    let shown: Vec<String> = relative
        .iter()
        .map(|(key, percent)| format!("{key} {percent:.2} %"))
        .collect();
    blocks.push(Block::Paragraph(format!(
        "Relative standard errors: {}. The Coulomb torque's share of the motor current is \
         small against the noise: the data determine it only to a few percent.",
        shown.join(", ")
    )));
    for warning in &report.warnings {
        blocks.push(Block::Paragraph(format!("Warning: {warning}")));
    }
    blocks.extend(fit_blocks(report));
    Section {
        heading: "Calibration to a measured trace".into(),
        blocks,
    }
}
