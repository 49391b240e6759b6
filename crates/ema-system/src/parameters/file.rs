//! A parameter file or document read over a parameter set: its keys applied in the order they
//! appear, the result validated, and every error located at its line and column.

use super::set::EmaParameters;
use super::settings::{describe_given, set_in_table, unknown_key};
use crate::error::EmaError;
use crate::input::line_column;
use crate::parameter_layout::{FAULT_TABLE, SECTIONS};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;

/// Largest parameter file read, bytes: a complete commented file is about 4 kB, so anything
/// beyond 1 MiB is not a parameter file (and `/dev/zero` cannot exhaust memory).
pub const MAX_PARAMETER_FILE_BYTES: u64 = 1 << 20;

impl EmaParameters {
    /// Parses a (partial) TOML document over the defaults and validates the result.
    ///
    /// Unknown keys are refused with the nearest valid key suggested; malformed TOML is
    /// reported with its line and column, and so is every key-level error (unknown key, wrong
    /// type, value out of range) of a key that the document holds. Errors are
    /// [`EmaError::ParameterFile`]; [`EmaError::root`] gives the kind.
    pub fn from_toml_str(text: &str) -> Result<Self, EmaError> {
        let mut parameters = Self::default();
        parameters.merge_toml_str(text)?;
        Ok(parameters)
    }

    /// Overlays a (partial) TOML document on these parameters and validates the result. On
    /// error the parameters are left unchanged.
    pub fn merge_toml_str(&mut self, text: &str) -> Result<(), EmaError> {
        let candidate = self.overlay_toml_str(text)?;
        candidate
            .validate()
            .map_err(|error| KeyLocations::new(text).locate_parameter_error(error))?;
        *self = candidate;
        Ok(())
    }

    /// These parameters with a TOML document's keys applied, each checked for its name, its
    /// type and its choices but not for its range, which [`EmaParameters::validate`] then
    /// checks on the whole. Linear in the size of the document (plus the sort of its keys).
    fn overlay_toml_str(&self, text: &str) -> Result<Self, EmaError> {
        // One parse gives the key locations and the values; a value is converted only when
        // its key is reached, so a document of many unknown keys stops at its first.
        let document = toml::de::DeTable::parse(text).map_err(|e| syntax_error(text, &e))?;
        let at = |offset: usize, error: EmaError| {
            let (line, column) = line_column(text, offset);
            EmaError::ParameterFile {
                path: None,
                line: Some(line),
                column: Some(column),
                error: Box::new(error),
            }
        };

        // Keys in the order they appear, so that the first error reported is the first in
        // the file.
        type Entry<'d, 'i> = (
            usize,
            &'d str,
            Option<&'d str>,
            &'d toml::Spanned<toml::de::DeValue<'i>>,
        );
        let mut entries: Vec<Entry<'_, '_>> = Vec::new();
        for (section, value) in document.get_ref() {
            let name: &str = section.get_ref();
            // The `[[fault]]` tables are a run's faults, read by `FaultSchedule`.
            if name == FAULT_TABLE {
                continue;
            }
            match value.get_ref() {
                toml::de::DeValue::Table(fields) => {
                    for (field, item) in fields {
                        entries.push((field.span().start, name, Some(field.get_ref()), item));
                    }
                }
                _ => entries.push((section.span().start, name, None, value)),
            }
        }
        entries.sort_by_key(|(offset, ..)| *offset);
        let value_of = |item: &toml::Spanned<toml::de::DeValue<'_>>| {
            toml::Value::deserialize(toml::de::ValueDeserializer::from(item.clone()))
                .map_err(|e| syntax_error(text, &e))
        };

        let mut base = self.to_table()?;
        for (offset, section, field, item) in entries {
            let item = value_of(item)?;
            let Some(field) = field else {
                let error = if SECTIONS.contains(&section) {
                    EmaError::Setting {
                        setting: format!("{section} = {item}"),
                        reason: format!(
                            "`{section}` is a section: write its keys under a `[{section}]` \
                             header, not {}",
                            describe_given(item.type_str())
                        ),
                    }
                } else {
                    unknown_key(section)
                };
                return Err(at(offset, error));
            };
            let key = format!("{section}.{field}");
            let setting = format!("{key} = {item}");
            set_in_table(&mut base, &key, item, &setting).map_err(|e| at(offset, e))?;
            // A value of the right TOML type may still not be one of the choices
            // (`position_sensor = "hall"`): check each key as it is set, to name it.
            if let Err(message) = Self::from_table(base.clone()) {
                return Err(at(
                    offset,
                    EmaError::Setting {
                        setting,
                        reason: message,
                    },
                ));
            }
        }
        Self::from_table(base).map_err(|message| EmaError::ParameterFile {
            path: None,
            line: None,
            column: None,
            error: Box::new(EmaError::Toml { message }),
        })
    }

    /// Reads a (partial) TOML parameter file of at most [`MAX_PARAMETER_FILE_BYTES`] and
    /// overlays it (see [`EmaParameters::merge_toml_str`]); errors name the file. Only a
    /// regular file is read (a FIFO or a device is refused before it is opened), within
    /// [`crate::input::MAX_READ_SECONDS`].
    pub fn merge_toml_file(&mut self, path: &Path) -> Result<(), EmaError> {
        let text = read_parameter_file(path)?;
        self.merge_toml_str(&text)
            .map_err(|error| in_file(path, error))
    }

    /// The defaults, then the parameter file `config` (when given), then each `KEY=VALUE`
    /// of `settings` in order, with the ranges and the cross-field rules (`|d| <= c`, the
    /// derived quantities) checked once, on the result: two settings that are only valid
    /// together (`prsm.load_friction_c=0.01` and `prsm.load_friction_d=0.005`) are accepted
    /// in either order. Names, types and choices are still checked key by key, so that an
    /// error points at its key. A range error of a key that the file sets and no setting
    /// overrides gives the file's line and column.
    pub fn from_layers<S: AsRef<str>>(
        config: Option<&Path>,
        settings: &[S],
    ) -> Result<Self, EmaError> {
        let defaults = Self::default();
        let (mut parameters, file) = match config {
            Some(path) => {
                let text = read_parameter_file(path)?;
                let parameters = defaults
                    .overlay_toml_str(&text)
                    .map_err(|error| in_file(path, error))?;
                (parameters, Some((path, text)))
            }
            None => (defaults, None),
        };
        for setting in settings {
            parameters = parameters.overlay_setting(setting.as_ref())?;
        }
        parameters.validate().map_err(|error| {
            let overridden = match &error {
                EmaError::Parameter(p) => settings.iter().any(|s| {
                    s.as_ref()
                        .split_once('=')
                        .is_some_and(|(k, _)| k.trim() == p.key)
                }),
                _ => false,
            };
            match file {
                Some((path, text)) if !overridden => {
                    in_file(path, KeyLocations::new(&text).locate_parameter_error(error))
                }
                _ => error,
            }
        })?;
        Ok(parameters)
    }
}

/// The text of a parameter file: a regular file of at most [`MAX_PARAMETER_FILE_BYTES`], read
/// within [`crate::input::MAX_READ_SECONDS`], in UTF-8.
pub(crate) fn read_parameter_file(path: &Path) -> Result<String, EmaError> {
    use crate::input::TextFileError;
    crate::input::read_text_file(
        path,
        "parameter file",
        MAX_PARAMETER_FILE_BYTES,
        "a complete one is about 4 kB",
    )
    .map_err(|error| match error {
        TextFileError::Io(error) => error,
        TextFileError::NotUtf8 { line, column } => EmaError::ParameterFile {
            path: Some(path.display().to_string()),
            line: Some(line),
            column: Some(column),
            error: Box::new(EmaError::Toml {
                message: "the file is not UTF-8 text".into(),
            }),
        },
    })
}

/// `error` of the document read from `path`, naming the file.
pub(crate) fn in_file(path: &Path, error: EmaError) -> EmaError {
    let name = path.display().to_string();
    match error {
        EmaError::ParameterFile {
            path: None,
            line,
            column,
            error,
        } => EmaError::ParameterFile {
            path: Some(name),
            line,
            column,
            error,
        },
        other @ EmaError::ParameterFile { .. } => other,
        other => EmaError::ParameterFile {
            path: Some(name),
            line: None,
            column: None,
            error: Box::new(other),
        },
    }
}

/// A TOML syntax error, located.
fn syntax_error(text: &str, error: &toml::de::Error) -> EmaError {
    let (line, column) = match error.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            (Some(line), Some(column))
        }
        None => (None, None),
    };
    EmaError::ParameterFile {
        path: None,
        line,
        column,
        error: Box::new(EmaError::Toml {
            message: error.message().trim_end().replace('\n', "; "),
        }),
    }
}

/// Where each key of a TOML document is (byte offset of the key), for locating errors.
struct KeyLocations<'t> {
    text: &'t str,
    /// Byte offset of each key's first appearance: a map, so that locating every key of a
    /// document of n keys costs O(n), not O(n²).
    offsets: HashMap<String, usize>,
}

impl<'t> KeyLocations<'t> {
    fn new(text: &'t str) -> Self {
        match toml::de::DeTable::parse(text) {
            Ok(document) => Self::from_document(text, &document),
            Err(_) => Self {
                text,
                offsets: HashMap::new(),
            },
        }
    }

    fn from_document(text: &'t str, document: &toml::Spanned<toml::de::DeTable<'_>>) -> Self {
        let mut offsets = HashMap::new();
        for (section, value) in document.get_ref() {
            let name = section.get_ref().to_string();
            offsets.entry(name.clone()).or_insert(section.span().start);
            if let toml::de::DeValue::Table(fields) = value.get_ref() {
                for (field, _) in fields {
                    offsets
                        .entry(format!("{name}.{}", field.get_ref()))
                        .or_insert(field.span().start);
                }
            }
        }
        Self { text, offsets }
    }

    fn offset(&self, key: &str) -> Option<usize> {
        self.offsets.get(key).copied()
    }

    /// A validation error located at the key it names (none for other errors).
    fn locate_parameter_error(&self, error: EmaError) -> EmaError {
        let key = match &error {
            EmaError::Parameter(p) => p.key.clone(),
            _ => String::new(),
        };
        self.locate(&key, error)
    }

    /// `error` wrapped with the line and column of `key` (none when the key is not in the
    /// document).
    fn locate(&self, key: &str, error: EmaError) -> EmaError {
        let (line, column) = match self.offset(key) {
            Some(offset) => {
                let (line, column) = line_column(self.text, offset);
                (Some(line), Some(column))
            }
            None => (None, None),
        };
        EmaError::ParameterFile {
            path: None,
            line,
            column,
            error: Box::new(error),
        }
    }
}
