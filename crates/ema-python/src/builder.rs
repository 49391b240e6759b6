//! `ema.ModelBuilder`: a model put together in code, part by part, as the model file declares
//! it. Each call adds one `[[part]]` (or a set, or an alias) to the same document a model
//! file is, and is checked at once by reading that document as a model file, so a refusal
//! arrives at the call that caused it with the file's message, and `build()` is the model the
//! equivalent file declares.

use crate::error::{EmaError, to_py};
use crate::model::Model;
use crate::parameters::Parameters;
use ema_system::EmaParameters;
use ema_system::model_file::builder::ModelDocument;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

/// A node of a model under construction, by name (`surface`, `left.rod`, `ground`).
#[pyclass(name = "Node", module = "ema", frozen, eq, hash)]
#[derive(Clone, PartialEq, Eq, Hash)]
pub(crate) struct Node {
    /// Its name, as connections name it.
    #[pyo3(get)]
    name: String,
}

#[pymethods]
impl Node {
    #[new]
    fn new(name: String) -> Self {
        Self { name }
    }

    fn __repr__(&self) -> String {
        format!("ema.Node({:?})", self.name)
    }

    fn __str__(&self) -> String {
        self.name.clone()
    }
}

fn node(name: String) -> Node {
    Node { name }
}

/// A drive chain to add (`ModelBuilder.add`): geared (motor, gear, screw) or direct (the
/// motor on the screw), on a parameter set of its own, or a copy of the shared set.
#[pyclass(name = "DriveChain", module = "ema", frozen)]
#[derive(Clone)]
pub(crate) struct DriveChain {
    parameters: Option<EmaParameters>,
    kind: String,
    set: Option<String>,
}

#[pymethods]
impl DriveChain {
    /// `parameters`: the chain's own set (its keys become `NAME.prsm.clearance`); default, a
    /// copy of the builder's shared set. `kind`: `"geared"` or `"direct"`. `set`: instead of
    /// `parameters`, the name of a set declared with `ModelBuilder.parameter_set`.
    #[new]
    #[pyo3(signature = (parameters=None, kind="geared", set=None))]
    fn new(parameters: Option<&Parameters>, kind: &str, set: Option<String>) -> PyResult<Self> {
        if parameters.is_some() && set.is_some() {
            return Err(crate::error::invalid(
                "DriveChain",
                "parameters and set".into(),
                "one of them: its own parameters, or the name of a set of the builder",
            ));
        }
        Ok(Self {
            parameters: parameters.map(|p| p.inner),
            kind: kind.to_owned(),
            set,
        })
    }

    /// `"geared"` or `"direct"`.
    #[getter]
    fn kind(&self) -> String {
        self.kind.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "ema.DriveChain(kind={:?}{}{})",
            self.kind,
            if self.parameters.is_some() {
                ", parameters=..."
            } else {
                ""
            },
            self.set
                .as_ref()
                .map(|s| format!(", set={s:?}"))
                .unwrap_or_default()
        )
    }
}

/// A drive chain added to a builder: its nodes.
#[pyclass(name = "Chain", module = "ema", frozen)]
#[derive(Clone)]
pub(crate) struct Chain {
    /// Its name (its scope: `left`; `""` at the top level).
    #[pyo3(get)]
    name: String,
    /// The housing's node (`left.housing`).
    #[pyo3(get)]
    housing: Node,
    /// The nut's node.
    #[pyo3(get)]
    nut: Node,
    /// The rod's node.
    #[pyo3(get)]
    rod: Node,
    /// The node it drives: the one it was given, or its own (`left.surface`).
    #[pyo3(get)]
    surface: Node,
}

#[pymethods]
impl Chain {
    fn __repr__(&self) -> String {
        format!(
            "ema.Chain({:?}, surface={:?})",
            self.name, self.surface.name
        )
    }
}

/// A node argument: a `Node` (or a `Chain`'s node) or its name.
fn node_name(what: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(node) = value.cast::<Node>() {
        return Ok(node.get().name.clone());
    }
    value.extract::<String>().map_err(|_| {
        EmaError::new_err(format!(
            "{what}: a node (ema.Node, as ModelBuilder.mass returns, or its name), not {}",
            value
                .get_type()
                .name()
                .map_or_else(|_| "this".to_owned(), |n| n.to_string())
        ))
    })
}

/// A part's value as the file writes it: a number, a parameter key, or a dict
/// `{"key": …, "scale": …, "set": …}`; the file checks it.
fn value(what: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if let Ok(number) = value.extract::<f64>() {
        return Ok(toml::Value::Float(number));
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (key, item) in dict.iter() {
            let key: String = key
                .extract()
                .map_err(|_| EmaError::new_err(format!("{what}: the dict's keys are strings")))?;
            table.insert(key.clone(), self::value(&format!("{what}.{key}"), &item)?);
        }
        return Ok(toml::Value::Table(table));
    }
    Err(EmaError::new_err(format!(
        "{what}: a number, a parameter key (\"structure.aero_stiffness\") or \
         ema.key(\"…\", scale=…, set=…), not {}",
        value.get_type().name()?
    )))
}

/// Builds a model part by part, as the model file declares it (see the module documentation).
#[pyclass(name = "ModelBuilder", module = "ema")]
pub(crate) struct ModelBuilder {
    document: ModelDocument,
}

impl ModelBuilder {
    fn scoped(&self, name: &str, local: &str) -> String {
        if name.is_empty() {
            local.to_owned()
        } else {
            format!("{name}.{local}")
        }
    }
}

#[pymethods]
impl ModelBuilder {
    /// A builder whose shared set (`[parameters]`: the one the parts outside the chains
    /// read, and the default of every chain) is `parameters` (default: the spec's).
    #[new]
    #[pyo3(signature = (parameters=None, name="model"))]
    fn new(parameters: Option<&Parameters>, name: &str) -> Self {
        Self {
            document: ModelDocument::new(name, &parameters.map(|p| p.inner).unwrap_or_default()),
        }
    }

    /// The airframe's node.
    #[getter]
    fn ground(&self) -> Node {
        node(ema_system::model_file::GROUND.to_owned())
    }

    /// Declares the parameter set `name` (`[sets.NAME]`), which `DriveChain(set=name)`
    /// reads.
    fn parameter_set(&mut self, name: &str, parameters: &Parameters) -> PyResult<()> {
        self.document
            .set(name, &parameters.inner)
            .map(|_| ())
            .map_err(to_py)
    }

    /// A mass (`type = "mass"`), whose node has its name; `mass` in kg, or a parameter key.
    fn mass(&mut self, name: &str, mass: &Bound<'_, PyAny>) -> PyResult<Node> {
        let mass = value("mass", mass)?;
        self.document
            .part("mass", name, &[("mass", mass)])
            .map_err(to_py)?;
        Ok(node(name.to_owned()))
    }

    /// A drive chain (`type = "drive_chain"`) in the scope `name`, driving `surface` (a
    /// node; default: a surface of its own, `NAME.surface`), commanded by the inputs
    /// `command` (m) and `command_rate` (m/s).
    #[pyo3(signature = (name, chain, surface=None, command=None, command_rate=None))]
    fn add(
        &mut self,
        name: &str,
        chain: &DriveChain,
        surface: Option<&Bound<'_, PyAny>>,
        command: Option<String>,
        command_rate: Option<String>,
    ) -> PyResult<Chain> {
        let surface = surface.map(|s| node_name("surface", s)).transpose()?;
        let mut fields: Vec<(&str, toml::Value)> = Vec::new();
        if chain.kind != "geared" {
            fields.push(("kind", toml::Value::String(chain.kind.clone())));
        }
        if let Some(set) = &chain.set {
            fields.push(("parameters", toml::Value::String(set.clone())));
        }
        if let Some(surface) = &surface {
            fields.push(("surface", toml::Value::String(surface.clone())));
        }
        if let Some(command) = command {
            fields.push(("command", toml::Value::String(command)));
        }
        if let Some(rate) = command_rate {
            fields.push(("command_rate", toml::Value::String(rate)));
        }
        self.document
            .drive_chain(name, chain.parameters.as_ref(), &fields)
            .map_err(to_py)?;
        Ok(Chain {
            name: name.to_owned(),
            housing: node(self.scoped(name, "housing")),
            nut: node(self.scoped(name, "nut")),
            rod: node(self.scoped(name, "rod")),
            surface: node(surface.unwrap_or_else(|| self.scoped(name, "surface"))),
        })
    }

    /// A spring–damper (`type = "spring_damper"`) from the node `from_` to the node `to`
    /// (`ground` for the airframe): `stiffness` N/m, `damping` N·s/m (default 0), each a
    /// number or a parameter key.
    #[pyo3(signature = (name, from_, to, stiffness, damping=None))]
    fn spring_damper(
        &mut self,
        name: &str,
        from_: &Bound<'_, PyAny>,
        to: &Bound<'_, PyAny>,
        stiffness: &Bound<'_, PyAny>,
        damping: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut fields = vec![
            ("from", toml::Value::String(node_name("from_", from_)?)),
            ("to", toml::Value::String(node_name("to", to)?)),
            ("stiffness", value("stiffness", stiffness)?),
        ];
        if let Some(damping) = damping {
            fields.push(("damping", value("damping", damping)?));
        }
        self.document
            .part("spring_damper", name, &fields)
            .map(|_| ())
            .map_err(to_py)
    }

    /// An aerodynamic load (`type = "aerodynamic_load"`) on `node`: `stiffness` N/m (default
    /// `structure.aero_stiffness`), `constant_force` N (default `load.external_force`), and
    /// the external force read from the input `input` (default `external_force`).
    #[pyo3(signature = (name, node, stiffness=None, constant_force=None, input=None))]
    fn aerodynamic_load(
        &mut self,
        name: &str,
        node: &Bound<'_, PyAny>,
        stiffness: Option<&Bound<'_, PyAny>>,
        constant_force: Option<&Bound<'_, PyAny>>,
        input: Option<String>,
    ) -> PyResult<()> {
        let mut fields = vec![("node", toml::Value::String(node_name("node", node)?))];
        if let Some(stiffness) = stiffness {
            fields.push(("stiffness", value("stiffness", stiffness)?));
        }
        if let Some(force) = constant_force {
            fields.push(("constant_force", value("constant_force", force)?));
        }
        if let Some(input) = input {
            fields.push(("input", toml::Value::String(input)));
        }
        self.document
            .part("aerodynamic_load", name, &fields)
            .map(|_| ())
            .map_err(to_py)
    }

    /// The alias `alias` of the quantity `target` (`[aliases]`: `current = "motor_current"`).
    fn alias(&mut self, alias: &str, target: &str) -> PyResult<()> {
        self.document
            .alias(alias, target)
            .map(|_| ())
            .map_err(to_py)
    }

    /// The model file it has written so far: `Model.from_toml(b.to_toml())` is `b.build()`,
    /// and the lines and columns of its messages are this text's.
    fn to_toml(&self) -> String {
        self.document.to_toml()
    }

    /// The model.
    fn build(&self) -> PyResult<Model> {
        let file = self.document.model_file().map_err(to_py)?;
        Ok(Model::new(file, None))
    }

    fn __repr__(&self) -> String {
        format!(
            "ema.ModelBuilder({:?}, {} parts)",
            self.document.name(),
            self.document.part_count()
        )
    }
}

/// Registers the model classes.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<ModelBuilder>()?;
    m.add_class::<DriveChain>()?;
    m.add_class::<Chain>()?;
    m.add_class::<Node>()?;
    Ok(())
}
