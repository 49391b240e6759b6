//! `ema.sweep`: one or two parameters over values, in parallel, as the rows of `ema sweep`.

use crate::documents::document_dict;
use crate::error::{invalid, to_py};
use crate::interrupt::interruptible;
use crate::model;
use crate::simulate::simulation_options;
use ema_system::sweep::{SweepAxis, SweepOptions, SweepScenario, run_design_sweep};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// One or two parameters (scoped keys of a model: `right.prsm.clearance`) over lists of
/// values, in parallel: one dict per point, in grid order (the first key varies slowest), as
/// the rows of `ema sweep --json`.
#[pyfunction]
#[pyo3(signature = (params, key, values, scenario, key2=None, values2=None, method=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sweep<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    key: String,
    values: Vec<f64>,
    scenario: &str,
    key2: Option<String>,
    values2: Option<Vec<f64>>,
    method: Option<&str>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let scenario: SweepScenario = scenario.parse().map_err(to_py)?;
    let design = model::design_of(params)?;
    // An unknown key, and one no part reads, are refused (as `ema sweep` refuses them).
    let check = |key: &str| design.check_key_acts(key).map_err(to_py);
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
        design
            .parameters()
            .check_values(&axis.key, &axis.values)
            .map_err(to_py)?;
    }
    let options = SweepOptions {
        simulation: simulation_options(method, None, None, None)?,
        threads,
        ..SweepOptions::default()
    };
    let axes_for_run = axes.clone();
    let rows = interruptible(py, move || {
        run_design_sweep(&design, &axes_for_run, scenario, &options, &|_, _| {})
    })?
    .map_err(to_py)?;
    let list = PyList::empty(py);
    for row in rows {
        // The point's metrics as `ema sweep --json` has them, under the axes' own keys.
        let dict = match &row.outcome {
            Ok(result) => document_dict(py, result)?,
            Err(_) => PyDict::new(py),
        };
        for (axis, value) in axes.iter().zip(&row.values) {
            dict.set_item(&axis.key, value)?;
        }
        dict.set_item("error", row.outcome.as_ref().err())?;
        list.append(dict)?;
    }
    Ok(list)
}
