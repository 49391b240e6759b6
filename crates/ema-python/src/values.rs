//! Values between Python and the parameter files' TOML: a dotted key's value in a table, a
//! TOML value as a Python object, and a Python value as the text of a setting.

use crate::error::EmaError;
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

/// The value of a dotted key in a TOML table.
pub(crate) fn lookup<'t>(table: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    let mut parts = key.split('.');
    let mut value = table.get(parts.next()?)?;
    for part in parts {
        value = value.as_table()?.get(part)?;
    }
    Some(value)
}

/// A TOML value as the Python object it reads as (a table or an array as its text).
pub(crate) fn toml_to_py(py: Python<'_>, value: &toml::Value) -> PyResult<Py<PyAny>> {
    match value {
        toml::Value::Float(v) => v.into_py_any(py),
        toml::Value::Integer(v) => v.into_py_any(py),
        toml::Value::Boolean(v) => v.into_py_any(py),
        toml::Value::String(v) => v.into_py_any(py),
        other => other.to_string().into_py_any(py),
    }
}

/// A Python value as the text of a setting's value (`5e-5`, `true`, `"lvdt"`).
pub(crate) fn setting_literal(key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.is_instance_of::<PyBool>() {
        Ok(value.extract::<bool>()?.to_string())
    } else if value.is_instance_of::<PyString>() {
        Ok(toml::Value::String(value.extract::<String>()?).to_string())
    } else if let Ok(number) = value.extract::<f64>() {
        Ok(format!("{number:e}"))
    } else {
        Err(EmaError::new_err(format!(
            "cannot apply `{key}`: a parameter is a number, a bool or a string, not {}",
            value.get_type().name()?
        )))
    }
}
