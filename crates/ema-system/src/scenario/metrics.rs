//! What a scenario measures: the step's and the profile's metrics, and the states they read.

use crate::error::EmaError;
use ema_solver::model::Model;
use ema_solver::system::OdeSystem;

/// Metrics of the `step` scenario.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepMetrics {
    /// (max xs − 1 mm) / 1 mm × 100 over the whole run, %.
    pub overshoot_percent: f64,
    /// max − min of xs over [1.5 s, 2.0 s], m.
    pub residual_p2p_m: f64,
    /// Time from 10 % to 90 % of the step on xs, s (None if 90 % is never reached).
    pub rise_time_s: Option<f64>,
    /// From the step to the last exit of xs from the ±5 % band, s (None if outside at the end).
    pub settling_time_s: Option<f64>,
}

/// Metrics of the `profile` scenario.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProfileMetrics {
    /// max |x_cmd − xr| on the 1 ms grid, m.
    pub max_error_m: f64,
    /// max error / (max − min of the command); written as `null` where it is undefined
    /// (a constant command).
    #[serde(serialize_with = "finite_or_null")]
    pub relative_error: f64,
    /// RMS of x_cmd − xr on the 1 ms grid, m.
    pub rms_error_m: f64,
    /// Largest |i|, A.
    pub peak_current_a: f64,
    /// Largest |ωm|, rad/s.
    pub peak_speed_rad_s: f64,
}

/// `value`, or `null` where it is not finite.
fn finite_or_null<S: serde::Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        serializer.serialize_f64(*value)
    } else {
        serializer.serialize_none()
    }
}

/// The metrics of either scenario (serialised as the scenario's own fields).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum Metrics {
    /// Of `step`.
    Step(StepMetrics),
    /// Of `profile`.
    Profile(ProfileMetrics),
}

/// A scenario's metrics under the CLI's `--json` names, in the order of its output; `None`
/// for a time not reached (a rise or settling that did not happen). The relative error is
/// as computed, NaN where it is undefined ([`crate::sanity::relative_error_undefined_reason`]).
pub fn scenario_metrics(metrics: &Metrics) -> Vec<(&'static str, Option<f64>)> {
    match *metrics {
        Metrics::Step(m) => vec![
            ("overshoot_percent", Some(m.overshoot_percent)),
            ("residual_p2p_m", Some(m.residual_p2p_m)),
            ("rise_time_s", m.rise_time_s),
            ("settling_time_s", m.settling_time_s),
        ],
        Metrics::Profile(m) => vec![
            ("max_error_m", Some(m.max_error_m)),
            ("relative_error", Some(m.relative_error)),
            ("rms_error_m", Some(m.rms_error_m)),
            ("peak_current_a", Some(m.peak_current_a)),
            ("peak_speed_rad_s", Some(m.peak_speed_rad_s)),
        ],
    }
}

/// Which states the metrics read, by name: the reference EMA's by default; a variant names
/// its own (`left.rod_position`).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct MetricNames {
    /// The surface travel of the step metrics.
    pub surface_position: String,
    /// The rod position of the tracking error.
    pub rod_position: String,
    /// The motor current of the peak current.
    pub current: String,
    /// The motor speed of the peak speed.
    pub motor_speed: String,
}

impl Default for MetricNames {
    fn default() -> Self {
        Self {
            surface_position: "surface_position".into(),
            rod_position: "rod_position".into(),
            current: "motor_current".into(),
            motor_speed: "motor_speed".into(),
        }
    }
}

/// [`MetricNames`] resolved to state indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricStates {
    pub(super) surface_position: usize,
    pub(super) rod_position: usize,
    pub(super) current: usize,
    pub(super) motor_speed: usize,
}

impl MetricNames {
    /// The states of any `system` these names denote, looked up by its state names (for a
    /// system written by hand, such as a reference implementation).
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] naming a state the system does not have.
    pub fn resolve_system<S: OdeSystem + ?Sized>(
        &self,
        system: &S,
    ) -> Result<MetricStates, EmaError> {
        let find = |name: &str| {
            (0..system.dimension())
                .find(|&i| system.state_name(i) == name)
                .ok_or_else(|| EmaError::InvalidOption {
                    name: "metric state".into(),
                    value: name.into(),
                    allowed: "a state of the system".into(),
                })
        };
        Ok(MetricStates {
            surface_position: find(&self.surface_position)?,
            rod_position: find(&self.rod_position)?,
            current: find(&self.current)?,
            motor_speed: find(&self.motor_speed)?,
        })
    }

    /// The states of `model` these names denote.
    ///
    /// # Errors
    /// [`EmaError::Model`] naming a state the model does not have (with the nearest name).
    pub fn resolve(&self, model: &Model) -> Result<MetricStates, EmaError> {
        Ok(MetricStates {
            surface_position: model.state_index(&self.surface_position)?,
            rod_position: model.state_index(&self.rod_position)?,
            current: model.state_index(&self.current)?,
            motor_speed: model.state_index(&self.motor_speed)?,
        })
    }
}
