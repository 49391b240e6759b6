//! `ema.Model`: a model file read, or built by `ema.ModelBuilder`, as every analysis takes
//! it. `ema.Parameters` stand for the reference on them (`Model.reference(parameters)`), so
//! that every analysis runs one path for every model.

use crate::error::{EmaError, invalid, to_py};
use crate::parameters::Parameters;
use crate::values::{lookup, setting_literal, toml_to_py};
use ema_system::EmaError as RustError;
use ema_system::design::{DeclaredModel, Design};
use ema_system::model_file::ModelFile;
use ema_system::model_file::builder::ModelDocument;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

/// What a pickled model is: its text, its path and its settings.
type ModelState = (String, Option<PathBuf>, Vec<String>);

/// A model: its parts connected at nodes by name, with a parameter set per chain.
#[pyclass(name = "Model", module = "ema", frozen)]
#[derive(Clone)]
pub(crate) struct Model {
    file: ModelFile,
    design: Design,
    path: Option<PathBuf>,
    settings: Vec<String>,
    /// The keys a part reads, found once (each is a build with the key nudged).
    keys: Arc<OnceLock<Result<Vec<String>, String>>>,
}

impl Model {
    pub(crate) fn new(file: ModelFile, path: Option<PathBuf>) -> Self {
        Self {
            design: file.design(),
            file,
            path,
            settings: Vec::new(),
            keys: Arc::new(OnceLock::new()),
        }
    }

    /// The reference on `parameters`: the document of `models/reference.toml` on them.
    pub(crate) fn reference_of(parameters: &ema_system::EmaParameters) -> PyResult<Self> {
        let file = ModelDocument::reference(parameters)
            .model_file()
            .map_err(to_py)?;
        Ok(Self::new(file, None))
    }

    fn declared(&self) -> PyResult<DeclaredModel> {
        self.design.build(&Default::default()).map_err(to_py)
    }

    fn built(&self) -> PyResult<ema_solver::model::Model> {
        self.design.model().map_err(to_py)
    }

    /// The chains' parameter sets: the sets a non-numeric key can act through.
    fn chain_sets(&self) -> Result<Vec<String>, RustError> {
        Ok(self
            .design
            .build(&Default::default())?
            .chains
            .into_iter()
            .map(|c| c.set)
            .collect())
    }

    /// Refuses a key no part of the model reads (`prsm.clearance` on a pair, whose chains
    /// read `left.prsm.clearance` and `right.prsm.clearance`).
    fn check_key_acts(&self, design: &Design, key: &str) -> PyResult<()> {
        if design.parameters().number(key).is_ok() {
            return design.check_key_acts(key).map_err(to_py);
        }
        let (scope, _) = design.parameters().split_key(key).map_err(to_py)?;
        let chain_sets = self.chain_sets().map_err(to_py)?;
        if chain_sets.contains(&scope) {
            return Ok(());
        }
        Err(invalid(
            "parameter",
            key.to_owned(),
            &format!(
                "a key that a part of the model `{}` reads: no drive chain reads the set of \
                 `{key}`; the chains' sets are {}",
                self.file.name(),
                chain_sets
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ))
    }
}

/// The design a Python value stands for: a `Model`'s, or the reference on `Parameters`.
pub(crate) fn design_of(subject: &Bound<'_, PyAny>) -> PyResult<Design> {
    if let Ok(model) = subject.cast::<Model>() {
        return Ok(model.get().design.clone());
    }
    if let Ok(parameters) = subject.cast::<Parameters>() {
        return Ok(Model::reference_of(&parameters.borrow().inner)?.design);
    }
    Err(EmaError::new_err(format!(
        "a model or a parameter set: ema.Model or ema.Parameters, not {}",
        subject.get_type().name()?
    )))
}

#[pymethods]
impl Model {
    /// The model file at `path` (parameter files it names are relative to its directory).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let file = ModelFile::load(&path).map_err(to_py)?;
        Ok(Self::new(file, Some(path)))
    }

    /// The model file `text`; `path`, when given, names it in messages and anchors the
    /// parameter files it names.
    #[staticmethod]
    #[pyo3(signature = (text, path=None))]
    fn from_toml(text: &str, path: Option<PathBuf>) -> PyResult<Self> {
        let file = ModelFile::parse(text, path.as_deref()).map_err(to_py)?;
        Ok(Self::new(file, path))
    }

    /// The reference EMA on `parameters` (default: the spec's), as `models/reference.toml`
    /// declares it.
    #[staticmethod]
    #[pyo3(signature = (parameters=None))]
    fn reference(parameters: Option<&Parameters>) -> PyResult<Self> {
        Self::reference_of(&parameters.map(|p| p.inner).unwrap_or_default())
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.file.name().to_owned()
    }

    /// The file it was read from, if any.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// The model file's text (the settings of `with_settings` are in `settings`, not in it).
    #[getter]
    fn text(&self) -> String {
        self.file.text().to_owned()
    }

    /// The settings applied by `with_settings`, in order (`right.prsm.clearance=5e-5`).
    #[getter]
    fn settings(&self) -> Vec<String> {
        self.settings.clone()
    }

    /// The state names, in the order of the state vector.
    #[getter]
    fn states(&self) -> PyResult<Vec<String>> {
        Ok(self.built()?.state_names().to_vec())
    }

    /// The input names.
    #[getter]
    fn inputs(&self) -> PyResult<Vec<String>> {
        Ok(self.built()?.input_names().to_vec())
    }

    /// The signal names.
    #[getter]
    fn signals(&self) -> PyResult<Vec<String>> {
        Ok(self.built()?.signal_names().to_vec())
    }

    /// The drive chains' scopes, in declaration order (`""` for a chain at the top level).
    #[getter]
    fn chains(&self) -> PyResult<Vec<String>> {
        Ok(self
            .declared()?
            .chains
            .into_iter()
            .map(|c| c.scope)
            .collect())
    }

    /// Every parameter key a part of the model reads, scoped by its set
    /// (`right.prsm.clearance`; the shared set's unscoped): what `with_settings`, `sweep` and
    /// `monte_carlo` take.
    #[getter]
    fn parameters(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        let keys = Arc::clone(&self.keys);
        let model = self.clone();
        let found = py.detach(move || {
            keys.get_or_init(|| {
                let chain_sets = model.chain_sets().map_err(|e| e.to_string())?;
                let sets = model.design.parameters();
                Ok(sets
                    .keys()
                    .into_iter()
                    .filter(|key| match sets.number(key) {
                        Ok(_) => model.design.check_key_acts(key).is_ok(),
                        Err(_) => sets
                            .split_key(key)
                            .is_ok_and(|(scope, _)| chain_sets.contains(&scope)),
                    })
                    .collect())
            })
            .clone()
        });
        found.map_err(EmaError::new_err)
    }

    /// The same model with `settings` applied: a mapping `{scoped key: value}`
    /// (`{"right.prsm.clearance": 5e-5}`) or a sequence of `KEY=VALUE` texts. A key that no
    /// part reads is refused, naming the keys of that name that do.
    fn with_settings(&self, settings: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut texts = Vec::new();
        if let Ok(mapping) = settings.cast::<PyDict>() {
            for (key, value) in mapping.iter() {
                let key: String = key.extract()?;
                texts.push((
                    key.clone(),
                    format!("{key}={}", setting_literal(&key, &value)?),
                ));
            }
        } else if let Ok(list) = settings.extract::<Vec<String>>() {
            for setting in list {
                let key = setting.split_once('=').map_or(setting.as_str(), |(k, _)| k);
                texts.push((key.trim().to_owned(), setting.clone()));
            }
        } else {
            return Err(EmaError::new_err(
                "settings: a dict {scoped key: value} or a list of \"KEY=VALUE\" texts",
            ));
        }
        let mut design = self.design.clone();
        let mut applied = self.settings.clone();
        for (key, setting) in texts {
            design.apply_setting(&setting).map_err(to_py)?;
            self.check_key_acts(&design, &key)?;
            applied.push(setting);
        }
        Ok(Self {
            file: self.file.clone(),
            design,
            path: self.path.clone(),
            settings: applied,
            keys: Arc::new(OnceLock::new()),
        })
    }

    /// The value of a scoped key (`model["right.prsm.clearance"]`).
    fn __getitem__(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        let sets = self.design.parameters();
        let (scope, local) = sets.split_key(key).map_err(to_py)?;
        let set = sets.get(&scope).map_err(to_py)?;
        let table = toml::Table::try_from(*set).map_err(|e| {
            to_py(RustError::Toml {
                message: e.to_string(),
            })
        })?;
        match lookup(&table, local) {
            Some(value) if !value.is_table() => toml_to_py(py, value),
            // The library's message: the nearest key, or what the key is.
            _ => Err(sets
                .number(key)
                .err()
                .map_or_else(|| EmaError::new_err(format!("no value at `{key}`")), to_py)),
        }
    }

    /// The same model: the same parts with the same parameters, states, signals, inputs and
    /// evaluation order, and the same parameter sets.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(other) = other.cast::<Model>() else {
            return Ok(false);
        };
        let other = other.get();
        if self.design.parameters() != other.design.parameters() {
            return Ok(false);
        }
        Ok(format!("{:?}", self.built()?) == format!("{:?}", other.built()?))
    }

    fn __repr__(&self) -> String {
        let chains = self
            .declared()
            .map(|d| {
                d.chains
                    .iter()
                    .map(|c| format!("{:?}", c.scope))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default();
        format!("ema.Model({:?}, chains=[{chains}])", self.file.name())
    }

    /// Pickling (for Dask and multiprocessing): the text, the path and the settings.
    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, ModelState)> {
        let constructor = py.import("ema")?.getattr("_model_from_state")?.unbind();
        Ok((
            constructor,
            (self.text(), self.path.clone(), self.settings.clone()),
        ))
    }
}
