//! `ema.Parameters`: the reference's parameter set, read and written by dotted key; its
//! docstring and `Parameters.describe` state each key's unit, range and meaning from the
//! parameter's declaration.

use crate::error::{EmaError, to_py};
use crate::values::{lookup, setting_literal, toml_to_py};
use ema_solver::params::{Declaration, Kind, exact};
use ema_system::{EmaError as RustError, EmaParameters};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The parameter set of the reference actuator, read and written by dotted key.
#[pyclass(name = "Parameters", module = "ema")]
#[derive(Clone)]
pub(crate) struct Parameters {
    /// The set itself, which the bindings run.
    pub(crate) inner: EmaParameters,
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

    /// `key`'s unit, allowed range and meaning, from its declaration:
    /// `{"key", "unit", "min", "max", "range", "meaning", "note", "kind", "choices"}`
    /// (`unit` is `""` for a dimensionless number and `None` for a switch or a choice; `min`
    /// and `max` are the inclusive bounds, `None` where the range has none).
    #[staticmethod]
    fn describe<'py>(py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyDict>> {
        let declaration = EmaParameters::declaration(key).ok_or_else(|| {
            EmaParameters::default()
                .number(key)
                .err()
                .map_or_else(|| EmaError::new_err(format!("no parameter `{key}`")), to_py)
        })?;
        let dict = PyDict::new(py);
        dict.set_item("key", key)?;
        dict.set_item("meaning", declaration.meaning)?;
        dict.set_item("note", declaration.note)?;
        dict.set_item("description", declaration.comment())?;
        let (kind, unit, range, choices) = match declaration.kind {
            Kind::Number { unit, range } => ("number", Some(unit.name), Some(range), None),
            Kind::Switch => ("switch", None, None, None),
            Kind::Choice { choices } => (
                "choice",
                None,
                None,
                Some(choices.iter().map(|(value, _)| *value).collect::<Vec<_>>()),
            ),
        };
        dict.set_item("kind", kind)?;
        dict.set_item("unit", unit)?;
        dict.set_item("min", range.and_then(|r| r.min()))?;
        dict.set_item("max", range.and_then(|r| r.max()))?;
        dict.set_item("range", range.map(|r| r.text()))?;
        dict.set_item("choices", choices)?;
        Ok(dict)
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
        let text = setting_literal(key, value)?;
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

/// The class's docstring: what it is, then every key with its unit, meaning and range from
/// its declaration, as `ema params` comments them.
pub(crate) fn docstring() -> String {
    let mut text = String::from(
        "The parameter set of the reference actuator, read and written by dotted key.\n\n\
         Keys (unit; meaning; allowed values), from each parameter's declaration:\n\n",
    );
    for key in EmaParameters::keys() {
        if let Some(declaration) = EmaParameters::declaration(&key) {
            text.push_str(&format!("{key}\n    {}\n", line(declaration)));
        }
    }
    text
}

fn line(declaration: &Declaration) -> String {
    let bound = |b: Option<f64>| b.map_or_else(|| "-".to_owned(), exact);
    match declaration.kind {
        // The inclusive bounds, where the range has one (a strict `> 0` has none).
        Kind::Number { range, .. } if range.min().is_some() || range.max().is_some() => format!(
            "{} [min {}, max {}]",
            declaration.comment(),
            bound(range.min()),
            bound(range.max())
        ),
        _ => declaration.comment(),
    }
}
