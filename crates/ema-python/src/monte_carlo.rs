//! `ema.read_tolerances` and the Monte Carlo's batches (`ema.monte_carlo`, and the Dask path
//! of `python/ema/__init__.py`).

use crate::error::{EmaError, invalid, to_py};
use crate::interrupt::interruptible;
use crate::model;
use crate::simulate::simulation_options;
use ema_system::design::ParameterSets;
use ema_system::monte_carlo::{
    DistributionSpec, MonteCarloOptions, ToleranceSet, metric_names, run_design_monte_carlo,
    sample_metrics,
};
use ema_system::{EmaError as RustError, Scenario};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The tolerance set a Python mapping `{scoped key: {"distribution": ..., ...}}` describes.
fn tolerance_set(tolerances: &Bound<'_, PyDict>, base: &ParameterSets) -> PyResult<ToleranceSet> {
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
    ToleranceSet::for_sets(entries, base).map_err(to_py)
}

/// The tolerance set of a TOML document (what `ema montecarlo --tolerances` reads), as a
/// dict `{dotted key: {field: value}}` that `monte_carlo` takes.
#[pyfunction]
pub(crate) fn read_tolerances<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyDict>> {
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
pub(crate) fn _monte_carlo_batch<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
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
    let design = model::design_of(params)?;
    let set = tolerance_set(tolerances, design.parameters())?;
    ema_system::sanity::check_tolerance_bounds_for(design.parameters(), &set).map_err(to_py)?;
    let scenario: Scenario = scenario.parse().map_err(to_py)?;
    let options = MonteCarloOptions {
        scenario,
        seed,
        simulation: simulation_options(method, None, None, None)?,
        threads,
        ..MonteCarloOptions::default()
    };
    let keys = set.keys();
    let names = metric_names(scenario);
    let (index, values, metrics, errors) = interruptible(py, move || {
        let samples = run_design_monte_carlo(&design, &set, &options, start..stop, &|_, _| {})?;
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
