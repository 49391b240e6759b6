//! The spec's scenarios: what each commands, for how long, and on which metric grid.

use crate::command::{Command, ProfileTable};
use crate::error::{EmaError, format_distinct, format_number};

/// Time of the step command, s.
pub const STEP_TIME: f64 = 0.1;
/// Height of the step command, m (1 mm).
pub const STEP_AMPLITUDE: f64 = 1e-3;
/// Simulated time of the step scenario, s.
pub const STEP_DURATION: f64 = 2.0;
/// Window of the residual peak-to-peak of the step, s.
pub const RESIDUAL_WINDOW: (f64, f64) = (1.5, 2.0);
/// Metric grid of the step scenario, s.
pub const STEP_SAMPLE_INTERVAL: f64 = 1e-4;
/// Metric grid of the profile scenario, s.
pub const PROFILE_SAMPLE_INTERVAL: f64 = 1e-3;
/// Half-width of the settling band, as a fraction of the step.
pub const SETTLING_BAND: f64 = 0.05;
/// Longest profile that is simulated, s (about 2.8 h): ten million metric samples on the 1 ms
/// grid, a CSV trace of about 3 GB. A longer table (or a time typed in ms) is refused before
/// the run rather than left to fill a disk.
pub const MAX_PROFILE_DURATION_S: f64 = 1e4;
/// A scenario of the spec (serialised by its name, `step` or `profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    /// 1 mm rod-position step at t = 0.1 s, 2 s simulated.
    Step,
    /// The command profile, linearly interpolated, over its length (40 s built in).
    Profile,
}

impl std::str::FromStr for Scenario {
    type Err = EmaError;
    fn from_str(text: &str) -> Result<Self, EmaError> {
        match text {
            "step" => Ok(Scenario::Step),
            "profile" => Ok(Scenario::Profile),
            other => Err(EmaError::InvalidOption {
                name: "scenario".into(),
                value: other.into(),
                allowed: "step | profile".into(),
            }),
        }
    }
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Scenario::Step => "step",
            Scenario::Profile => "profile",
        })
    }
}

/// What a scenario integrates: its command, its end time and its metric grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSetup {
    /// The rod-position command.
    pub command: Command,
    /// End of the run (it starts at 0 s from rest), s.
    pub end_time: f64,
    /// Interval of the metric grid, s.
    pub sample_interval: f64,
}

/// The setup of `scenario`; `profile` replaces the built-in profile.
pub fn scenario_setup(
    scenario: Scenario,
    profile: Option<&ProfileTable>,
) -> Result<ScenarioSetup, EmaError> {
    let setup = match scenario {
        Scenario::Step => ScenarioSetup {
            command: Command::Step {
                time: STEP_TIME,
                amplitude: STEP_AMPLITUDE,
            },
            end_time: STEP_DURATION,
            sample_interval: STEP_SAMPLE_INTERVAL,
        },
        Scenario::Profile => {
            let table = match profile {
                Some(table) => table.clone(),
                None => ProfileTable::builtin()?,
            };
            let end_time = table.end_time();
            ScenarioSetup {
                command: Command::Profile(table),
                end_time,
                sample_interval: PROFILE_SAMPLE_INTERVAL,
            }
        }
    };
    if !(setup.end_time > 0.0 && setup.end_time <= MAX_PROFILE_DURATION_S) {
        return Err(EmaError::InvalidOption {
            name: "profile end time".into(),
            value: format!(
                "{} s",
                format_distinct(setup.end_time, MAX_PROFILE_DURATION_S)
            ),
            allowed: format!(
                "> 0 s and at most {} s (the run starts at 0 s; are the times in seconds?)",
                format_number(MAX_PROFILE_DURATION_S)
            ),
        });
    }
    Ok(setup)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_names_parse() {
        assert_eq!("step".parse::<Scenario>().unwrap(), Scenario::Step);
        assert_eq!("profile".parse::<Scenario>().unwrap(), Scenario::Profile);
        assert!(
            "ramp"
                .parse::<Scenario>()
                .unwrap_err()
                .to_string()
                .contains("step | profile")
        );
    }
}
