//! Parameter sets by instance: a design's chains each read their own set, under the chain's
//! scope (`left`), and the parts outside the chains read the shared set (the top level's).
//!
//! Contract: a key is scoped by its set (`right.prsm.clearance`; the shared set's keys are
//! unscoped); settings are applied set by set with the ranges checked once per set on the
//! result ([`ParameterSets::with_settings`]); a parameter file for several sets has the shared
//! set's sections at the top (`[prsm]`) and a set's under its scope (`[right.prsm]`), as
//! [`ParameterSets::to_commented_toml`] prints them and [`ParameterSets::merge_toml_file`]
//! reads them.

use crate::error::EmaError;
use crate::parameters::EmaParameters;
use ema_solver::model::ModelError;

/// Parameter sets by instance: each drive chain's under its scope (`left`), and the shared
/// one (the top level's, empty name) that parts outside the chains read.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSets {
    sets: Vec<(String, EmaParameters)>,
}

impl ParameterSets {
    /// One set at the top level: the reference's, whose keys have no scope (`prsm.clearance`).
    pub fn single(parameters: EmaParameters) -> Self {
        Self {
            sets: vec![(String::new(), parameters)],
        }
    }

    /// A shared set at the top level, to which [`ParameterSets::with_set`] adds the chains'.
    pub fn shared(parameters: EmaParameters) -> Self {
        Self::single(parameters)
    }

    /// These sets and one more under `scope` (replacing one of that name).
    pub fn with_set(mut self, scope: &str, parameters: EmaParameters) -> Self {
        match self.sets.iter_mut().find(|(s, _)| s == scope) {
            Some((_, set)) => *set = parameters,
            None => self.sets.push((scope.to_owned(), parameters)),
        }
        self
    }

    /// The scopes, in the order they were given (`""` for the shared set).
    pub fn scopes(&self) -> impl Iterator<Item = &str> {
        self.sets.iter().map(|(s, _)| s.as_str())
    }

    /// The set of `scope`.
    ///
    /// # Errors
    /// [`EmaError::Model`] naming the scope and the nearest one the design has.
    pub fn get(&self, scope: &str) -> Result<&EmaParameters, EmaError> {
        self.sets
            .iter()
            .find(|(s, _)| s == scope)
            .map(|(_, p)| p)
            .ok_or_else(|| self.unknown(scope))
    }

    /// The set of `scope`, to change.
    ///
    /// # Errors
    /// As [`ParameterSets::get`].
    pub fn get_mut(&mut self, scope: &str) -> Result<&mut EmaParameters, EmaError> {
        let error = self.unknown(scope);
        self.sets
            .iter_mut()
            .find(|(s, _)| s == scope)
            .map(|(_, p)| p)
            .ok_or(error)
    }

    /// Every set, to change (a mission turns the heating on in each).
    pub fn iter_mut(&mut self) -> impl Iterator<Item = &mut EmaParameters> {
        self.sets.iter_mut().map(|(_, p)| p)
    }

    fn unknown(&self, scope: &str) -> EmaError {
        EmaError::Model(ModelError::UnknownName {
            name: format!("{scope} (as a parameter set)"),
            suggestion: crate::error::nearest(scope, self.scopes()),
        })
    }

    /// `key` (`right.prsm.clearance`) as the index of its set and the key within it. A key
    /// whose first component is not a scope belongs to the shared set.
    /// `key` (`right.prsm.clearance`) as the scope of its set and the key within it (see
    /// [`ParameterSets::apply_setting`]).
    ///
    /// # Errors
    /// A key of no set.
    pub fn split_key<'k>(&self, key: &'k str) -> Result<(String, &'k str), EmaError> {
        let (index, local) = self.split(key)?;
        Ok((self.sets[index].0.clone(), local))
    }

    fn split<'k>(&self, key: &'k str) -> Result<(usize, &'k str), EmaError> {
        if let Some((scope, rest)) = key.split_once('.')
            && let Some(index) = self
                .sets
                .iter()
                .position(|(s, _)| !s.is_empty() && s == scope)
        {
            return Ok((index, rest));
        }
        match self.sets.iter().position(|(s, _)| s.is_empty()) {
            Some(index) => Ok((index, key)),
            None => Err(EmaError::InvalidOption {
                name: "parameter key".into(),
                value: key.to_owned(),
                allowed: format!(
                    "a key with the scope of a parameter set in front: {}",
                    self.scopes()
                        .map(|s| format!("{s}.{key}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }),
        }
    }

    /// Applies one `[SCOPE.]KEY=VALUE` setting (`right.prsm.clearance=5e-5`), then validates
    /// the set. On error the sets are left unchanged.
    ///
    /// # Errors
    /// As [`EmaParameters::apply_setting`], with the scope in the key.
    pub fn apply_setting(&mut self, setting: &str) -> Result<(), EmaError> {
        let (key, value) = setting.split_once('=').unwrap_or((setting, ""));
        let (index, local) = self.split(key.trim())?;
        let scope = self.sets[index].0.clone();
        let applied = self.sets[index]
            .1
            .apply_setting(&format!("{local}={value}"));
        applied.map_err(|e| self.located(e, &scope))
    }

    /// Sets the number `[SCOPE.]KEY` to `value`, then validates the set.
    ///
    /// # Errors
    /// As [`EmaParameters::set_number`], with the scope in the key.
    pub fn set_number(&mut self, key: &str, value: f64) -> Result<(), EmaError> {
        let (index, local) = self.split(key)?;
        let scope = self.sets[index].0.clone();
        let set = self.sets[index].1.set_number(local, value);
        set.map_err(|e| self.located(e, &scope))
    }

    /// Checks that `[SCOPE.]KEY` may take each of `values` (its range), as a sweep needs.
    ///
    /// # Errors
    /// As [`EmaParameters::check_values`], with the scope in the key.
    pub fn check_values(&self, key: &str, values: &[f64]) -> Result<(), EmaError> {
        let (index, local) = self.split(key)?;
        let scope = &self.sets[index].0;
        self.sets[index]
            .1
            .check_values(local, values)
            .map_err(|e| self.located(e, scope))
    }

    /// The number `[SCOPE.]KEY`.
    ///
    /// # Errors
    /// As [`EmaParameters::number`].
    pub fn number(&self, key: &str) -> Result<f64, EmaError> {
        let (index, local) = self.split(key)?;
        let scope = &self.sets[index].0;
        self.sets[index]
            .1
            .number(local)
            .map_err(|e| self.located(e, scope))
    }

    /// Every key of every set, scoped (`left.prsm.clearance`; the shared set's unscoped).
    pub fn keys(&self) -> Vec<String> {
        self.sets
            .iter()
            .flat_map(|(scope, _)| {
                EmaParameters::keys().into_iter().map(move |key| {
                    if scope.is_empty() {
                        key
                    } else {
                        format!("{scope}.{key}")
                    }
                })
            })
            .collect()
    }

    /// `error` about a key of the set `scope`, its keys scoped; an unknown key is offered the
    /// nearest of every set's keys (`rihgt.prsm.clearance`: `right.prsm.clearance`, where the
    /// shared set alone would offer `prsm.clearance`). With the shared set only, the set's own
    /// suggestion stands: its keys are all the keys there are.
    fn located(&self, error: EmaError, scope: &str) -> EmaError {
        match error.scoped(scope) {
            EmaError::UnknownKey { key, suggestion } if self.sets.len() > 1 => {
                let keys = self.keys();
                EmaError::UnknownKey {
                    suggestion: crate::error::nearest(&key, keys.iter().map(String::as_str))
                        .or(suggestion),
                    key,
                }
            }
            other => other,
        }
    }

    /// Checks every set.
    ///
    /// # Errors
    /// The first value out of range, its key scoped.
    pub fn validate(&self) -> Result<(), EmaError> {
        for (scope, set) in &self.sets {
            set.validate().map_err(|e| e.scoped(scope))?;
        }
        Ok(())
    }
}

impl ParameterSets {
    /// These sets with each `[SCOPE.]KEY=VALUE` of `settings` applied to its set in order
    /// (names, types and choices checked setting by setting), then each changed set's ranges
    /// and cross-field rules checked once on the result.
    ///
    /// # Errors
    /// A key of no set; as [`EmaParameters::with_settings`], with the scope in the key.
    pub fn with_settings<S: AsRef<str>>(&self, settings: &[S]) -> Result<Self, EmaError> {
        let mut grouped: Vec<Vec<String>> = vec![Vec::new(); self.sets.len()];
        for setting in settings {
            let setting = setting.as_ref();
            let (key, value) = setting.split_once('=').unwrap_or((setting, ""));
            let (index, local) = self.split(key.trim())?;
            grouped[index].push(format!("{local}={value}"));
        }
        let mut changed = self.clone();
        for ((scope, set), group) in changed.sets.iter_mut().zip(grouped) {
            if !group.is_empty() {
                *set = set
                    .with_settings(&group)
                    .map_err(|e| self.located(e, scope))?;
            }
        }
        Ok(changed)
    }

    /// Overlays a parameter file for these sets: the shared set's sections at the top level
    /// (`[prsm]`), a set's under its scope (`[right.prsm]`); `[[fault]]` tables are a run's
    /// faults and are skipped. Each set's ranges are checked once, on the result; errors are
    /// [`EmaError::ParameterFile`] with the line and column of the key at fault. On error the
    /// sets are left unchanged.
    ///
    /// # Errors
    /// Malformed TOML; a table that is neither a section nor a set (the nearest offered); as
    /// [`ParameterSets::with_settings`].
    pub fn merge_toml_str(&mut self, text: &str) -> Result<(), EmaError> {
        use crate::error::SECTIONS;
        use toml::de::DeValue;
        let at = |offset: usize, error: EmaError| {
            let (line, column) = crate::input::line_column(text, offset);
            EmaError::ParameterFile {
                path: None,
                line: Some(line),
                column: Some(column),
                error: Box::new(error),
            }
        };
        let syntax = |error: toml::de::Error| {
            let offset = error.span().map_or(0, |s| s.start);
            at(
                offset,
                EmaError::Toml {
                    message: error.message().trim_end().replace('\n', "; "),
                },
            )
        };
        let document = toml::de::DeTable::parse(text).map_err(syntax)?;
        let literal = |item: &toml::Spanned<DeValue<'_>>| -> Result<String, EmaError> {
            use serde::Deserialize;
            toml::Value::deserialize(toml::de::ValueDeserializer::from(item.clone()))
                .map(|v| v.to_string())
                .map_err(syntax)
        };
        let scopes: Vec<&str> = self.scopes().filter(|s| !s.is_empty()).collect();
        let mut names: Vec<&str> = SECTIONS.to_vec();
        names.extend(scopes.iter().copied());
        let unknown = |name: &str, allowed: &str| EmaError::InvalidOption {
            name: "parameter file table".into(),
            value: name.to_owned(),
            allowed: format!(
                "{allowed}{}",
                crate::error::nearest(name, names.iter().copied())
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default()
            ),
        };
        let mut settings: Vec<(usize, String, String)> = Vec::new();
        let mut tables: Vec<_> = document.get_ref().iter().collect();
        tables.sort_by_key(|(k, _)| k.span().start);
        for (name, value) in tables {
            let name: &str = name.get_ref();
            let offset = document
                .get_ref()
                .iter()
                .find(|(k, _)| k.get_ref().as_ref() == name)
                .map_or(0, |(k, _)| k.span().start);
            if name == crate::faults::FAULT_TABLE {
                continue;
            }
            let DeValue::Table(table) = value.get_ref() else {
                return Err(at(
                    offset,
                    unknown(name, "a table (`[prsm]`, `[right.prsm]`)"),
                ));
            };
            let mut push = |scope: &str, section: &str, fields: &toml::de::DeTable<'_>| {
                for (field, item) in fields {
                    let key = if scope.is_empty() {
                        format!("{section}.{}", field.get_ref())
                    } else {
                        format!("{scope}.{section}.{}", field.get_ref())
                    };
                    let setting = format!("{key}={}", literal(item)?);
                    settings.push((field.span().start, setting, key));
                }
                Ok::<(), EmaError>(())
            };
            if SECTIONS.contains(&name) {
                push("", name, table)?;
            } else if scopes.contains(&name) {
                for (section, fields) in table {
                    let section_name: &str = section.get_ref();
                    match fields.get_ref() {
                        DeValue::Table(fields) if SECTIONS.contains(&section_name) => {
                            push(name, section_name, fields)?;
                        }
                        _ => {
                            return Err(at(
                                section.span().start,
                                unknown(
                                    &format!("{name}.{section_name}"),
                                    &format!(
                                        "a section of the set `{name}`: {}",
                                        SECTIONS.join(", ")
                                    ),
                                ),
                            ));
                        }
                    }
                }
            } else {
                return Err(at(
                    offset,
                    unknown(
                        name,
                        &format!(
                            "a section ({}) or a set of the model ({})",
                            SECTIONS.join(", "),
                            scopes.join(", ")
                        ),
                    ),
                ));
            }
        }
        settings.sort_by_key(|(offset, ..)| *offset);
        let only: Vec<&str> = settings.iter().map(|(_, s, _)| s.as_str()).collect();
        let changed = self.with_settings(&only).map_err(|error| {
            let offset = match error.root() {
                EmaError::Parameter(p) => settings.iter().find(|(_, _, k)| *k == p.key),
                EmaError::Setting { setting, .. } => settings
                    .iter()
                    .find(|(_, s, _)| s.ends_with(setting.as_str())),
                EmaError::UnknownKey { key, .. } => {
                    settings.iter().find(|(_, _, k)| k.ends_with(key.as_str()))
                }
                _ => None,
            }
            .map(|(offset, ..)| *offset);
            match offset {
                Some(offset) => at(offset, error),
                None => error,
            }
        })?;
        *self = changed;
        Ok(())
    }

    /// Overlays the parameter file at `path` (see [`ParameterSets::merge_toml_str`]); errors
    /// name the file.
    ///
    /// # Errors
    /// The file cannot be read; as [`ParameterSets::merge_toml_str`].
    pub fn merge_toml_file(&mut self, path: &std::path::Path) -> Result<(), EmaError> {
        let text = crate::parameters::read_parameter_file(path)?;
        self.merge_toml_str(&text)
            .map_err(|error| crate::parameters::in_file(path, error))
    }

    /// Every set as commented TOML: the shared set's sections first (`[prsm]`), then each
    /// set's under its scope (`[right.prsm]`), every key with its unit, readable back by
    /// [`ParameterSets::merge_toml_str`].
    ///
    /// # Errors
    /// A set that cannot be written (none today).
    pub fn to_commented_toml(&self) -> Result<String, EmaError> {
        let mut text = String::new();
        for (scope, set) in &self.sets {
            let commented = set.to_commented_toml()?;
            if scope.is_empty() {
                text += &commented;
                continue;
            }
            text += &format!("\n# ---- the parameter set `{scope}` ----\n");
            for line in commented.lines() {
                match line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                    Some(section) => text += &format!("[{scope}.{section}]\n"),
                    None => {
                        text += line;
                        text.push('\n');
                    }
                }
            }
        }
        Ok(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_validated_once_all_are_in_each_set() {
        let p = EmaParameters::default();
        let sets = ParameterSets::shared(p).with_set("right", p);
        // c = 0.08 by default: d = 0.1 alone is refused, with c = 0.2 first or after it not.
        for settings in [
            [
                "right.prsm.load_friction_d=0.1",
                "right.prsm.load_friction_c=0.2",
            ],
            [
                "right.prsm.load_friction_c=0.2",
                "right.prsm.load_friction_d=0.1",
            ],
        ] {
            let changed = sets.with_settings(&settings).unwrap();
            assert_eq!(changed.number("right.prsm.load_friction_d").unwrap(), 0.1);
            assert_eq!(
                changed.number("prsm.load_friction_d").unwrap(),
                p.prsm.load_friction_d
            );
        }
        let error = sets
            .with_settings(&["right.prsm.load_friction_d=0.1"])
            .unwrap_err();
        assert!(
            error.to_string().contains("right.prsm.load_friction"),
            "{error}"
        );
    }

    fn suggestion(error: EmaError) -> Option<String> {
        match error {
            EmaError::UnknownKey { suggestion, .. } => suggestion,
            other => panic!("not an unknown key: {other}"),
        }
    }

    #[test]
    fn an_unknown_key_is_offered_the_nearest_of_every_sets_keys() {
        let p = EmaParameters::default();
        let pair = ParameterSets::shared(p)
            .with_set("left", p)
            .with_set("right", p);
        // A misspelt scope falls to the shared set, whose own nearest key is unscoped.
        for error in [
            pair.number("rihgt.prsm.clearance").unwrap_err(),
            pair.clone()
                .apply_setting("rihgt.prsm.clearance=1e-5")
                .unwrap_err(),
            pair.with_settings(&["rihgt.prsm.clearance=1e-5"])
                .unwrap_err(),
        ] {
            assert_eq!(suggestion(error).as_deref(), Some("right.prsm.clearance"));
        }
        // A misspelt key of a set is offered the set's key, scoped.
        assert_eq!(
            suggestion(pair.number("left.prsm.clearence").unwrap_err()).as_deref(),
            Some("left.prsm.clearance")
        );
        // With the shared set only, the set's own suggestion (by the last component) stands.
        let single = ParameterSets::single(p);
        assert_eq!(
            suggestion(single.number("nut_mass").unwrap_err()),
            suggestion(p.number("nut_mass").unwrap_err())
        );
        assert_eq!(
            suggestion(single.number("nut_mass").unwrap_err()).as_deref(),
            Some("structure.nut_mass")
        );
    }
}
