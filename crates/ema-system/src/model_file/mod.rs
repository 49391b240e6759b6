//! Models as data: a TOML file that declares any actuator, read by every front end.
//!
//! Contract: [`ModelFile::parse`] (or [`ModelFile::load`]) reads a document of parameter sets
//! (`[parameters]`, `[sets.NAME]`), parts by type under instance names (`[[part]]`:
//! `drive_chain`, `mass`, `spring_damper`, `aerodynamic_load`, and a `chain` declared from its
//! `motor`, `controller` and `screw_drive` blocks) connected at nodes by name, and aliases
//! (`[aliases]`); every name, type, key, value and connection is checked, and the
//! model is built once, so that each error is refused before anything runs, located
//! ([`EmaError::ModelFile`]: the file, line, column and key, with what is allowed and the
//! nearest name). [`ModelFile::design`] is the [`Design`] every analysis takes. The keys are
//! documented in docs/models.md; `models/` holds the reference and the examples.
//!
//! ```
//! use ema_system::model_file::ModelFile;
//! let file = ModelFile::parse(r#"
//! name = "two chains"
//! [[part]]
//! name = "surface"
//! type = "mass"
//! mass = "structure.surface_mass"
//! [[part]]
//! name = "left"
//! type = "drive_chain"
//! surface = "surface"
//! [[part]]
//! name = "right"
//! type = "drive_chain"
//! surface = "surface"
//! [[part]]
//! name = "aero"
//! type = "aerodynamic_load"
//! node = "surface"
//! "#, None)?;
//! let model = file.design().model()?;
//! assert_eq!(model.state_names()[0], "surface_position");
//! assert!(model.quantity("right.transmission_force").is_ok());
//! # Ok::<(), ema_system::EmaError>(())
//! ```

mod blocks;
pub mod builder;
mod document;
mod export;
mod parts;
mod settings;

pub use parts::{Block, ChainBlocks, PART_TYPES, PartKind, PartSpec, SURFACE_MASS_KEY, Value};

use crate::chain::ChainConnections;
use crate::design::{ChainContext, ChainKind, Design, ParameterSets};
use crate::error::{EmaError, SECTIONS};
use crate::parameters::EmaParameters;
use document::{Place, Source, Table, toml_literal};
use ema_solver::model::{Input, Length, ModelBuilder, TranslationalNode, Velocity};
use ema_solver::ports::Force;
use ema_structure::{AerodynamicConnections, AerodynamicLoad, Mass, SpringDamper};
use parts::Setting;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest model file read, bytes.
pub const MAX_MODEL_FILE_BYTES: u64 = 1 << 20;

/// The name of the airframe's node in connections.
pub const GROUND: &str = "ground";

/// The top-level keys of a model file.
const TOP_KEYS: [&str; 5] = ["name", "parameters", "sets", "part", "aliases"];

/// A model file, read and checked.
#[derive(Debug, Clone)]
pub struct ModelFile {
    name: String,
    path: Option<PathBuf>,
    text: Arc<str>,
    parameters: ParameterSets,
    parts: Arc<Vec<PartSpec>>,
    aliases: Arc<Vec<(String, String)>>,
}

impl ModelFile {
    /// Reads the model file at `path` (a regular file of at most [`MAX_MODEL_FILE_BYTES`]);
    /// parameter files it names are relative to its directory.
    ///
    /// # Errors
    /// The file cannot be read; as [`ModelFile::parse`].
    pub fn load(path: &Path) -> Result<Self, EmaError> {
        use crate::input::TextFileError;
        let text = crate::input::read_text_file(
            path,
            "model file",
            MAX_MODEL_FILE_BYTES,
            "the examples' are about 1 kB",
        )
        .map_err(|error| match error {
            TextFileError::Io(error) => error,
            TextFileError::NotUtf8 { line, column } => EmaError::ModelFile {
                path: Some(path.display().to_string()),
                line: Some(line),
                column: Some(column),
                key: String::new(),
                error: Box::new(EmaError::Toml {
                    message: "the file is not UTF-8 text".into(),
                }),
            },
        })?;
        Self::parse(&text, Some(path))
    }

    /// Reads a model file's text; `path` (when it came from a file) names it in messages and
    /// anchors the parameter files it names.
    ///
    /// # Errors
    /// [`EmaError::ModelFile`]: a syntax error; an unknown key or part type (the nearest
    /// offered); a value of the wrong type or out of range; a parameter file that cannot be
    /// read; two parts under one name; a connection to a node that does not exist (or is
    /// declared further down); a set that does not exist; a declaration the modelling layer
    /// refuses (located at the part it names).
    pub fn parse(text: &str, path: Option<&Path>) -> Result<Self, EmaError> {
        let source = Source {
            text,
            path: path.map(|p| p.display().to_string()),
        };
        let document = toml::de::DeTable::parse(text).map_err(|e| source.syntax(&e))?;
        let root = Table {
            table: document.get_ref(),
            place: Place {
                key: String::new(),
                span: 0..0,
            },
        };
        root.only(&source, &TOP_KEYS, "a model file")?;
        let name = root.string(&source, "name")?.unwrap_or("model").to_owned();
        let base = path.and_then(Path::parent).map(Path::to_path_buf);
        let shared = match root.table(&source, "parameters")? {
            Some(table) => read_set(
                &source,
                &table,
                "",
                EmaParameters::default(),
                base.as_deref(),
            )?,
            None => EmaParameters::default(),
        };
        let declared_sets = match root.table(&source, "sets")? {
            Some(sets) => {
                let mut read = Vec::new();
                for (set, _) in sets.entries() {
                    let Some(table) = sets.table(&source, set)? else {
                        continue;
                    };
                    check_set_name(&source, &sets.place_of(set), set)?;
                    read.push((set.to_owned(), table));
                }
                read
            }
            None => Vec::new(),
        };
        let mut parts = root
            .tables(&source, "part")?
            .iter()
            .map(|table| read_part(&source, table))
            .collect::<Result<Vec<_>, _>>()?;
        let aliases = match root.table(&source, "aliases")? {
            Some(table) => table
                .entries()
                .into_iter()
                .map(|(alias, _)| {
                    let target = table.string(&source, alias)?.unwrap_or_default();
                    Ok((alias.to_owned(), target.to_owned()))
                })
                .collect::<Result<Vec<_>, EmaError>>()?,
            None => Vec::new(),
        };

        // The sets: the shared one, then each declared set (from another, by default the
        // shared one), then one per chain that names none, a copy of the shared set.
        let mut sets = ParameterSets::shared(shared);
        let mut derived = Vec::new();
        for (set, table) in &declared_sets {
            let from = table.string(&source, "from")?.unwrap_or("");
            if table.get("from").is_some() {
                derived.push((set.as_str(), from));
            }
            let start = *sets
                .get(from)
                .map_err(|e| source.at(&table.place_of("from"), e))?;
            let parameters = read_set(&source, table, set, start, base.as_deref())?;
            sets = sets.with_set(set, parameters);
        }
        for part in &parts {
            if let PartKind::DriveChain { set, .. } = &part.kind
                && !sets.scopes().any(|s| s == set)
            {
                if set != &part.name {
                    return Err(source.refuse(
                        part.place_of("parameters"),
                        set,
                        format!("a parameter set of the file: {}", listed(sets.scopes())),
                    ));
                }
                sets = sets.with_set(set, shared);
            }
        }
        check_parts(&source, &parts, &sets)?;
        blocks::link(&source, &mut parts)?;
        let sets = blocks::apply_settings(&source, &parts, sets, &derived)?;
        let file = Self {
            name,
            path: path.map(Path::to_path_buf),
            text: Arc::from(text),
            parameters: sets,
            parts: Arc::new(parts),
            aliases: Arc::new(aliases),
        };
        // Built once, so that whatever the modelling layer refuses is refused now, at the part.
        file.design()
            .build(&Default::default())
            .map_err(|error| file.locate(&source, error))?;
        Ok(file)
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file it was read from, if any.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// The text it was read from (what an FMU ships).
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Its parts, in declaration order.
    pub fn parts(&self) -> &[PartSpec] {
        &self.parts
    }

    /// Its parameter sets.
    pub fn parameters(&self) -> &ParameterSets {
        &self.parameters
    }

    /// The design it declares: every analysis takes it.
    pub fn design(&self) -> Design {
        let parts = Arc::clone(&self.parts);
        let aliases = Arc::clone(&self.aliases);
        Design::new(&self.name, self.parameters.clone(), move |m, cx| {
            declare(m, cx, &parts, &aliases)
        })
    }

    /// `error` of building the model, at the part it names (its table), else at the file.
    fn locate(&self, source: &Source<'_>, error: EmaError) -> EmaError {
        let message = error.to_string();
        let part = self
            .parts
            .iter()
            // A block's name names no quantity: the model's messages never mean it.
            .filter(|p| !p.name.is_empty() && !matches!(p.kind, PartKind::Block { .. }))
            .filter(|p| {
                message.contains(&format!("`{}`", p.name))
                    || message.contains(&format!("`{}.", p.name))
                    || message.contains(&format!("`{}_", p.name))
            })
            .max_by_key(|p| p.name.len());
        match part {
            Some(part) => {
                let field = part
                    .keys
                    .iter()
                    .find(|(key, _)| message.contains(&format!("`{}.{key}`", part.name)))
                    .map_or_else(|| part.place_of("name"), |(_, place)| place);
                source.at(field, error)
            }
            None => EmaError::ModelFile {
                path: source.path.clone(),
                line: None,
                column: None,
                key: String::new(),
                error: Box::new(error),
            },
        }
    }
}

/// Refuses a set name that would read as a section of a key (`prsm.clearance`).
fn check_set_name(source: &Source<'_>, place: &Place, name: &str) -> Result<(), EmaError> {
    if SECTIONS.contains(&name) || name.contains('.') || name.is_empty() {
        return Err(source.refuse(
            place,
            name,
            format!(
                "a name without `.` that is not a parameter section ({}): scoped keys \
                 (`NAME.prsm.clearance`) would be ambiguous",
                SECTIONS.join(", ")
            ),
        ));
    }
    Ok(())
}

/// A parameter set: `start`, then the parameter file `file` (relative to `base`), then the
/// sections' keys, with names and types checked key by key and the ranges once at the end.
fn read_set(
    source: &Source<'_>,
    table: &Table<'_, '_>,
    scope: &str,
    start: EmaParameters,
    base: Option<&Path>,
) -> Result<EmaParameters, EmaError> {
    let mut allowed: Vec<&str> = vec!["file", "from"];
    allowed.extend(SECTIONS);
    table.only(source, &allowed, "a parameter set")?;
    let mut parameters = start;
    if let Some(file) = table.string(source, "file")? {
        let path = base.map_or_else(|| PathBuf::from(file), |b| b.join(file));
        parameters
            .merge_toml_file(&path)
            .map_err(|e| source.at(&table.place_of("file"), e.scoped(scope)))?;
    }
    let settings = section_settings(source, table, &SECTIONS)?;
    settings::apply_settings(source, &table.place, &settings, scope, parameters)
}

/// The fields of the sections `sections` of `table` (`[…prsm] clearance = 5e-5`), each as a
/// setting with its place.
fn section_settings(
    source: &Source<'_>,
    table: &Table<'_, '_>,
    sections: &[&str],
) -> Result<Vec<Setting>, EmaError> {
    let mut settings = Vec::new();
    for section in sections {
        let Some(fields) = table.table(source, section)? else {
            continue;
        };
        for (field, item) in fields.entries() {
            settings.push(Setting {
                setting: format!("{section}.{field}={}", toml_literal(item.value, source)?),
                place: fields.place_of(field),
                key: format!("{section}.{field}"),
            });
        }
    }
    Ok(settings)
}

/// One `[[part]]` table.
fn read_part(source: &Source<'_>, table: &Table<'_, '_>) -> Result<PartSpec, EmaError> {
    let types: Vec<&str> = PART_TYPES.iter().map(|(t, _)| *t).collect();
    let Some(kind) = table.string(source, "type")? else {
        return Err(source.refuse(
            &table.place,
            "a part without `type`",
            format!("a part with a `type`: {}", types.join(", ")),
        ));
    };
    let Some((_, keys)) = PART_TYPES.iter().find(|(t, _)| *t == kind) else {
        let suggestion = crate::error::nearest(kind, types.iter().copied())
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        return Err(source.refuse(
            &table.place_of("type"),
            kind,
            format!("a part type: {}{suggestion}", types.join(", ")),
        ));
    };
    table.only(source, keys, &format!("a `{kind}` part"))?;
    let Some(name) = table.string(source, "name")? else {
        return Err(source.refuse(
            &table.place,
            "a part without `name`",
            "a part with a `name`".into(),
        ));
    };
    let text = |key: &str, default: &str| -> Result<String, EmaError> {
        Ok(table.string(source, key)?.unwrap_or(default).to_owned())
    };
    let required = |key: &str, what: &str| -> Result<String, EmaError> {
        match table.string(source, key)? {
            Some(value) => Ok(value.to_owned()),
            None => Err(source.refuse(
                &table.place,
                &format!("a `{kind}` without `{key}`"),
                format!("a `{kind}` with `{key}` ({what})"),
            )),
        }
    };
    let value = |key: &str, default: Option<Value>| -> Result<Value, EmaError> {
        match (parts::read_value(source, table, key)?, default) {
            (Some(value), _) | (None, Some(value)) => Ok(value),
            (None, None) => Err(source.refuse(
                &table.place,
                &format!("a `{kind}` without `{key}`"),
                format!("a `{kind}` with `{key}` (a number or a parameter key)"),
            )),
        }
    };
    let key = |key: &str| Value::Key {
        key: key.to_owned(),
        set: None,
        scale: 1.0,
    };
    let chain_kind = || -> Result<ChainKind, EmaError> {
        match table.string(source, "kind")?.unwrap_or("geared") {
            "geared" => Ok(ChainKind::Geared),
            "direct" => Ok(ChainKind::DirectDrive),
            other => Err(source.refuse(
                &table.place_of("kind"),
                other,
                "`geared` (motor, gear, screw) or `direct` (the motor on the screw)".into(),
            )),
        }
    };
    let chain = |blocks: Option<ChainBlocks>| -> Result<PartKind, EmaError> {
        Ok(PartKind::DriveChain {
            // A chain of blocks takes its screw drive's kind when its blocks are linked.
            kind: if blocks.is_some() {
                ChainKind::Geared
            } else {
                chain_kind()?
            },
            blocks,
            set: text("parameters", name)?,
            surface: table.string(source, "surface")?.map(str::to_owned),
            command: text("command", "position_command")?,
            command_rate: text("command_rate", "command_rate")?,
        })
    };
    let block = |block: Block| -> Result<PartKind, EmaError> {
        Ok(PartKind::Block {
            block,
            chain: required("chain", "the name of the chain it is a block of")?,
            motor: match block.motor_key() {
                Some(key) => table.string(source, key)?.map(str::to_owned),
                None => None,
            },
        })
    };
    let mut settings = Vec::new();
    let kind = match kind {
        "drive_chain" => chain(None)?,
        "chain" => chain(Some(ChainBlocks::default()))?,
        "motor" | "controller" | "screw_drive" => {
            let read = match kind {
                "motor" => Block::Motor,
                "controller" => Block::Controller,
                _ => Block::ScrewDrive {
                    kind: chain_kind()?,
                },
            };
            if read
                == (Block::ScrewDrive {
                    kind: ChainKind::DirectDrive,
                })
                && table.get("gear").is_some()
            {
                return Err(source.refuse(
                    &table.place_of("gear"),
                    "a `gear` section",
                    "none for a direct drive (`kind = \"direct\"`): it has no gear, and \
                     reads no `gear` parameter"
                        .into(),
                ));
            }
            settings = section_settings(source, table, read.sections())?;
            block(read)?
        }
        "mass" => PartKind::Mass {
            mass: value("mass", None)?,
        },
        "spring_damper" => PartKind::SpringDamper {
            from: required("from", "the upstream node")?,
            to: required("to", "the downstream node, or `ground`")?,
            stiffness: value("stiffness", None)?,
            damping: value("damping", Some(Value::Number(0.0)))?,
        },
        _ => PartKind::AerodynamicLoad {
            node: required("node", "the node it loads")?,
            stiffness: value("stiffness", Some(key("structure.aero_stiffness")))?,
            constant_force: value("constant_force", Some(key("load.external_force")))?,
            input: text("input", "external_force")?,
        },
    };
    let keys = table
        .entries()
        .into_iter()
        .map(|(k, _)| (k.to_owned(), table.place_of(k)))
        .collect();
    Ok(PartSpec {
        name: name.to_owned(),
        kind,
        place: table.place.clone(),
        keys,
        settings,
    })
}

/// Names, nodes and sets, checked in declaration order: a node is used after the part that
/// declares it.
fn check_parts(
    source: &Source<'_>,
    parts: &[PartSpec],
    sets: &ParameterSets,
) -> Result<(), EmaError> {
    let mut names: HashMap<&str, &PartSpec> = HashMap::new();
    let mut nodes: Vec<String> = vec![GROUND.to_owned()];
    let declared_later = |node: &str, at: usize| {
        parts[at + 1..]
            .iter()
            .any(|p| node_names(p).iter().any(|n| n == node))
    };
    for (at, part) in parts.iter().enumerate() {
        if let Some(first) = names.insert(part.name.as_str(), part) {
            let (line, _) = crate::input::line_column(source.text, first.place.span.start);
            return Err(source.refuse(
                part.place_of("name"),
                &part.name,
                format!(
                    "a name no other part has: line {line} declares `{}` already",
                    part.name
                ),
            ));
        }
        let is_chain = matches!(part.kind, PartKind::DriveChain { .. });
        let (scope, _) = part.scope_and_instance();
        if !scope.is_empty() {
            let previous = at.checked_sub(1).map(|p| &parts[p]);
            let follows =
                previous.is_some_and(|p| p.name == scope || p.scope_and_instance().0 == scope);
            let chain = parts[..at]
                .iter()
                .any(|p| p.name == scope && matches!(p.kind, PartKind::DriveChain { .. }));
            if is_chain || !chain || !follows {
                return Err(source.refuse(
                    part.place_of("name"),
                    &part.name,
                    format!(
                        "a name in a chain's scope (`CHAIN.NAME`) only for a part that is not a \
                         chain and follows its chain `{scope}` or another part of its scope \
                         directly (they are declared in the chain's scope, with it)"
                    ),
                ));
            }
        }
        if part.name.is_empty() && !is_chain {
            return Err(source.refuse(
                part.place_of("name"),
                "",
                "a non-empty name (only a drive chain may be named `\"\"`: the top level, as the \
                 reference's names are)"
                    .into(),
            ));
        }
        if is_chain && !part.name.is_empty() {
            check_set_name(source, part.place_of("name"), &part.name)?;
        }
        let connect = |key: &str, node: &str| -> Result<(), EmaError> {
            if nodes.iter().any(|n| n == node) {
                return Ok(());
            }
            let allowed = if declared_later(node, at) {
                format!(
                    "a node declared above this part: `{node}` is declared further down; move its part up"
                )
            } else {
                let suggestion = crate::error::nearest(node, nodes.iter().map(String::as_str))
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                format!("a node of the model: {}{suggestion}", nodes.join(", "))
            };
            Err(source.refuse(part.place_of(key), node, allowed))
        };
        match &part.kind {
            PartKind::DriveChain { surface, .. } => {
                if let Some(surface) = surface {
                    connect("surface", surface)?;
                }
            }
            PartKind::SpringDamper { from, to, .. } => {
                connect("from", from)?;
                connect("to", to)?;
                if from == to {
                    return Err(source.refuse(
                        part.place_of("to"),
                        to,
                        "a node other than `from`: a spring between a node and itself does nothing"
                            .into(),
                    ));
                }
            }
            PartKind::AerodynamicLoad { node, .. } => connect("node", node)?,
            PartKind::Mass { .. } | PartKind::Block { .. } => {}
        }
        for (key, value) in values(part) {
            if let Some(set) = value.set()
                && sets.get(set).is_err()
            {
                return Err(source.refuse(
                    part.place_of(key),
                    set,
                    format!("a parameter set of the file: {}", listed(sets.scopes())),
                ));
            }
        }
        nodes.extend(node_names(part));
    }
    Ok(())
}

/// The nodes a part declares.
fn node_names(part: &PartSpec) -> Vec<String> {
    let scoped = |local: &str| {
        if part.name.is_empty() {
            local.to_owned()
        } else {
            format!("{}.{local}", part.name)
        }
    };
    match &part.kind {
        PartKind::Mass { .. } => vec![part.name.clone()],
        PartKind::DriveChain { surface, .. } => {
            let mut nodes = vec![scoped("housing"), scoped("nut"), scoped("rod")];
            if surface.is_none() {
                nodes.push(scoped("surface"));
            }
            nodes
        }
        _ => Vec::new(),
    }
}

/// A part's values, by key.
fn values(part: &PartSpec) -> Vec<(&'static str, &Value)> {
    match &part.kind {
        PartKind::Mass { mass } => vec![("mass", mass)],
        PartKind::SpringDamper {
            stiffness, damping, ..
        } => vec![("stiffness", stiffness), ("damping", damping)],
        PartKind::AerodynamicLoad {
            stiffness,
            constant_force,
            ..
        } => vec![("stiffness", stiffness), ("constant_force", constant_force)],
        PartKind::DriveChain { .. } | PartKind::Block { .. } => Vec::new(),
    }
}

fn listed<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names
        .map(|s| {
            if s.is_empty() {
                "`\"\"` (the shared set)".to_owned()
            } else {
                format!("`{s}`")
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The inputs the parts read, each with its quantity: the command and its slope first, then
/// the external force, then the others in the order they are first read (the reference's
/// order for the reference's inputs).
#[derive(Default)]
struct Inputs {
    lengths: HashMap<String, Input<Length>>,
    velocities: HashMap<String, Input<Velocity>>,
    forces: HashMap<String, Input<Force>>,
}

impl Inputs {
    fn declare(m: &mut ModelBuilder, parts: &[PartSpec]) -> Self {
        let mut read: Vec<(String, &'static str)> = Vec::new();
        for part in parts {
            match &part.kind {
                PartKind::DriveChain {
                    command,
                    command_rate,
                    ..
                } => {
                    read.push((command.clone(), "length"));
                    read.push((command_rate.clone(), "velocity"));
                }
                PartKind::AerodynamicLoad { input, .. } => read.push((input.clone(), "force")),
                _ => {}
            }
        }
        let rank = |name: &str| {
            ["position_command", "command_rate", "external_force"]
                .iter()
                .position(|n| *n == name)
                .unwrap_or(3)
        };
        let mut order: Vec<(String, &'static str)> = Vec::new();
        for (name, quantity) in read {
            if !order.iter().any(|(n, _)| *n == name) {
                order.push((name, quantity));
            }
        }
        order.sort_by_key(|(name, _)| rank(name));
        let mut inputs = Self::default();
        for (name, quantity) in order {
            match quantity {
                "length" => {
                    inputs.lengths.insert(name.clone(), m.input(&name));
                }
                "velocity" => {
                    inputs.velocities.insert(name.clone(), m.input(&name));
                }
                _ => {
                    inputs.forces.insert(name.clone(), m.input(&name));
                }
            }
        }
        inputs
    }
}

/// Looks up a typed input; an input read as two quantities is refused.
fn typed<Q>(
    map: &HashMap<String, Input<Q>>,
    name: &str,
    quantity: &str,
) -> Result<Input<Q>, EmaError> {
    map.get(name)
        .copied()
        .ok_or_else(|| EmaError::InvalidOption {
            name: "input".into(),
            value: name.to_owned(),
            allowed: format!(
                "an input read as one quantity: `{name}` is read as {quantity} and as another"
            ),
        })
}

/// The declaration of the file's parts, in order; a chain with the parts of its scope that
/// follow it, in its scope.
fn declare(
    m: &mut ModelBuilder,
    cx: &mut ChainContext<'_>,
    parts: &[PartSpec],
    aliases: &[(String, String)],
) -> Result<(), EmaError> {
    let inputs = Inputs::declare(m, parts);
    let mut nodes: HashMap<String, TranslationalNode> = HashMap::new();
    nodes.insert(GROUND.to_owned(), TranslationalNode::GROUND);
    let mut at = 0;
    while at < parts.len() {
        let part = &parts[at];
        let group = parts[at + 1..]
            .iter()
            .take_while(|p| !part.name.is_empty() && p.scope_and_instance().0 == part.name)
            .count();
        let members = &parts[at + 1..at + 1 + group];
        at += 1 + group;
        let PartKind::DriveChain {
            kind,
            set,
            surface,
            command,
            command_rate,
            ..
        } = &part.kind
        else {
            declare_part(m, cx, part, &mut nodes, &inputs)?;
            continue;
        };
        let connections = ChainConnections {
            position_command: typed(&inputs.lengths, command, "a length")?,
            command_rate: typed(&inputs.velocities, command_rate, "a velocity")?,
            surface: surface.as_deref().map(|s| node(&nodes, s)).transpose()?,
        };
        let mut chain = |m: &mut ModelBuilder| -> Result<(), EmaError> {
            let handle = cx.drive_chain(m, set, *kind, connections)?;
            let mut handles = vec![handle.housing, handle.nut, handle.rod];
            if surface.is_none() {
                handles.push(handle.surface);
            }
            nodes.extend(node_names(part).into_iter().zip(handles));
            for member in members {
                declare_part(m, cx, member, &mut nodes, &inputs)?;
            }
            Ok(())
        };
        if part.name.is_empty() {
            chain(m)?;
        } else {
            // The scope's closure speaks the modelling layer's error; the file's is kept.
            let mut failure = None;
            let scoped = m.scoped(&part.name, |m| {
                chain(m).map_err(|error| {
                    let refusal = ema_solver::model::ModelError::InvalidName {
                        name: part.name.clone(),
                        reason: error.to_string(),
                    };
                    failure = Some(error);
                    refusal
                })
            });
            if let Some(error) = failure {
                return Err(error);
            }
            scoped?;
        }
    }
    for (alias, target) in aliases {
        m.alias(alias, target);
    }
    Ok(())
}

/// The node `name`, declared above.
fn node(
    nodes: &HashMap<String, TranslationalNode>,
    name: &str,
) -> Result<TranslationalNode, EmaError> {
    nodes
        .get(name)
        .copied()
        .ok_or_else(|| EmaError::InvalidOption {
            name: "node".into(),
            value: name.to_owned(),
            allowed: "a node declared above".into(),
        })
}

/// Declares `part` (not a chain) in the current scope under its instance name.
fn declare_part(
    m: &mut ModelBuilder,
    cx: &ChainContext<'_>,
    part: &PartSpec,
    nodes: &mut HashMap<String, TranslationalNode>,
    inputs: &Inputs,
) -> Result<(), EmaError> {
    let (_, instance) = part.scope_and_instance();
    let resolve = |value: &Value, key: &str| -> Result<f64, EmaError> {
        let resolved = value.resolve("", |set| cx.parameters(set).map_err(EmaError::from))?;
        if resolved.is_finite() {
            Ok(resolved)
        } else {
            Err(EmaError::NonFiniteResult {
                quantity: format!("{} {key}", part.name),
                value: resolved,
            })
        }
    };
    match &part.kind {
        PartKind::Mass { mass } => {
            let kg = resolve(mass, "mass")?;
            let block = Mass::new(kg, &mass.error_key(&part.name, "mass"))?;
            let handle = m.add(instance, block, ())?;
            nodes.insert(part.name.clone(), handle);
        }
        PartKind::SpringDamper {
            from,
            to,
            stiffness,
            damping,
        } => {
            let block = SpringDamper::new(
                resolve(stiffness, "stiffness")?,
                resolve(damping, "damping")?,
                &stiffness.error_key(&part.name, "stiffness"),
            )?;
            m.add(instance, block, (node(nodes, from)?, node(nodes, to)?))?;
        }
        PartKind::AerodynamicLoad {
            node: loaded,
            stiffness,
            constant_force,
            input,
        } => {
            let value = resolve(stiffness, "stiffness")?;
            let block = if stiffness.is_own_parameter("structure.aero_stiffness") {
                AerodynamicLoad::of_parameter(value)?
            } else {
                AerodynamicLoad::new(value)?
            };
            let connections = AerodynamicConnections {
                surface: node(nodes, loaded)?,
                external_force: typed(&inputs.forces, input, "a force")?,
                constant_external_force: resolve(constant_force, "constant_force")?,
            };
            m.add(instance, block, connections)?;
        }
        // Declared by its chain.
        PartKind::Block { .. } => {}
        PartKind::DriveChain { .. } => {
            return Err(EmaError::InvalidOption {
                name: "part".into(),
                value: part.name.clone(),
                allowed: "a drive chain at the top level or in a scope of its own".into(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
