//! The `[[fault]]` tables of the parameter file, as a run's faults.

use super::fault::Fault;
use super::kind::{FAULT_KINDS, FaultKind, kind_from};
use super::schedule::FaultSchedule;
use crate::error::EmaError;
use crate::gust::Gust;
use crate::parameter_layout::FAULT_TABLE;
use std::path::Path;

impl FaultSchedule {
    /// The `[[fault]]` tables of a parameter file (`kind`, `onset`, `target` for the instance
    /// it acts on, and `value` for a bias (m) or a drift (m/s), `stiffness` and `damping` for a
    /// jam, `file` for a gust, relative to the working directory); other sections are
    /// ignored.
    ///
    /// # Errors
    /// Malformed TOML, an unknown key or kind, a value out of range, an unusable gust file.
    pub fn from_toml_str(text: &str) -> Result<Self, EmaError> {
        Self::from_toml_str_in(text, None)
    }

    /// As [`FaultSchedule::from_toml_str`], with a gust's `file` relative to `directory`.
    fn from_toml_str_in(text: &str, directory: Option<&Path>) -> Result<Self, EmaError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| EmaError::Toml {
            message: e.to_string(),
        })?;
        let Some(entries) = table.get(FAULT_TABLE) else {
            return Ok(Self::none());
        };
        let bad = |reason: String| EmaError::Setting {
            setting: "[[fault]]".into(),
            reason,
        };
        let entries = entries
            .as_array()
            .ok_or_else(|| bad("`fault` must be an array of tables: write `[[fault]]`".into()))?;
        let mut faults = Vec::with_capacity(entries.len());
        for entry in entries {
            let entry = entry
                .as_table()
                .ok_or_else(|| bad("each `[[fault]]` is a table".into()))?;
            let number = |key: &str| -> Result<Option<f64>, EmaError> {
                match entry.get(key) {
                    None => Ok(None),
                    Some(toml::Value::Float(v)) => Ok(Some(*v)),
                    Some(toml::Value::Integer(v)) => Ok(Some(*v as f64)),
                    Some(other) => Err(bad(format!("`{key}` = {other} is not a number"))),
                }
            };
            const KEYS: [&str; 7] = [
                "kind",
                "onset",
                "target",
                "value",
                "stiffness",
                "damping",
                "file",
            ];
            for key in entry.keys() {
                if !KEYS.contains(&key.as_str()) {
                    return Err(bad(format!(
                        "unknown key `{key}` (allowed: {})",
                        KEYS.join(", ")
                    )));
                }
            }
            let kind = entry
                .get("kind")
                .and_then(toml::Value::as_str)
                .ok_or_else(|| bad(format!("`kind` missing: one of {FAULT_KINDS}")))?;
            let target = match entry.get("target") {
                None => None,
                Some(toml::Value::String(target)) => Some(target.clone()),
                Some(other) => {
                    return Err(bad(format!(
                        "`target` = {other} is not an instance's name in quotes"
                    )));
                }
            };
            let onset = number("onset")?.ok_or_else(|| bad("`onset` (s) missing".into()))?;
            if kind == "gust" {
                let file = entry
                    .get("file")
                    .and_then(toml::Value::as_str)
                    .ok_or_else(|| {
                        bad("a gust needs `file = \"FILE.csv\"` (time_s,force_n)".into())
                    })?;
                let path = match directory {
                    Some(directory) => directory.join(file),
                    None => Path::new(file).to_path_buf(),
                };
                faults.push(Fault {
                    kind: FaultKind::Gust(Gust::from_path(&path)?),
                    onset,
                    target,
                });
                continue;
            }
            if entry.contains_key("file") {
                return Err(bad(format!("`file` is for a gust, not for `{kind}`")));
            }
            let mut kind = kind_from(kind, number("value")?)
                .ok_or_else(|| bad(format!("kind `{kind}` unknown or its `value` missing")))?;
            if let FaultKind::Jam { stiffness, damping } = &mut kind {
                *stiffness = number("stiffness")?;
                *damping = number("damping")?;
            }
            faults.push(Fault {
                kind,
                onset,
                target,
            });
        }
        Self::new(faults)
    }

    /// The `[[fault]]` tables of the parameter file `path` (read as `--config` is); a gust's
    /// `file` is relative to the parameter file's directory.
    ///
    /// # Errors
    /// The file cannot be read; as [`FaultSchedule::from_toml_str`], naming the file.
    pub fn from_config_file(path: &std::path::Path) -> Result<Self, EmaError> {
        let text = crate::parameters::read_parameter_file(path)?;
        Self::from_toml_str_in(&text, path.parent()).map_err(|error| EmaError::ParameterFile {
            path: Some(path.display().to_string()),
            line: None,
            column: None,
            error: Box::new(error),
        })
    }
}
