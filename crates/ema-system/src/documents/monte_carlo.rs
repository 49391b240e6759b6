//! A Monte Carlo study as `ema montecarlo --json` prints it: the spread of every drawn value
//! and of every metric, and the samples that failed.

use crate::monte_carlo::{MonteCarloSample, metric_names, sample_metrics};
use crate::scenario::Scenario;
use serde::Serialize;
use std::collections::BTreeMap;

/// Mean, sample standard deviation, minimum and maximum of the finite values, with their
/// count and the count of those left out for not being finite (NaN, ±inf), so that none is
/// lost without a word. The figures are `None` when no value is finite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// The finite values.
    pub count: usize,
    /// The values left out (NaN: undefined; ±inf: diverged).
    pub non_finite: usize,
    /// Their mean.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Their sample standard deviation (0 for a single value).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sd: Option<f64>,
    /// Their minimum.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Their maximum.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

impl Spread {
    /// The spread of `values`.
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let (finite, non_finite): (Vec<f64>, Vec<f64>) = values.partition(|v| v.is_finite());
        let mut spread = Self {
            count: finite.len(),
            non_finite: non_finite.len(),
            mean: None,
            sd: None,
            min: None,
            max: None,
        };
        if finite.is_empty() {
            return spread;
        }
        let n = finite.len() as f64;
        let mean = finite.iter().sum::<f64>() / n;
        spread.mean = Some(mean);
        spread.sd = Some(if finite.len() > 1 {
            (finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        });
        spread.min = Some(finite.iter().copied().fold(f64::INFINITY, f64::min));
        spread.max = Some(finite.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        spread
    }
}

/// A sample that failed: its index and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SampleFailure {
    /// The sample's index.
    pub index: u64,
    /// The error's message.
    pub error: String,
}

/// The summary of a Monte Carlo study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarloSummary {
    /// What each sample ran.
    pub scenario: Scenario,
    /// The seed of the draws.
    pub seed: u64,
    /// The samples run.
    pub samples: u64,
    /// How many failed.
    pub failed: usize,
    /// The spread of each drawn value, by its key.
    pub parameters: BTreeMap<String, Spread>,
    /// The spread of each metric over the samples that ran, by its name.
    pub metrics: BTreeMap<String, Spread>,
    /// The samples that failed, in index order.
    pub failures: Vec<SampleFailure>,
    /// Wall time of the study, s.
    pub wall_time_s: f64,
}

impl MonteCarloSummary {
    /// The summary of `samples` of `scenario` drawn with `seed` for the tolerance `keys` (in
    /// the order of each sample's values).
    pub fn new(
        keys: &[String],
        scenario: Scenario,
        seed: u64,
        samples: &[MonteCarloSample],
        wall_time_s: f64,
    ) -> Self {
        let rows: Vec<Vec<f64>> = samples
            .iter()
            .filter_map(|s| s.outcome.as_ref().ok().map(sample_metrics))
            .collect();
        let parameters = keys
            .iter()
            .enumerate()
            .map(|(k, key)| {
                let values = samples.iter().map(|s| s.values.get(k).copied());
                (
                    key.clone(),
                    Spread::of(values.map(|v| v.unwrap_or(f64::NAN))),
                )
            })
            .collect();
        let metrics = metric_names(scenario)
            .into_iter()
            .enumerate()
            .map(|(m, name)| {
                let values = rows.iter().map(|r| r.get(m).copied().unwrap_or(f64::NAN));
                (name.to_owned(), Spread::of(values))
            })
            .collect();
        let failures: Vec<SampleFailure> = samples
            .iter()
            .filter_map(|s| {
                s.outcome.as_ref().err().map(|error| SampleFailure {
                    index: s.index,
                    error: error.clone(),
                })
            })
            .collect();
        Self {
            scenario,
            seed,
            samples: samples.len() as u64,
            failed: failures.len(),
            parameters,
            metrics,
            failures,
            wall_time_s,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_spread_leaves_out_the_values_that_are_not_finite_and_says_how_many() {
        let spread = Spread::of([1.0, f64::NAN, 2.0, f64::INFINITY, 3.0].into_iter());
        assert_eq!((spread.count, spread.non_finite), (3, 2));
        assert_eq!(spread.mean, Some(2.0));
        // Sample standard deviation of 1, 2, 3: √((1 + 0 + 1)/2) = 1.
        assert_eq!(spread.sd, Some(1.0));
        assert_eq!((spread.min, spread.max), (Some(1.0), Some(3.0)));
        let single = Spread::of([4.0].into_iter());
        assert_eq!(
            (single.sd, single.min, single.max),
            (Some(0.0), Some(4.0), Some(4.0))
        );
    }

    #[test]
    fn a_spread_without_a_finite_value_serialises_its_counts_only() {
        let spread = Spread::of([f64::NAN, f64::NEG_INFINITY].into_iter());
        let json = serde_json::to_value(spread).unwrap();
        assert_eq!(json, serde_json::json!({"count": 0, "non_finite": 2}));
    }
}
