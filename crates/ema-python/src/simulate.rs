//! `ema.simulate`: a scenario's run, its metrics and statistics as dicts and its time series
//! as numpy arrays; the solver options by the CLI's names.

use crate::error::{EmaError, invalid, to_py};
use crate::interrupt::interruptible;
use crate::parameters::Parameters;
use ema_system::sweep::scenario_metrics;
use ema_system::{
    ProfileTable, RunReport, Scenario, SimulationOptions, SolverRequest, TraceSink, run_scenario,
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

/// The metrics under the names of `ema simulate --json`; a metric not reached, or a relative
/// error that is undefined, is `None`.
pub(crate) fn metrics_dict<'py>(
    py: Python<'py>,
    report: &RunReport,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (name, value) in scenario_metrics(&report.metrics) {
        dict.set_item(name, value.filter(|v| v.is_finite()))?;
    }
    Ok(dict)
}

fn statistics_dict<'py>(py: Python<'py>, report: &RunReport) -> PyResult<Bound<'py, PyDict>> {
    let s = report.statistics;
    let dict = PyDict::new(py);
    dict.set_item("steps", s.accepted_steps)?;
    dict.set_item("rejected_steps", s.rejected_steps)?;
    dict.set_item("rhs_evaluations", s.rhs_evaluations)?;
    dict.set_item("jacobian_evaluations", s.jacobian_evaluations)?;
    dict.set_item("factorisations", s.factorisations)?;
    dict.set_item("sparse_factorisations", s.sparse_factorisations)?;
    dict.set_item("wall_time_s", report.wall_time_s)?;
    Ok(dict)
}

/// Runs a scenario; returns `(metrics, statistics, time, {name: series})` with the series
/// as numpy arrays, each handed over without a copy.
#[pyfunction]
#[pyo3(signature = (params, scenario, command=None, method=None, rtol=None, atol=None, fixed_step=1e-4, trace=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn _simulate<'py>(
    py: Python<'py>,
    params: &Parameters,
    scenario: &str,
    command: Option<&Bound<'py, PyAny>>,
    method: Option<&str>,
    rtol: Option<f64>,
    atol: Option<f64>,
    fixed_step: f64,
    trace: bool,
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
    let parameters = params.inner;
    let (report, columns) = interruptible(py, move || {
        let mut columns = Columns {
            names: Vec::new(),
            time: Vec::new(),
            columns: Vec::new(),
        };
        let report = if trace {
            run_scenario(
                &parameters,
                scenario,
                profile.as_ref(),
                &options,
                &mut columns,
            )
        } else {
            run_scenario(
                &parameters,
                scenario,
                profile.as_ref(),
                &options,
                &mut ema_system::NoTrace,
            )
        };
        report.map(|report| (report, columns))
    })?
    .map_err(to_py)?;
    let series = PyDict::new(py);
    for (name, column) in columns.names.iter().zip(columns.columns) {
        if !series.contains(name)? {
            series.set_item(name, column.into_pyarray(py))?;
        }
    }
    let time: Bound<'py, PyArray1<f64>> = columns.time.into_pyarray(py);
    (
        metrics_dict(py, &report)?,
        statistics_dict(py, &report)?,
        time,
        series,
    )
        .into_bound_py_any(py)
}
