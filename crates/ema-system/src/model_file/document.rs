//! A TOML document read with the place of every key, so that each error names the line, the
//! column and the key's path (`part[3].surface`).

use crate::error::EmaError;
use crate::input::line_column;
use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Where a key is: its path in the document and its byte range.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Place {
    /// `part[3].surface`; empty for the document as a whole.
    pub(crate) key: String,
    /// Byte range of the key (or of the value, for an array element).
    pub(crate) span: Range<usize>,
}

/// The text a document was read from, and the file it came from, for locating errors.
#[derive(Debug, Clone)]
pub(crate) struct Source<'t> {
    pub(crate) text: &'t str,
    pub(crate) path: Option<String>,
}

impl Source<'_> {
    /// `error` at `place`.
    pub(crate) fn at(&self, place: &Place, error: EmaError) -> EmaError {
        let (line, column) = line_column(self.text, place.span.start);
        EmaError::ModelFile {
            path: self.path.clone(),
            line: Some(line),
            column: Some(column),
            key: place.key.clone(),
            error: Box::new(error),
        }
    }

    /// A refusal at `place`: `value` is not allowed there; `allowed` says what is.
    pub(crate) fn refuse(&self, place: &Place, value: &str, allowed: String) -> EmaError {
        self.at(
            place,
            EmaError::InvalidOption {
                name: place.key.clone(),
                value: value.to_owned(),
                allowed,
            },
        )
    }

    /// A TOML syntax error, located.
    pub(crate) fn syntax(&self, error: &toml::de::Error) -> EmaError {
        let (line, column) = match error.span() {
            Some(span) => {
                let (line, column) = line_column(self.text, span.start);
                (Some(line), Some(column))
            }
            None => (None, None),
        };
        EmaError::ModelFile {
            path: self.path.clone(),
            line,
            column,
            key: String::new(),
            error: Box::new(EmaError::Toml {
                message: error.message().trim_end().replace('\n', "; "),
            }),
        }
    }
}

/// One value of the document with its place.
#[derive(Debug, Clone)]
pub(crate) struct Item<'d, 'i> {
    pub(crate) value: &'d Spanned<DeValue<'i>>,
    /// The key's span (the value's for an array element).
    pub(crate) key_span: Range<usize>,
}

/// A table of the document with its place, read key by key.
#[derive(Debug)]
pub(crate) struct Table<'d, 'i> {
    pub(crate) table: &'d DeTable<'i>,
    pub(crate) place: Place,
}

impl<'d, 'i> Table<'d, 'i> {
    /// The place of `key` in this table.
    pub(crate) fn place_of(&self, key: &str) -> Place {
        let span = self
            .table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map_or(self.place.span.clone(), |(k, _)| k.span());
        Place {
            key: self.child_path(key),
            span,
        }
    }

    fn child_path(&self, key: &str) -> String {
        if self.place.key.is_empty() {
            key.to_owned()
        } else {
            format!("{}.{key}", self.place.key)
        }
    }

    /// Its keys in document order, each with its value.
    pub(crate) fn entries(&self) -> Vec<(&'d str, Item<'d, 'i>)> {
        let mut entries: Vec<_> = self
            .table
            .iter()
            .map(|(k, v)| {
                (
                    k.get_ref().as_ref(),
                    Item {
                        value: v,
                        key_span: k.span(),
                    },
                )
            })
            .collect();
        entries.sort_by_key(|(_, item)| item.key_span.start);
        entries
    }

    /// The value of `key`, if present.
    pub(crate) fn get(&self, key: &str) -> Option<Item<'d, 'i>> {
        self.table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map(|(k, v)| Item {
                value: v,
                key_span: k.span(),
            })
    }

    /// Refuses every key not in `allowed`, offering the nearest.
    pub(crate) fn only(
        &self,
        source: &Source<'_>,
        allowed: &[&str],
        what: &str,
    ) -> Result<(), EmaError> {
        for (key, _) in self.entries() {
            if !allowed.contains(&key) {
                let suggestion = crate::error::nearest(key, allowed.iter().copied())
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                return Err(source.refuse(
                    &self.place_of(key),
                    key,
                    format!("a key of {what}: {}{suggestion}", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// The sub-table `key`, if present; a value of another type is refused.
    pub(crate) fn table(
        &self,
        source: &Source<'_>,
        key: &str,
    ) -> Result<Option<Table<'d, 'i>>, EmaError> {
        let Some(item) = self.get(key) else {
            return Ok(None);
        };
        match item.value.get_ref() {
            DeValue::Table(table) => Ok(Some(Table {
                table,
                place: Place {
                    key: self.child_path(key),
                    span: item.key_span,
                },
            })),
            other => Err(source.refuse(&self.place_of(key), &describe(other), "a table".into())),
        }
    }

    /// The string `key`, if present; a value of another type is refused.
    pub(crate) fn string(
        &self,
        source: &Source<'_>,
        key: &str,
    ) -> Result<Option<&'d str>, EmaError> {
        let Some(item) = self.get(key) else {
            return Ok(None);
        };
        match item.value.get_ref() {
            DeValue::String(s) => Ok(Some(s.as_ref())),
            other => Err(source.refuse(&self.place_of(key), &describe(other), "a string".into())),
        }
    }

    /// The array of tables `key` (`[[part]]`), each with its place; absent: none.
    pub(crate) fn tables(
        &self,
        source: &Source<'_>,
        key: &str,
    ) -> Result<Vec<Table<'d, 'i>>, EmaError> {
        let Some(item) = self.get(key) else {
            return Ok(Vec::new());
        };
        let DeValue::Array(array) = item.value.get_ref() else {
            return Err(source.refuse(
                &self.place_of(key),
                &describe(item.value.get_ref()),
                format!("an array of tables (`[[{key}]]`)"),
            ));
        };
        array
            .iter()
            .enumerate()
            .map(|(index, element)| {
                let place = Place {
                    key: format!("{}[{}]", self.child_path(key), index + 1),
                    span: element.span(),
                };
                match element.get_ref() {
                    DeValue::Table(table) => Ok(Table { table, place }),
                    other => Err(source.refuse(
                        &place,
                        &describe(other),
                        format!("a table (`[[{key}]]`)"),
                    )),
                }
            })
            .collect()
    }
}

/// A value as TOML writes it, for a setting (`prsm.clearance=2e-5`).
pub(crate) fn toml_literal(
    item: &Spanned<DeValue<'_>>,
    source: &Source<'_>,
) -> Result<String, EmaError> {
    use serde::Deserialize;
    let value = toml::Value::deserialize(toml::de::ValueDeserializer::from(item.clone()))
        .map_err(|e| source.syntax(&e))?;
    Ok(value.to_string())
}

/// What a value is, for a refusal (`a number`, `the string "x"`).
pub(crate) fn describe(value: &DeValue<'_>) -> String {
    match value {
        DeValue::String(s) => format!("\"{}\"", s.as_ref()),
        DeValue::Integer(i) => i.as_str().to_owned(),
        DeValue::Float(f) => f.as_str().to_owned(),
        DeValue::Boolean(b) => b.to_string(),
        DeValue::Datetime(d) => d.to_string(),
        DeValue::Array(_) => "an array".to_owned(),
        DeValue::Table(_) => "a table".to_owned(),
    }
}

/// The number a value holds (an integer or a float), if it is one.
pub(crate) fn number(value: &DeValue<'_>) -> Option<f64> {
    match value {
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
            .ok()
            .map(|i| i as f64),
        DeValue::Float(f) => f.as_str().parse().ok(),
        _ => None,
    }
}
