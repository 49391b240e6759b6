//! `ema.fit`: a model's parameters estimated from a measured trace.

use crate::documents::document_dict;
use crate::error::{invalid, to_py};
use crate::interrupt::interruptible;
use crate::model::design_of;
use crate::parameters::Parameters;
use ema_system::calibration::{ChannelWeight, FitKey, FitRequest, Trace, fit};
use ema_system::documents::FitSummary;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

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

/// Fits `keys` (each `(key, low, high)`, the bounds None for the defaults) of a model (or the
/// reference on a parameter set) to a trace (a path, or its columns): a dict of the fields
/// `ema fit --json` prints, with the time and each channel's measured and fitted values as
/// numpy arrays, the fitted parameter file, and the fitted shared parameter set.
#[pyfunction]
#[pyo3(signature = (params, keys, path=None, columns=None, channels=Vec::new(), weights=Vec::new(), starts=1, seed=0, max_iterations=50))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn _fit<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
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
    let design = design_of(params)?;
    let report = interruptible(py, move || fit(&design, &trace, &request))?.map_err(to_py)?;

    // The document `ema fit --json` prints, then the series and the fitted sets.
    let dict = document_dict(py, &FitSummary::new(&report))?;
    let (measured, fitted) = (PyDict::new(py), PyDict::new(py));
    for c in &report.channels {
        measured.set_item(&c.name, c.measured.clone().into_pyarray(py))?;
        fitted.set_item(&c.name, c.fitted.clone().into_pyarray(py))?;
    }
    dict.set_item("time", report.times.clone().into_pyarray(py))?;
    dict.set_item("measured", measured)?;
    dict.set_item("fitted", fitted)?;
    let sets = &report.parameters;
    dict.set_item("parameter_file", sets.to_commented_toml().map_err(to_py)?)?;
    // The shared set as a parameter set of its own, for the reference and every model
    // declared on it.
    if let Ok(shared) = sets.get("") {
        dict.set_item("params", Py::new(py, Parameters { inner: *shared })?)?;
    }
    Ok(dict)
}
