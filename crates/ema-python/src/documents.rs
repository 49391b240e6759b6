//! The library's documents (`ema_system::documents`, the results that derive `Serialize`) as
//! Python dicts: one conversion from their serde form, so that a dict has the names, units and
//! values of the CLI's `--json` (a number that is not finite is None, as it is `null` there).

use crate::error::EmaError;
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// `document` (a struct or a map) as a dict.
pub(crate) fn document_dict<'py, T: serde::Serialize + ?Sized>(
    py: Python<'py>,
    document: &T,
) -> PyResult<Bound<'py, PyDict>> {
    let value = serde_json::to_value(document)
        .map_err(|error| EmaError::new_err(format!("a result did not serialise: {error}")))?;
    match &value {
        Value::Object(map) => object_dict(py, map),
        other => Err(EmaError::new_err(format!(
            "a result serialised as {other}, not as an object"
        ))),
    }
}

fn object_dict<'py>(
    py: Python<'py>,
    map: &serde_json::Map<String, Value>,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (key, value) in map {
        dict.set_item(key, python_value(py, value)?)?;
    }
    Ok(dict)
}

/// A JSON value as the Python object it reads as: an integer as an int, any other number as
/// a float.
fn python_value<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    match value {
        Value::Null => Ok(py.None().into_bound(py)),
        Value::Bool(b) => b.into_bound_py_any(py),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_bound_py_any(py),
            (None, Some(i)) => i.into_bound_py_any(py),
            (None, None) => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py),
        },
        Value::String(s) => s.into_bound_py_any(py),
        Value::Array(items) => {
            let items = items
                .iter()
                .map(|item| python_value(py, item))
                .collect::<PyResult<Vec<_>>>()?;
            Ok(PyList::new(py, items)?.into_any())
        }
        Value::Object(map) => Ok(object_dict(py, map)?.into_any()),
    }
}
