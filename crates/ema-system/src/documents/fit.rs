//! A fit as `ema fit --json` prints it.

use crate::calibration::{Estimate, FitReport};
use serde::Serialize;
use std::collections::BTreeMap;

/// The correlation matrix of the estimates, with the keys of its rows and columns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Correlation<'a> {
    /// The keys, in the matrix's order.
    pub keys: Vec<&'a str>,
    /// Row by row (`null` where a key is not informed).
    pub matrix: &'a [Vec<f64>],
}

/// A fit's estimates by key, the correlation, each channel's residual RMS and weight, and how
/// the optimisation went: the fields of [`FitReport`] but its series and parameter sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSummary<'a> {
    /// Each estimate by its key.
    pub estimates: BTreeMap<&'a str, &'a Estimate>,
    /// The correlation of the estimates.
    pub correlation: Correlation<'a>,
    /// RMS of `fitted − measured` by channel, in the channel's unit.
    pub residual_rms: BTreeMap<&'a str, f64>,
    /// The weight `1/σ²` by channel.
    pub weights: BTreeMap<&'a str, f64>,
    /// Whether the last pass converged.
    pub converged: bool,
    /// Why it stopped.
    pub stop_reason: &'a str,
    /// Levenberg–Marquardt iterations over every start and pass.
    pub iterations: usize,
    /// Runs of the model.
    pub simulations: usize,
    /// Of those, the runs with sensitivities.
    pub sensitivity_runs: usize,
    /// Wall time of the fit, s.
    pub wall_time_s: f64,
    /// The identifiability warnings.
    pub warnings: &'a [String],
    /// The evaluation path the runs took.
    pub evaluation_path: &'a str,
}

impl<'a> FitSummary<'a> {
    /// The summary of `report`.
    pub fn new(report: &'a FitReport) -> Self {
        let by_channel = |f: fn(&crate::calibration::FittedChannel) -> f64| {
            report
                .channels
                .iter()
                .map(|c| (c.name.as_str(), f(c)))
                .collect()
        };
        Self {
            estimates: report
                .estimates
                .iter()
                .map(|e| (e.key.as_str(), e))
                .collect(),
            correlation: Correlation {
                keys: report.estimates.iter().map(|e| e.key.as_str()).collect(),
                matrix: &report.correlation,
            },
            residual_rms: by_channel(|c| c.residual_rms),
            weights: by_channel(|c| c.weight),
            converged: report.converged,
            stop_reason: &report.stop_reason,
            iterations: report.iterations,
            simulations: report.simulations,
            sensitivity_runs: report.sensitivity_runs,
            wall_time_s: report.wall_time_s,
            warnings: &report.warnings,
            evaluation_path: &report.evaluation_path,
        }
    }
}
