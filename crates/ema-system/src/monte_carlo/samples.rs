//! What a sample produced: its scenario run and its surface mode, and their metrics under the
//! names of a study's output.

use crate::scenario::{Metrics, RunReport, Scenario};
use ema_solver::linear::{ModalAnalysis, Mode};

/// The part whose kinetic participation names the surface mode.
pub const SURFACE_PART: &str = "surface";

/// What one successful sample produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleMetrics {
    /// The scenario run.
    pub run: RunReport,
    /// The closed-loop mode in which the surface holds the largest share of the kinetic
    /// energy (`None` if no mode has any there).
    pub surface_mode: Option<Mode>,
}

/// One sample: its index, drawn values (in key order) and outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloSample {
    /// The sample index.
    pub index: u64,
    /// The drawn values, in the order of [`ToleranceSet::keys`], SI (NaN where no value
    /// could be drawn).
    ///
    /// [`ToleranceSet::keys`]: super::ToleranceSet::keys
    pub values: Vec<f64>,
    /// The metrics, or the error's message.
    pub outcome: Result<SampleMetrics, String>,
}

/// The closed-loop mode with the largest kinetic participation of [`SURFACE_PART`].
pub fn surface_mode(analysis: &ModalAnalysis) -> Option<&Mode> {
    mode_of_part(analysis, SURFACE_PART)
}

/// The closed-loop mode with the largest kinetic participation of the part `part`.
pub fn mode_of_part<'a>(analysis: &'a ModalAnalysis, part: &str) -> Option<&'a Mode> {
    analysis
        .modes
        .iter()
        .filter_map(|mode| {
            let share = mode
                .participation
                .iter()
                .zip(&mode.participation_kinds)
                .find(|((name, _), kind)| {
                    name == part && matches!(kind, ema_solver::linear::EnergyKind::Kinetic)
                })
                .map(|((_, share), _)| *share)?;
            (share > 0.0).then_some((mode, share))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(mode, _)| mode)
}

/// The metric names of a sample of `scenario`, in the order of [`sample_metrics`].
pub fn metric_names(scenario: Scenario) -> Vec<&'static str> {
    let mut names = match scenario {
        Scenario::Step => vec![
            "overshoot_percent",
            "residual_p2p_m",
            "rise_time_s",
            "settling_time_s",
        ],
        Scenario::Profile => vec![
            "max_error_m",
            "relative_error",
            "rms_error_m",
            "peak_current_a",
            "peak_speed_rad_s",
        ],
    };
    names.extend(["surface_mode_hz", "surface_mode_damping", "steps"]);
    names
}

/// A sample's metrics under the names of [`metric_names`]: NaN where a metric is undefined
/// (a rise never reached, no surface mode).
pub fn sample_metrics(metrics: &SampleMetrics) -> Vec<f64> {
    let or_nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let mut values = match metrics.run.metrics {
        Metrics::Step(m) => vec![
            m.overshoot_percent,
            m.residual_p2p_m,
            or_nan(m.rise_time_s),
            or_nan(m.settling_time_s),
        ],
        Metrics::Profile(m) => vec![
            m.max_error_m,
            m.relative_error,
            m.rms_error_m,
            m.peak_current_a,
            m.peak_speed_rad_s,
        ],
    };
    values.push(or_nan(metrics.surface_mode.as_ref().map(|m| m.freq_hz)));
    values.push(or_nan(
        metrics.surface_mode.as_ref().map(|m| m.damping_ratio),
    ));
    values.push(metrics.run.statistics.accepted_steps as f64);
    values
}
