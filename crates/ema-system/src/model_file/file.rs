//! A model file, read and checked: its parameter sets, its parts and its aliases, and the
//! design it declares.

use super::blocks;
use super::check::{check_parts, listed};
use super::declare::declare;
use super::document::{Place, Source, Table};
use super::parts::{PartKind, PartSpec};
use super::reading::{check_set_name, read_part, read_set};
use crate::design::{Design, ParameterSets};
use crate::error::EmaError;
use crate::parameters::EmaParameters;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest model file read, bytes.
pub const MAX_MODEL_FILE_BYTES: u64 = 1 << 20;

/// The top-level keys of a model file.
const TOP_KEYS: [&str; 5] = ["name", "parameters", "sets", "part", "aliases"];

/// A model file, read and checked.
#[derive(Debug, Clone)]
pub struct ModelFile {
    pub(super) name: String,
    pub(super) path: Option<PathBuf>,
    pub(super) text: Arc<str>,
    pub(super) parameters: ParameterSets,
    pub(super) parts: Arc<Vec<PartSpec>>,
    pub(super) aliases: Arc<Vec<(String, String)>>,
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
