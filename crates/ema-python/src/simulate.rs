//! `ema.simulate`: a scenario's run, plain or a mission, of a model or of the reference; its
//! metrics and statistics as dicts and its time series as numpy arrays; the solver options by
//! the CLI's names.

use crate::documents::document_dict;
use crate::error::{EmaError, invalid, to_py};
use crate::interrupt::interruptible;
use crate::model;
use ema_system::faults::FaultSchedule;
use ema_system::mission::{MissionOptions, run_design_mission};
use ema_system::scenario::{Metrics, run_design_scenario};
use ema_system::{
    EmaError as RustError, ProfileTable, RunReport, Scenario, SimulationOptions, SolverRequest,
    TraceSink,
};
use numpy::{IntoPyArray, PyArray1};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The simulation options the `method` name (as the CLI's `--method`) and the tolerances
/// describe, checked by the library; `fixed_step` is `None` for the library's default.
pub(crate) fn simulation_options(
    method: Option<&str>,
    rtol: Option<f64>,
    atol: Option<f64>,
    fixed_step: Option<f64>,
) -> PyResult<SimulationOptions> {
    let defaults = SolverRequest::default();
    SolverRequest {
        method: method
            .map_or(Ok(defaults.method), str::parse)
            .map_err(to_py)?,
        relative_tolerance: rtol,
        absolute_tolerance: atol,
        fixed_step: fixed_step.unwrap_or(defaults.fixed_step),
        ..defaults
    }
    .options()
    .map_err(to_py)
}

/// The command profile a Python value describes: a path to a CSV (time in s, command in mm,
/// as `ema simulate --profile`) or a pair `(times_s, positions_m)`.
fn profile_table(command: &Bound<'_, PyAny>) -> PyResult<ProfileTable> {
    if let Ok((times, positions)) = command.extract::<(Vec<f64>, Vec<f64>)>() {
        return ProfileTable::new(times, positions).map_err(to_py);
    }
    let path: std::path::PathBuf = command.extract().map_err(|_| {
        EmaError::new_err(
            "command: a path to a profile CSV (time in s, command in mm) or a pair \
             (times_s, positions_m)",
        )
    })?;
    ProfileTable::from_path(&path).map_err(to_py)
}

/// Keeps every metric sample of a run, one column per quantity.
struct Columns {
    names: Vec<String>,
    time: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

impl TraceSink for Columns {
    fn begin(&mut self, model: &ema_solver::model::Model) {
        self.names = model
            .state_names()
            .iter()
            .chain(model.input_names())
            .chain(model.signal_names())
            .cloned()
            .collect();
        self.columns = vec![Vec::new(); self.names.len()];
    }

    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]) {
        self.time.push(time);
        for (column, value) in self
            .columns
            .iter_mut()
            .zip(state.iter().chain(inputs).chain(signals))
        {
            column.push(*value);
        }
    }
}

/// The solver's counts and the wall time under the names of `ema simulate --json`.
fn statistics_dict<'py>(py: Python<'py>, report: &RunReport) -> PyResult<Bound<'py, PyDict>> {
    let dict = document_dict(py, &report.statistics)?;
    dict.set_item("wall_time_s", report.wall_time_s)?;
    Ok(dict)
}

/// What a mission run adds to a scenario (`simulate(faults=..., repeat=..., ...)`): the
/// faults, the profile's repeats, the detection threshold and the drive's efficiency, as
/// `ema simulate --fault/--repeat/--detection-threshold/--drive-efficiency` take them.
struct MissionChoice {
    faults: Vec<String>,
    repeat: Option<usize>,
    detection_threshold: Option<f64>,
    drive_efficiency: Option<f64>,
    /// A mission run without faults or repeats (`--energy`).
    forced: bool,
}

impl MissionChoice {
    /// The run's faults and options, when it is a mission run: with faults, repeats or
    /// `mission=True`. A set with the winding's thermal network on does not make one by
    /// itself: a plain run refuses it, and `mission=True` runs its heating.
    ///
    /// # Errors
    /// A fault that does not parse (named as `faults`); a mission's option given to a plain
    /// run, where it would act on nothing; repeats of the step, which runs once.
    fn resolve(self, scenario: Scenario) -> PyResult<Option<(FaultSchedule, MissionOptions)>> {
        let is_mission = self.forced || !self.faults.is_empty() || self.repeat.is_some();
        if !is_mission {
            for (name, value) in [
                ("detection_threshold", self.detection_threshold),
                ("drive_efficiency", self.drive_efficiency),
            ] {
                if let Some(value) = value {
                    return Err(invalid(
                        name,
                        value.to_string(),
                        "only in a mission run (faults, repeat or mission=True): a plain run \
                         detects nothing and meters no drive",
                    ));
                }
            }
            return Ok(None);
        }
        if let (Scenario::Step, Some(repeat)) = (scenario, self.repeat.filter(|r| *r != 1)) {
            return Err(invalid(
                "repeat",
                repeat.to_string(),
                "1 with scenario=\"step\" (the profile is what repeats; the step runs once)",
            ));
        }
        let schedule = FaultSchedule::none()
            .with_options(&self.faults)
            .map_err(|e| to_py(python_names(e)))?;
        let defaults = MissionOptions::default();
        Ok(Some((
            schedule,
            MissionOptions {
                detection_threshold: self
                    .detection_threshold
                    .unwrap_or(defaults.detection_threshold),
                repeat: self.repeat.unwrap_or(defaults.repeat),
                drive_efficiency: self.drive_efficiency.unwrap_or(defaults.drive_efficiency),
                // A mission run models every winding's heating, as `ema simulate` does.
                thermal: true,
            },
        )))
    }
}

/// `error` with the mission's options under the names `simulate` takes them by (the library
/// names them as the command line does: `--fault`, `--repeat`).
fn python_names(error: RustError) -> RustError {
    match error {
        RustError::InvalidOption {
            name,
            value,
            allowed,
        } => {
            let name = match name.as_str() {
                "--fault" => "faults",
                "--repeat" => "repeat",
                "detection threshold" => "detection_threshold",
                "drive efficiency" => "drive_efficiency",
                _ => name.as_str(),
            }
            .to_owned();
            RustError::InvalidOption {
                name,
                value,
                allowed,
            }
        }
        other => other,
    }
}

/// A run's figures, plain or mission: the first chain's metrics, every chain's, the solver's
/// counts and, of a mission, its report as JSON.
struct RunFigures {
    report: RunReport,
    chains: Vec<(String, Metrics)>,
    mission: Option<String>,
}

/// Runs a scenario on a model (or the reference on a parameter set), a mission run when
/// `mission` asks for one; returns `(metrics, statistics, time, {name: series}, {chain:
/// metrics}, mission)` with the series as numpy arrays, each handed over without a copy;
/// `metrics` are the first chain's, `mission` the JSON text of the mission's report or None.
#[pyfunction]
#[pyo3(signature = (params, scenario, command=None, method=None, rtol=None, atol=None, fixed_step=1e-4, trace=true, faults=Vec::new(), repeat=None, detection_threshold=None, drive_efficiency=None, mission=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn _simulate<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    scenario: &str,
    command: Option<&Bound<'py, PyAny>>,
    method: Option<&str>,
    rtol: Option<f64>,
    atol: Option<f64>,
    fixed_step: f64,
    trace: bool,
    faults: Vec<String>,
    repeat: Option<usize>,
    detection_threshold: Option<f64>,
    drive_efficiency: Option<f64>,
    mission: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let scenario: Scenario = scenario.parse().map_err(to_py)?;
    let profile = command.map(profile_table).transpose()?;
    if let (Scenario::Step, Some(_)) = (scenario, &profile) {
        return Err(invalid(
            "command",
            "a profile".into(),
            "only with scenario=\"profile\" (the step scenario does not read a profile)",
        ));
    }
    let options = simulation_options(method, rtol, atol, Some(fixed_step))?;
    let design = model::design_of(params)?;
    let mission = MissionChoice {
        faults,
        repeat,
        detection_threshold,
        drive_efficiency,
        forced: mission,
    }
    .resolve(scenario)?;
    let (run, columns) = interruptible(py, move || {
        let mut columns = Columns {
            names: Vec::new(),
            time: Vec::new(),
            columns: Vec::new(),
        };
        let sink: &mut dyn TraceSink = if trace {
            &mut columns
        } else {
            &mut ema_system::NoTrace
        };
        let profile = profile.as_ref();
        let run = match &mission {
            None => run_design_scenario(&design, scenario, profile, &options, sink).map(|run| {
                RunFigures {
                    report: run.report,
                    chains: run
                        .chains
                        .into_iter()
                        .map(|c| (c.chain, c.metrics))
                        .collect(),
                    mission: None,
                }
            }),
            Some((faults, mission)) => run_design_mission(
                &design, scenario, profile, faults, &options, mission, sink,
            )
            .map(|report| RunFigures {
                report: RunReport {
                    metrics: report.metrics,
                    statistics: report.statistics,
                    wall_time_s: report.wall_time_s,
                },
                mission: Some(report.to_json().to_string()),
                chains: report
                    .chains
                    .into_iter()
                    .map(|c| (c.chain, c.metrics))
                    .collect(),
            }),
        };
        run.map(|run| (run, columns))
    })?
    .map_err(|e| to_py(python_names(e)))?;
    let series = PyDict::new(py);
    for (name, column) in columns.names.iter().zip(columns.columns) {
        if !series.contains(name)? {
            series.set_item(name, column.into_pyarray(py))?;
        }
    }
    let time: Bound<'py, PyArray1<f64>> = columns.time.into_pyarray(py);
    let chains = PyDict::new(py);
    for (chain, metrics) in &run.chains {
        chains.set_item(chain, document_dict(py, metrics)?)?;
    }
    (
        document_dict(py, &run.report.metrics)?,
        statistics_dict(py, &run.report)?,
        time,
        series,
        chains,
        run.mission,
    )
        .into_bound_py_any(py)
}
