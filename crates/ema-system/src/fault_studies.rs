//! The fault and heating studies of the report: a jam at 0.5 s during the profile,
//! a frozen position sensor at 1.2 s during the step, and the winding temperature over the
//! profile repeated ten times, each a mission run with its traces.

use crate::error::EmaError;
use crate::faults::{Fault, FaultSchedule};
use crate::mission::{MissionOptions, MissionReport, run_mission};
use crate::parameters::EmaParameters;
use crate::scenario::{Scenario, SimulationOptions, TraceSink};
use ema_solver::model::Model;

/// Onset of the report's jam, s.
pub const JAM_ONSET: f64 = 0.5;
/// Onset of the report's frozen sensor, s.
pub const FROZEN_ONSET: f64 = 1.2;
/// Repeats of the profile in the heating study.
pub const HEATING_REPEATS: usize = 10;

/// Named columns of a trace, one row per kept sample: time first.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Columns {
    /// The column names (after `time`).
    pub names: Vec<String>,
    /// Rows: time (s), then each column.
    pub rows: Vec<Vec<f64>>,
}

impl Columns {
    /// The series `(time, column)` of the column named `name` (empty if absent).
    pub fn series(&self, name: &str) -> Vec<(f64, f64)> {
        match self.names.iter().position(|n| n == name) {
            Some(k) => self.rows.iter().map(|r| (r[0], r[k + 1])).collect(),
            None => Vec::new(),
        }
    }
}

/// Keeps the named quantities of every `every`-th sample.
struct Keep {
    wanted: Vec<String>,
    every: usize,
    seen: usize,
    picks: Vec<(bool, usize)>,
    columns: Columns,
}

impl TraceSink for Keep {
    fn begin(&mut self, model: &Model) {
        self.picks = self
            .wanted
            .iter()
            .filter_map(|name| match model.quantity(name).ok()? {
                ema_solver::model::Quantity::State(i) => Some((true, i)),
                ema_solver::model::Quantity::Signal(i) => Some((false, i)),
                ema_solver::model::Quantity::Input(_) => None,
            })
            .collect();
        self.columns.names = self.wanted.clone();
    }

    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]) {
        self.seen += 1;
        if !(self.seen - 1).is_multiple_of(self.every) {
            return;
        }
        let mut row = vec![time];
        for &(is_state, i) in &self.picks {
            let source = if is_state { state } else { signals };
            row.push(source.get(i).copied().unwrap_or(f64::NAN));
        }
        // The command, for the excursion plots.
        row.push(inputs.first().copied().unwrap_or(f64::NAN));
        self.columns.rows.push(row);
    }
}

/// One study: its report and its traces (with `position_command` as the last column).
#[derive(Debug, Clone, PartialEq)]
pub struct FaultStudy {
    /// The run's metrics.
    pub report: MissionReport,
    /// The kept traces.
    pub traces: Columns,
}

/// The three studies.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultStudies {
    /// Jam at [`JAM_ONSET`] during the profile.
    pub jam: FaultStudy,
    /// Frozen position sensor at [`FROZEN_ONSET`] during the step.
    pub frozen_sensor: FaultStudy,
    /// The profile repeated [`HEATING_REPEATS`] times.
    pub heating: FaultStudy,
}

fn study(
    parameters: &EmaParameters,
    scenario: Scenario,
    fault: Option<&str>,
    repeat: usize,
    columns: &[&str],
    every: usize,
    options: &SimulationOptions,
) -> Result<FaultStudy, EmaError> {
    let faults = match fault {
        Some(text) => FaultSchedule::new(vec![Fault::parse(text)?])?,
        None => FaultSchedule::none(),
    };
    let mut keep = Keep {
        wanted: columns.iter().map(|c| (*c).to_owned()).collect(),
        every,
        seen: 0,
        picks: Vec::new(),
        columns: Columns::default(),
    };
    let report = run_mission(
        parameters,
        scenario,
        None,
        &faults,
        options,
        &MissionOptions {
            repeat,
            ..MissionOptions::default()
        },
        &mut keep,
    )?;
    let mut traces = keep.columns;
    traces.names.push("position_command".into());
    Ok(FaultStudy { report, traces })
}

/// Runs the three studies on `parameters`.
///
/// # Errors
/// A failed run.
pub fn run_fault_studies(
    parameters: &EmaParameters,
    options: &SimulationOptions,
) -> Result<FaultStudies, EmaError> {
    Ok(FaultStudies {
        jam: study(
            parameters,
            Scenario::Profile,
            Some(&format!("jam@{JAM_ONSET}")),
            1,
            &[
                "contact_force",
                "anchorage_force",
                "transmission_force",
                "motor_current",
                "winding_temperature",
            ],
            10,
            options,
        )?,
        frozen_sensor: study(
            parameters,
            Scenario::Step,
            Some(&format!("position_sensor.frozen@{FROZEN_ONSET}")),
            1,
            &["surface_position", "rod_position", "measured_position"],
            10,
            options,
        )?,
        heating: study(
            parameters,
            Scenario::Profile,
            None,
            HEATING_REPEATS,
            &["winding_temperature", "housing_temperature"],
            100,
            options,
        )?,
    })
}
