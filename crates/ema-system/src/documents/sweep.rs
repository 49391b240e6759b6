//! A sweep as `ema sweep --json` prints it.

use crate::sweep::{PointResult, SweepAxis, SweepRow, SweepScenario, row_metrics};
use serde::Serialize;

/// A point's metrics under the names of [`row_metrics`] (`null` for one not reached).
impl Serialize for PointResult {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(row_metrics(self))
    }
}

/// One row: the swept values and the point's metrics, or its error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRowSummary<'a> {
    /// The first axis's value, SI.
    pub value: f64,
    /// The second axis's value, SI (a grid only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value2: Option<f64>,
    /// The metrics of a point that ran.
    #[serde(flatten)]
    pub result: Option<&'a PointResult>,
    /// Why a point failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<&'a str>,
}

/// A sweep: its keys, its scenario and one row per point, in grid order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary<'a> {
    /// The first axis's key.
    pub param: &'a str,
    /// The second axis's key (a grid only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub param2: Option<&'a str>,
    /// What each point ran.
    pub scenario: SweepScenario,
    /// The rows.
    pub rows: Vec<SweepRowSummary<'a>>,
}

impl<'a> SweepSummary<'a> {
    /// The summary of the `rows` of a sweep of `scenario` over `axes`.
    pub fn new(axes: &'a [SweepAxis], scenario: SweepScenario, rows: &'a [SweepRow]) -> Self {
        Self {
            param: axes.first().map_or("", |a| a.key.as_str()),
            param2: axes.get(1).map(|a| a.key.as_str()),
            scenario,
            rows: rows
                .iter()
                .map(|row| SweepRowSummary {
                    value: row.values.first().copied().unwrap_or(f64::NAN),
                    value2: row.values.get(1).copied(),
                    result: row.outcome.as_ref().ok(),
                    error: row.outcome.as_ref().err().map(String::as_str),
                })
                .collect(),
        }
    }
}
