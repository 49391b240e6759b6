//! Dotted `KEY=VALUE` settings and numbers by key: each checked for its name, type and choice,
//! and the ranges on the result.

use super::set::EmaParameters;
use crate::error::{EmaError, format_number, shown};

impl EmaParameters {
    /// These parameters with each `KEY=VALUE` of `settings` applied in order (names, types
    /// and choices checked setting by setting), then the ranges and the cross-field rules
    /// checked once on the result, as [`EmaParameters::from_layers`] does.
    ///
    /// # Errors
    /// The first setting that cannot be applied; then the first value out of range.
    pub fn with_settings<S: AsRef<str>>(&self, settings: &[S]) -> Result<Self, EmaError> {
        let mut parameters = *self;
        for setting in settings {
            parameters = parameters.overlay_setting(setting.as_ref())?;
        }
        parameters.validate()?;
        Ok(parameters)
    }

    /// Applies one `KEY=VALUE` setting with a dotted key (`prsm.clearance=5e-5`,
    /// `controller.position_sensor=lvdt`), then validates. On error the parameters are left
    /// unchanged.
    ///
    /// The value is read as TOML (numbers, booleans, quoted strings), else as a number in
    /// Rust's syntax (`.5`, `1e400` → inf, refused by validation), else as a bare string.
    pub fn apply_setting(&mut self, setting: &str) -> Result<(), EmaError> {
        let candidate = self.overlay_setting(setting)?;
        candidate.validate()?;
        *self = candidate;
        Ok(())
    }

    /// These parameters with one `KEY=VALUE` setting applied, checked for its key, type and
    /// choice but not for its range.
    pub(crate) fn overlay_setting(&self, setting: &str) -> Result<Self, EmaError> {
        let bad = |reason: String| EmaError::Setting {
            setting: setting.to_owned(),
            reason,
        };
        let Some((key, raw)) = setting.split_once('=') else {
            return Err(bad(
                "expected KEY=VALUE, e.g. prsm.clearance=5e-5".to_owned()
            ));
        };
        let key = key.trim();
        let raw = raw.trim();
        if key.is_empty() {
            return Err(bad(
                "the key before `=` is empty: expected KEY=VALUE, e.g. prsm.clearance=5e-5"
                    .to_owned(),
            ));
        }
        if raw.is_empty() {
            return Err(bad(format!("no value after `=` for `{key}`")));
        }
        let value = parse_value(raw);
        let mut table = self.to_table()?;
        set_in_table(&mut table, key, value, setting)?;
        Self::from_table(table).map_err(bad)
    }

    /// Sets a numeric parameter by its dotted key (used by sweeps), then validates. On error
    /// the parameters are left unchanged.
    pub fn set_number(&mut self, key: &str, value: f64) -> Result<(), EmaError> {
        let mut table = self.to_table()?;
        let setting = format!("{key}={}", format_number(value));
        set_in_table(&mut table, key, toml::Value::Float(value), &setting)?;
        let candidate = Self::from_table(table).map_err(|reason| EmaError::Setting {
            setting: setting.clone(),
            reason,
        })?;
        candidate.validate()?;
        *self = candidate;
        Ok(())
    }

    /// Refuses the first of `values` that `key` cannot take ([`EmaParameters::set_number`]
    /// over these parameters: a value outside the key's range, such as a sweep to 1e300 N/m),
    /// naming its position, before any run is started.
    pub fn check_values(&self, key: &str, values: &[f64]) -> Result<(), EmaError> {
        for (i, &value) in values.iter().enumerate() {
            let mut probe = *self;
            probe
                .set_number(key, value)
                .map_err(|error| EmaError::Setting {
                    setting: format!("{key}={}", format_number(value)),
                    reason: format!(
                        "value {} of {} is refused, so the sweep is not started: {}",
                        i + 1,
                        values.len(),
                        error.root()
                    ),
                })?;
        }
        Ok(())
    }

    /// Reads a numeric parameter by its dotted key.
    pub fn number(&self, key: &str) -> Result<f64, EmaError> {
        let table = self.to_table()?;
        match lookup(&table, key)? {
            toml::Value::Float(v) => Ok(*v),
            toml::Value::Integer(v) => Ok(*v as f64),
            other => Err(EmaError::Setting {
                setting: key.to_owned(),
                reason: format!(
                    "`{key}` is not a number (it takes {})",
                    describe_type(other.type_str())
                ),
            }),
        }
    }
}

/// A `--set` value: TOML syntax when it parses as one value (numbers, booleans, quoted
/// strings), else a number in Rust's syntax (`.5`, `1e400`), else a bare string (so
/// `controller.position_sensor=lvdt` needs no quotes).
pub(super) fn parse_value(raw: &str) -> toml::Value {
    if let Ok(mut table) = toml::from_str::<toml::Table>(&format!("value = {raw}"))
        && table.len() == 1
        && let Some(value) = table.remove("value")
    {
        return value;
    }
    match raw.parse::<f64>() {
        Ok(number) => toml::Value::Float(number),
        Err(_) => toml::Value::String(raw.to_owned()),
    }
}

pub(super) fn lookup<'t>(table: &'t toml::Table, key: &str) -> Result<&'t toml::Value, EmaError> {
    let (section, field) = key.split_once('.').ok_or_else(|| unknown_key(key))?;
    table
        .get(section)
        .and_then(|s| s.as_table())
        .and_then(|s| s.get(field))
        .ok_or_else(|| unknown_key(key))
}

/// "a number", "true or false", … for a TOML type name.
pub(super) fn describe_type(type_str: &str) -> &'static str {
    match type_str {
        "float" => "a number",
        "integer" => "an integer",
        "boolean" => "true or false",
        "string" => "a string",
        "array" => "an array",
        "table" => "a table",
        "datetime" => "a date-time",
        _ => "another type",
    }
}

/// "a number", "a boolean", … for the TOML type of a value given.
pub(super) fn describe_given(type_str: &str) -> &'static str {
    match type_str {
        "boolean" => "a boolean",
        other => describe_type(other),
    }
}

/// Replaces an existing key's value, refusing unknown keys and values of the wrong type;
/// `setting` is how the caller wrote it, for the message.
pub(super) fn set_in_table(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
    setting: &str,
) -> Result<(), EmaError> {
    let current = lookup(table, key)?.clone();
    let value = match (&current, value) {
        // Integers are accepted where a float is expected: `structure.nut_mass = 3`.
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (current, value) if current.same_type(&value) => value,
        (current, value) => {
            let given = match &value {
                toml::Value::String(s) => format!("`{}`", shown(s)),
                other => format!("`{}`", shown(&other.to_string())),
            };
            let choices = match current {
                toml::Value::String(_) => " (one of the names listed by `ema params`)",
                _ => "",
            };
            return Err(EmaError::Setting {
                setting: setting.to_owned(),
                reason: format!(
                    "`{key}` takes {}{choices}, not {} ({given})",
                    describe_type(current.type_str()),
                    describe_given(value.type_str()),
                ),
            });
        }
    };
    let (section, field) = key.split_once('.').ok_or_else(|| unknown_key(key))?;
    if let Some(fields) = table.get_mut(section).and_then(|s| s.as_table_mut()) {
        fields.insert(field.to_owned(), value);
    }
    Ok(())
}

/// An unknown key, with the nearest valid key when it is close enough to be a typo.
pub(super) fn unknown_key(key: &str) -> EmaError {
    EmaError::UnknownKey {
        key: key.to_owned(),
        suggestion: ema_solver::names::nearest_key(key, EmaParameters::keys()),
    }
}
