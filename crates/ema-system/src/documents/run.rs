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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::{Design, EmaParameters, NoTrace, ProfileTable, Scenario, SimulationOptions};

    #[test]
    fn a_run_serialises_flat_with_the_statistics_under_their_printed_names() {
        let design = Design::reference(&EmaParameters::default());
        // A constant command: its relative error is undefined, and said to be.
        let flat = ProfileTable::new(vec![0.0, 0.5], vec![0.0, 0.0]).unwrap();
        let run = crate::scenario::run_design_scenario(
            &design,
            Scenario::Profile,
            Some(&flat),
            &SimulationOptions::default(),
            &mut NoTrace,
        )
        .unwrap();
        let json = serde_json::to_value(RunSummary::new(&run)).unwrap();
        let object = json.as_object().unwrap();
        let keys: Vec<&str> = object.keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "factorisations",
                "jacobian_evaluations",
                "max_error_m",
                "peak_current_a",
                "peak_speed_rad_s",
                "rejected_steps",
                "relative_error",
                "relative_error_undefined",
                "rhs_evaluations",
                "rms_error_m",
                "sparse_factorisations",
                "steps",
                "wall_time_s",
            ]
        );
        assert!(object["relative_error"].is_null());
        assert_eq!(
            object["steps"].as_u64(),
            Some(run.report.statistics.accepted_steps as u64)
        );
    }
}
