//! A plain scenario run as `ema simulate --json` prints it.

use crate::sanity::relative_error_undefined_reason;
use crate::scenario::{Metrics, ModelRun};
use serde::Serialize;
use std::collections::BTreeMap;

/// A run's first-chain metrics, solver statistics and wall time (the fields of
/// [`crate::RunReport`]); why its relative error is undefined, where it is; and every chain's
/// metrics by scope when the model has several.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary<'a> {
    /// The metrics, statistics and wall time.
    #[serde(flatten)]
    pub report: &'a crate::RunReport,
    /// Why the relative error is `null` (a constant command), when it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_error_undefined: Option<&'static str>,
    /// Every chain's metrics by its scope, for a model of several chains.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chains: Option<BTreeMap<&'a str, &'a Metrics>>,
}

impl<'a> RunSummary<'a> {
    /// The summary of `run`.
    pub fn new(run: &'a ModelRun) -> Self {
        Self {
            report: &run.report,
            relative_error_undefined: relative_error_undefined_reason(&run.report.metrics),
            chains: (run.chains.len() > 1).then(|| {
                run.chains
                    .iter()
                    .map(|c| (c.chain.as_str(), &c.metrics))
                    .collect()
            }),
        }
    }
}
