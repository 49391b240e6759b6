//! # ema-python — the `ema` Python package's compiled core (`ema._ema`)
//!
//! Thin bindings of `ema-system`: parameters with dotted keys, the scenarios with their time
//! series as numpy arrays, the linear analyses, sweeps and the tolerance Monte Carlo. Every
//! computation runs with the interpreter released (`Python::detach`), so other Python threads
//! go on while the model is solved. Errors arrive as `ema.EmaError` (a `ValueError`) with the
//! Rust message. The pure-Python side (`python/ema/__init__.py`) adds the Dask path of the
//! Monte Carlo.
#![warn(missing_docs)]

use ema_solver::linear::{ModalAnalysis, Mode, closed_loop_stability};
use ema_system::Design;
use ema_system::calibration::{ChannelWeight, FitKey, FitRequest, Trace, fit};
use ema_system::linear::{
    LinearOptions, LoopConfiguration, OPEN_LOOP_INPUT, frequency_response, linear_model,
    modes as modal_report, position_loop_margins,
};
use ema_system::monte_carlo::{
    DistributionSpec, MonteCarloOptions, ToleranceSet, metric_names, run_monte_carlo,
    sample_metrics,
};
use ema_system::sweep::{
    SweepAxis, SweepOptions, SweepScenario, row_metrics, run_sweep, scenario_metrics,
};
use ema_system::{
    EmaError as RustError, EmaParameters, Method, ProfileTable, RunReport, Scenario,
    SimulationOptions, TraceSink, run_scenario,
};
use numpy::{IntoPyArray, PyArray1};
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};

pyo3::create_exception!(
    ema,
    EmaError,
    PyValueError,
    "An error of the ema library: a parameter out of range, an unknown key, a failed run. \
     The message is the library's, naming the key, its value and the allowed range."
);

/// How often a long computation looks for a signal (Ctrl-C), s: well inside the 0.5 s in
/// which a `KeyboardInterrupt` must arrive, and rare enough to cost nothing.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// Runs `work` with the interpreter released, on a thread of its own, while this thread looks
/// for signals every [`SIGNAL_POLL`]. When a signal handler raises (Ctrl-C gives
/// `KeyboardInterrupt`), every run in progress is interrupted
/// ([`ema_solver::integrate::interrupt`]: the integrations of all rayon workers stop within a
/// few hundred steps, and the samples not yet started are skipped), the work is waited for,
/// and the handler's exception is raised. A panic of the work arrives as a `RuntimeError`
/// with its message, never as a Rust panic across the boundary.
fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    std::thread::scope(|scope| {
        let (sender, receiver) = std::sync::mpsc::channel();
        let worker = scope.spawn(move || {
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            // The receiver lives until the scope ends; a failed send has nobody to tell.
            let _ = sender.send(());
            result
        });
        let mut receiver = receiver;
        loop {
            // The receiver is moved in and back: it may be used from one thread at a time.
            let (finished, back) = py.detach(move || {
                let finished = !matches!(
                    receiver.recv_timeout(SIGNAL_POLL),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout)
                );
                (finished, receiver)
            });
            receiver = back;
            if finished {
                break;
            }
            if let Err(raised) = py.check_signals() {
                let _stop = ema_solver::integrate::interrupt::request();
                // Waited for with the interpreter released, so that the handler's thread and
                // any other can run meanwhile; its result is dropped.
                let _ = py.detach(|| worker.join());
                return Err(raised);
            }
        }
        let outcome = py.detach(|| worker.join());
        // A signal that arrived as the work finished is raised now, before any result is
        // turned into Python objects.
        py.check_signals()?;
        match outcome {
            Ok(Ok(value)) => Ok(value),
            Ok(Err(panic)) | Err(panic) => Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "internal error in ema (please report it): {}",
                panic_text(&panic)
            ))),
        }
    })
}

/// The message of a panic's payload.
fn panic_text(payload: &Box<dyn std::any::Any + Send>) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".to_owned())
}

fn to_py(error: RustError) -> PyErr {
    EmaError::new_err(error.to_string())
}

fn invalid(name: &str, value: String, allowed: &str) -> PyErr {
    to_py(RustError::InvalidOption {
        name: name.to_owned(),
        value,
        allowed: allowed.to_owned(),
    })
}

/// The parameter set of the reference actuator, read and written by dotted key.
#[pyclass(name = "Parameters", module = "ema")]
#[derive(Clone)]
struct Parameters {
    inner: EmaParameters,
}

/// The value of a dotted key in a TOML table.
fn lookup<'t>(table: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    let mut parts = key.split('.');
    let mut value = table.get(parts.next()?)?;
    for part in parts {
        value = value.as_table()?.get(part)?;
    }
    Some(value)
}

fn toml_to_py(py: Python<'_>, value: &toml::Value) -> PyResult<Py<PyAny>> {
    match value {
        toml::Value::Float(v) => v.into_py_any(py),
        toml::Value::Integer(v) => v.into_py_any(py),
        toml::Value::Boolean(v) => v.into_py_any(py),
        toml::Value::String(v) => v.into_py_any(py),
        other => other.to_string().into_py_any(py),
    }
}

impl Parameters {
    fn table(&self) -> PyResult<toml::Table> {
        toml::Table::try_from(self.inner).map_err(|e| {
            to_py(RustError::Toml {
                message: e.to_string(),
            })
        })
    }
}

#[pymethods]
impl Parameters {
    /// The defaults of the model spec.
    #[new]
    fn new() -> Self {
        Self {
            inner: EmaParameters::default(),
        }
    }

    /// A parameter set from a (partial) TOML document over the defaults, validated.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        EmaParameters::from_toml_str(text)
            .map(|inner| Self { inner })
            .map_err(to_py)
    }

    /// A parameter set from a (partial) TOML file over the defaults, validated.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        EmaParameters::from_layers::<&str>(Some(&path), &[])
            .map(|inner| Self { inner })
            .map_err(to_py)
    }

    /// The whole set as TOML, with each key's unit and meaning as a comment (what
    /// `ema params` prints); `Parameters.from_toml` reads it back to the same set.
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_commented_toml().map_err(to_py)
    }

    /// Every dotted key, in file order.
    #[staticmethod]
    fn keys() -> Vec<String> {
        EmaParameters::keys()
    }

    /// `{dotted key: value}` for every key.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let table = self.table()?;
        let dict = PyDict::new(py);
        for key in EmaParameters::keys() {
            if let Some(value) = lookup(&table, &key) {
                dict.set_item(&key, toml_to_py(py, value)?)?;
            }
        }
        Ok(dict)
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __getitem__(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        let table = self.table()?;
        match lookup(&table, key) {
            Some(value) if !value.is_table() => toml_to_py(py, value),
            // The library's message: the nearest key, or what the key is.
            _ => Err(self
                .inner
                .number(key)
                .err()
                .map_or_else(|| EmaError::new_err(format!("no value at `{key}`")), to_py)),
        }
    }

    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let text = if value.is_instance_of::<PyBool>() {
            value.extract::<bool>()?.to_string()
        } else if value.is_instance_of::<PyString>() {
            toml::Value::String(value.extract::<String>()?).to_string()
        } else if let Ok(number) = value.extract::<f64>() {
            format!("{number:e}")
        } else {
            return Err(EmaError::new_err(format!(
                "cannot apply `{key}`: a parameter is a number, a bool or a string, not {}",
                value.get_type().name()?
            )));
        };
        self.inner
            .apply_setting(&format!("{key}={text}"))
            .map_err(to_py)
    }

    fn __contains__(&self, key: &str) -> bool {
        EmaParameters::keys().iter().any(|k| k == key)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let defaults = EmaParameters::default();
        let changed: Vec<String> = EmaParameters::keys()
            .into_iter()
            .filter_map(
                |key| match (self.inner.number(&key), defaults.number(&key)) {
                    (Ok(v), Ok(d)) if v != d => Some(format!("{key}={v:e}")),
                    _ => None,
                },
            )
            .collect();
        format!("ema.Parameters({})", changed.join(", "))
    }

    /// Pickling (for Dask and multiprocessing): the TOML text, read back exactly.
    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, (String,))> {
        let constructor = py.import("ema")?.getattr("_parameters_from_toml")?.unbind();
        Ok((constructor, (self.to_toml()?,)))
    }
}

/// The simulation options the `method` name (as the CLI's `--method`) describes.
fn simulation_options(
    method: Option<&str>,
    rtol: Option<f64>,
    atol: Option<f64>,
    fixed_step: f64,
) -> PyResult<SimulationOptions> {
    let method = method.unwrap_or("auto");
    let defaults = match method {
        "rosenbrock" => SimulationOptions::rosenbrock(),
        "adaptive" => SimulationOptions::dormand_prince(),
        _ => SimulationOptions::default(),
    };
    let method = match method {
        "auto" => Method::Auto,
        "adaptive" => Method::Adaptive,
        "trbdf2" => Method::TrBdf2,
        "rosenbrock" => Method::Rosenbrock,
        "rk4" => Method::FixedStep(fixed_step),
        "ros2" => Method::LinearlyImplicit(fixed_step),
        other => {
            return Err(invalid(
                "method",
                other.to_owned(),
                "auto | adaptive | trbdf2 | rosenbrock | rk4 | ros2",
            ));
        }
    };
    for (name, value) in [
        ("rtol", rtol),
        ("atol", atol),
        ("fixed_step", Some(fixed_step)),
    ] {
        if let Some(v) = value.filter(|v| !(*v > 0.0 && v.is_finite())) {
            return Err(invalid(name, v.to_string(), "finite and > 0"));
        }
    }
    Ok(SimulationOptions {
        method,
        relative_tolerance: rtol.unwrap_or(defaults.relative_tolerance),
        absolute_tolerance: atol.unwrap_or(defaults.absolute_tolerance),
        ..defaults
    })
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
fn metrics_dict<'py>(py: Python<'py>, report: &RunReport) -> PyResult<Bound<'py, PyDict>> {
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
fn _simulate<'py>(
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
    let options = simulation_options(method, rtol, atol, fixed_step)?;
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

fn linear_options(
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> LinearOptions {
    LinearOptions {
        clearance_closed: !keep_clearance,
        ideal_gear: !keep_gear_losses,
        remove_friction: !keep_friction,
        remove_inert_states: !keep_inert_states,
        ..LinearOptions::default()
    }
}

fn mode_dict<'py>(py: Python<'py>, mode: &Mode) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("freq_hz", mode.freq_hz)?;
    dict.set_item("damping_ratio", mode.damping_ratio)?;
    dict.set_item("damped_freq_hz", mode.damped_freq_hz)?;
    let participation = PyDict::new(py);
    for (part, share) in &mode.participation {
        participation.set_item(part, share)?;
    }
    dict.set_item("participation", participation)?;
    Ok(dict)
}

fn analysis_dicts<'py>(
    py: Python<'py>,
    analysis: &ModalAnalysis,
) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyList>)> {
    let modes = PyList::empty(py);
    for mode in &analysis.modes {
        modes.append(mode_dict(py, mode)?)?;
    }
    let poles = PyList::empty(py);
    for pole in &analysis.real_poles {
        let dict = PyDict::new(py);
        dict.set_item("eigenvalue", pole.eigenvalue)?;
        dict.set_item("time_constant_s", pole.time_constant_s)?;
        poles.append(dict)?;
    }
    Ok((modes, poles))
}

/// The structural and closed-loop modes, as `ema modes --json` gives them.
#[pyfunction]
#[pyo3(signature = (params, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
fn modes<'py>(
    py: Python<'py>,
    params: &Parameters,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let parameters = params.inner;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let report = py
        .detach(move || modal_report(&parameters, &options))
        .map_err(to_py)?;
    let (structural, structural_poles) = analysis_dicts(py, &report.structural)?;
    let (closed_loop, closed_poles) = analysis_dicts(py, &report.closed_loop)?;
    let dict = PyDict::new(py);
    dict.set_item("structural", structural)?;
    dict.set_item("closed_loop", closed_loop)?;
    let poles = PyDict::new(py);
    poles.set_item("structural", structural_poles)?;
    poles.set_item("closed_loop", closed_poles)?;
    dict.set_item("real_poles", poles)?;
    dict.set_item("series_formula_hz", report.series_formula_hz)?;
    dict.set_item("structural_stable", report.structural.is_stable())?;
    dict.set_item("closed_loop_stable", report.closed_loop.is_stable())?;
    Ok(dict)
}

/// The closed-loop frequency response from `input` to `output` at `frequencies` (Hz), with
/// the −3 dB bandwidth searched over `bandwidth_range` (Hz; default: the frequencies' span).
#[pyfunction]
#[pyo3(signature = (params, input, output, frequencies, bandwidth_range=None, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
#[allow(clippy::too_many_arguments)]
fn bode<'py>(
    py: Python<'py>,
    params: &Parameters,
    input: String,
    output: String,
    frequencies: Vec<f64>,
    bandwidth_range: Option<(f64, f64)>,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if frequencies.is_empty() {
        return Err(invalid("frequencies", "empty".into(), "at least one, Hz"));
    }
    let range = bandwidth_range.unwrap_or_else(|| {
        let lowest = frequencies.iter().copied().fold(f64::INFINITY, f64::min);
        let highest = frequencies
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        (lowest, highest)
    });
    let parameters = params.inner;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let report = py
        .detach(move || {
            frequency_response(&parameters, &options, &input, &output, &frequencies, range)
        })
        .map_err(to_py)?;
    let column = |f: fn(&ema_solver::linear::BodePoint) -> f64| -> Vec<f64> {
        report.points.iter().map(f).collect()
    };
    let dict = PyDict::new(py);
    dict.set_item("input", &report.input)?;
    dict.set_item("output", &report.output)?;
    dict.set_item("freq_hz", column(|p| p.freq_hz).into_pyarray(py))?;
    dict.set_item("magnitude", column(|p| p.magnitude).into_pyarray(py))?;
    dict.set_item("magnitude_db", column(|p| p.magnitude_db).into_pyarray(py))?;
    dict.set_item("phase_deg", column(|p| p.phase_deg).into_pyarray(py))?;
    dict.set_item("bandwidth_hz", report.bandwidth_hz)?;
    Ok(dict)
}

/// The gain and phase margins of the position loop, as `ema margins --json` gives them.
#[pyfunction]
#[pyo3(signature = (params, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
fn margins<'py>(
    py: Python<'py>,
    params: &Parameters,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let parameters = params.inner;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let margins = py
        .detach(move || -> Result<_, String> {
            let open_loop = linear_model(
                &parameters,
                &options,
                LoopConfiguration::OpenAtPositionError,
            )
            .map_err(|e| e.to_string())?;
            let stability = closed_loop_stability(
                &open_loop,
                open_loop
                    .input_index(OPEN_LOOP_INPUT)
                    .map_err(|e| e.to_string())?,
                open_loop
                    .output_index("measured_position")
                    .map_err(|e| e.to_string())?,
            )
            .map_err(|e| e.to_string())?;
            if !stability.is_stable() {
                return Err(format!(
                    "the closed position loop is unstable ({} poles with Re λ > 0), so gain \
                     and phase margins are not meaningful (see ema.modes)",
                    stability.unstable_poles.len()
                ));
            }
            position_loop_margins(&parameters, &options).map_err(|e| e.to_string())
        })
        .map_err(EmaError::new_err)?;
    let dict = PyDict::new(py);
    dict.set_item("gain_margin_db", margins.gain_margin_db)?;
    dict.set_item("phase_margin_deg", margins.phase_margin_deg)?;
    dict.set_item("crossover_hz", margins.crossover_hz)?;
    dict.set_item("phase_crossover_hz", margins.phase_crossover_hz)?;
    Ok(dict)
}

/// One or two parameters over lists of values, in parallel: one dict per point, in grid
/// order (the first key varies slowest), as the rows of `ema sweep --json`.
#[pyfunction]
#[pyo3(signature = (params, key, values, scenario, key2=None, values2=None, method=None, threads=None))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    params: &Parameters,
    key: String,
    values: Vec<f64>,
    scenario: &str,
    key2: Option<String>,
    values2: Option<Vec<f64>>,
    method: Option<&str>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let scenario: SweepScenario = scenario.parse().map_err(to_py)?;
    let check = |key: &str| params.inner.number(key).map_err(to_py);
    check(&key)?;
    let mut axes = vec![SweepAxis {
        key: key.clone(),
        values,
    }];
    match (key2, values2) {
        (Some(key2), Some(values2)) => {
            check(&key2)?;
            if key2.trim() == key.trim() {
                return Err(invalid(
                    "key2",
                    key2,
                    "a key other than `key` (a grid of one key against itself would set it \
                     twice per point, the second value winning)",
                ));
            }
            axes.push(SweepAxis {
                key: key2,
                values: values2,
            });
        }
        (None, None) => {}
        _ => {
            return Err(invalid(
                "key2",
                "given without values2 or the reverse".into(),
                "both or neither",
            ));
        }
    }
    for axis in &axes {
        params
            .inner
            .check_values(&axis.key, &axis.values)
            .map_err(to_py)?;
    }
    let options = SweepOptions {
        simulation: simulation_options(method, None, None, 1e-4)?,
        threads,
        ..SweepOptions::default()
    };
    let parameters = params.inner;
    let axes_for_run = axes.clone();
    let rows = interruptible(py, move || {
        run_sweep(&parameters, &axes_for_run, scenario, &options, &|_, _| {})
    })?
    .map_err(to_py)?;
    let list = PyList::empty(py);
    for row in rows {
        let dict = PyDict::new(py);
        for (axis, value) in axes.iter().zip(&row.values) {
            dict.set_item(&axis.key, value)?;
        }
        match &row.outcome {
            Ok(result) => {
                for (name, value) in row_metrics(result) {
                    dict.set_item(name, value)?;
                }
                dict.set_item("error", py.None())?;
            }
            Err(message) => dict.set_item("error", message)?,
        }
        list.append(dict)?;
    }
    Ok(list)
}

/// The tolerance set a Python mapping `{dotted key: {"distribution": ..., ...}}` describes.
fn tolerance_set(tolerances: &Bound<'_, PyDict>, base: &EmaParameters) -> PyResult<ToleranceSet> {
    let mut entries = Vec::with_capacity(tolerances.len());
    for (key, spec) in tolerances.iter() {
        let key: String = key.extract()?;
        let spec = spec.cast::<PyDict>().map_err(|_| {
            EmaError::new_err(format!(
                "tolerance of {key}: a dict such as {{\"distribution\": \"normal\", \
                 \"sigma\": ...}}"
            ))
        })?;
        let mut parsed = DistributionSpec::default();
        for (field, value) in spec.iter() {
            let field: String = field.extract()?;
            let number = || -> PyResult<f64> {
                value.extract::<f64>().map_err(|_| {
                    EmaError::new_err(format!("tolerance of {key}: `{field}` is not a number"))
                })
            };
            match field.as_str() {
                "distribution" => parsed.distribution = value.extract()?,
                "mean" => parsed.mean = Some(number()?),
                "sigma" => parsed.sigma = Some(number()?),
                "relative_sigma" => parsed.relative_sigma = Some(number()?),
                "lower" => parsed.lower = Some(number()?),
                "upper" => parsed.upper = Some(number()?),
                "truncate" => {
                    let (lower, upper): (f64, f64) = value.extract().map_err(|_| {
                        EmaError::new_err(format!(
                            "tolerance of {key}: `truncate` is a pair (lower, upper)"
                        ))
                    })?;
                    parsed.truncate = Some([lower, upper]);
                }
                other => {
                    return Err(invalid(
                        &format!("tolerance of {key}"),
                        other.to_owned(),
                        "distribution, mean, sigma, relative_sigma, truncate, lower, upper",
                    ));
                }
            }
        }
        entries.push((key, parsed));
    }
    ToleranceSet::new(entries, base).map_err(to_py)
}

/// The tolerance set of a TOML document (what `ema montecarlo --tolerances` reads), as a
/// dict `{dotted key: {field: value}}` that `monte_carlo` takes.
#[pyfunction]
fn read_tolerances<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyDict>> {
    let entries: std::collections::BTreeMap<String, DistributionSpec> = toml::from_str(text)
        .map_err(|e| {
            to_py(RustError::Toml {
                message: e.to_string(),
            })
        })?;
    let dict = PyDict::new(py);
    for (key, spec) in entries {
        let fields = PyDict::new(py);
        fields.set_item("distribution", spec.distribution)?;
        for (name, value) in [
            ("mean", spec.mean),
            ("sigma", spec.sigma),
            ("relative_sigma", spec.relative_sigma),
            ("lower", spec.lower),
            ("upper", spec.upper),
        ] {
            if let Some(value) = value {
                fields.set_item(name, value)?;
            }
        }
        if let Some([lower, upper]) = spec.truncate {
            fields.set_item("truncate", (lower, upper))?;
        }
        dict.set_item(key, fields)?;
    }
    Ok(dict)
}

/// Samples `start..stop` of a Monte Carlo study, in parallel on `threads` (default: one per
/// core): a dict with `index` (int64), `keys`, `values` ({key: array}), `metric_names`,
/// `metrics` ({name: array}, NaN for a failed sample or an undefined metric) and `errors`
/// (None or the message, per sample).
#[pyfunction]
#[pyo3(signature = (params, tolerances, start, stop, scenario="profile", seed=0, method=None, threads=None))]
#[allow(clippy::too_many_arguments)]
fn _monte_carlo_batch<'py>(
    py: Python<'py>,
    params: &Parameters,
    tolerances: &Bound<'py, PyDict>,
    start: u64,
    stop: u64,
    scenario: &str,
    seed: u64,
    method: Option<&str>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if stop < start {
        return Err(invalid(
            "stop",
            stop.to_string(),
            &format!(">= start = {start}"),
        ));
    }
    let base = params.inner;
    let set = tolerance_set(tolerances, &base)?;
    ema_system::sanity::check_tolerance_bounds(&base, &set).map_err(to_py)?;
    let scenario: Scenario = scenario.parse().map_err(to_py)?;
    let options = MonteCarloOptions {
        scenario,
        seed,
        simulation: simulation_options(method, None, None, 1e-4)?,
        threads,
        ..MonteCarloOptions::default()
    };
    let keys = set.keys();
    let names = metric_names(scenario);
    let (index, values, metrics, errors) = interruptible(py, move || {
        let samples = run_monte_carlo(&base, &set, &options, start..stop, &|_, _| {})?;
        let count = samples.len();
        let mut values = vec![Vec::with_capacity(count); set.tolerances().len()];
        let mut metrics = vec![Vec::with_capacity(count); names.len()];
        let mut index = Vec::with_capacity(count);
        let mut errors = Vec::with_capacity(count);
        for sample in samples {
            index.push(sample.index as i64);
            for (column, value) in values.iter_mut().zip(&sample.values) {
                column.push(*value);
            }
            let row = match &sample.outcome {
                Ok(m) => sample_metrics(m),
                Err(_) => vec![f64::NAN; names.len()],
            };
            for (column, value) in metrics.iter_mut().zip(row) {
                column.push(value);
            }
            errors.push(sample.outcome.err());
        }
        Ok::<_, RustError>((index, values, metrics, errors))
    })?
    .map_err(to_py)?;
    let dict = PyDict::new(py);
    dict.set_item("index", index.into_pyarray(py))?;
    dict.set_item("keys", keys.clone())?;
    let values_dict = PyDict::new(py);
    for (key, column) in keys.iter().zip(values) {
        values_dict.set_item(key, column.into_pyarray(py))?;
    }
    dict.set_item("values", values_dict)?;
    let names = metric_names(scenario);
    dict.set_item("metric_names", names.clone())?;
    let metrics_dict = PyDict::new(py);
    for (name, column) in names.iter().zip(metrics) {
        metrics_dict.set_item(*name, column.into_pyarray(py))?;
    }
    dict.set_item("metrics", metrics_dict)?;
    dict.set_item("errors", errors)?;
    Ok(dict)
}

/// A trace from Python: a path to its CSV, or its columns (`time_s` first among them, each
/// a sequence of floats, in the order given).
fn python_trace(
    path: Option<std::path::PathBuf>,
    columns: Option<Vec<(String, Vec<f64>)>>,
) -> PyResult<Trace> {
    match (path, columns) {
        (Some(path), None) => Trace::from_path(&path).map_err(to_py),
        (None, Some(mut columns)) => {
            let Some(at) = columns.iter().position(|(name, _)| name == "time_s") else {
                let names: Vec<&str> = columns.iter().map(|(n, _)| n.as_str()).collect();
                return Err(invalid(
                    "trace",
                    format!("columns {}", names.join(", ")),
                    "a column `time_s` (s, strictly increasing) beside the inputs and channels",
                ));
            };
            let (_, times) = columns.remove(at);
            Trace::from_columns(times, columns).map_err(to_py)
        }
        _ => Err(invalid(
            "trace",
            "both a path and columns, or neither".into(),
            "a path to a CSV, a dict of arrays or a pandas DataFrame",
        )),
    }
}

/// Fits `keys` (each `(key, low, high)`, the bounds None for the defaults) of `params` to a
/// trace (a path, or its columns): a dict of the fields `ema fit --json` prints, with the
/// time and each channel's measured and fitted values as numpy arrays.
#[pyfunction]
#[pyo3(signature = (params, keys, path=None, columns=None, channels=Vec::new(), weights=Vec::new(), starts=1, seed=0, max_iterations=50))]
#[allow(clippy::too_many_arguments)]
fn _fit<'py>(
    py: Python<'py>,
    params: &Parameters,
    keys: Vec<(String, Option<f64>, Option<f64>)>,
    path: Option<std::path::PathBuf>,
    columns: Option<Vec<(String, Vec<f64>)>>,
    channels: Vec<String>,
    weights: Vec<(String, f64)>,
    starts: usize,
    seed: u64,
    max_iterations: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let trace = python_trace(path, columns)?;
    let mut fitted = Vec::with_capacity(keys.len());
    for (key, low, high) in keys {
        let text = match (low, high) {
            (Some(low), Some(high)) => format!("{key}={low:e}:{high:e}"),
            (None, None) => key,
            _ => {
                return Err(invalid("fit", key, "both bounds (low, high) or neither"));
            }
        };
        fitted.push(FitKey::parse(&text).map_err(to_py)?);
    }
    let mut request = FitRequest::new(fitted);
    request.channels = channels;
    request.weights = weights
        .into_iter()
        .map(|(channel, weight)| ChannelWeight::parse(&format!("{channel}={weight:e}")))
        .collect::<Result<_, _>>()
        .map_err(to_py)?;
    request.starts = starts;
    request.seed = seed;
    request.max_iterations = max_iterations;
    let design = Design::reference(&params.inner);
    let report = interruptible(py, move || fit(&design, &trace, &request))?.map_err(to_py)?;

    let dict = PyDict::new(py);
    let estimates = PyDict::new(py);
    for e in &report.estimates {
        let entry = PyDict::new(py);
        entry.set_item("value", e.value)?;
        entry.set_item("std_error", e.std_error)?;
        entry.set_item("ci95_low", e.ci95_low)?;
        entry.set_item("ci95_high", e.ci95_high)?;
        entry.set_item("start", e.start)?;
        entry.set_item("bounds", e.bounds)?;
        estimates.set_item(&e.key, entry)?;
    }
    dict.set_item("estimates", estimates)?;
    let correlation = PyDict::new(py);
    let names: Vec<&str> = report.estimates.iter().map(|e| e.key.as_str()).collect();
    correlation.set_item("keys", names)?;
    correlation.set_item("matrix", report.correlation.clone())?;
    dict.set_item("correlation", correlation)?;
    let (residual_rms, channel_weights, measured, fitted) = (
        PyDict::new(py),
        PyDict::new(py),
        PyDict::new(py),
        PyDict::new(py),
    );
    for c in &report.channels {
        residual_rms.set_item(&c.name, c.residual_rms)?;
        channel_weights.set_item(&c.name, c.weight)?;
        measured.set_item(&c.name, c.measured.clone().into_pyarray(py))?;
        fitted.set_item(&c.name, c.fitted.clone().into_pyarray(py))?;
    }
    dict.set_item("residual_rms", residual_rms)?;
    dict.set_item("weights", channel_weights)?;
    dict.set_item("converged", report.converged)?;
    dict.set_item("stop_reason", &report.stop_reason)?;
    dict.set_item("iterations", report.iterations)?;
    dict.set_item("simulations", report.simulations)?;
    dict.set_item("sensitivity_runs", report.sensitivity_runs)?;
    dict.set_item("wall_time_s", report.wall_time_s)?;
    dict.set_item("warnings", report.warnings.clone())?;
    dict.set_item("time", report.times.clone().into_pyarray(py))?;
    dict.set_item("measured", measured)?;
    dict.set_item("fitted", fitted)?;
    let sets = &report.parameters;
    let fitted_params = Parameters {
        inner: *sets.get("").map_err(to_py)?,
    };
    dict.set_item("params", Py::new(py, fitted_params)?)?;
    Ok(dict)
}

/// The compiled core of the `ema` package.
#[pymodule]
fn _ema(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // NumPy's C API is looked up once, here: looked up later, a pending KeyboardInterrupt
    // makes the import fail inside the numpy crate, which then panics.
    let _ = PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add("EmaError", m.py().get_type::<EmaError>())?;
    m.add_class::<Parameters>()?;
    m.add_function(wrap_pyfunction!(_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(bode, m)?)?;
    m.add_function(wrap_pyfunction!(margins, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(read_tolerances, m)?)?;
    m.add_function(wrap_pyfunction!(_monte_carlo_batch, m)?)?;
    m.add_function(wrap_pyfunction!(_fit, m)?)?;
    Ok(())
}
