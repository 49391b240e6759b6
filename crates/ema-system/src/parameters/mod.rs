//! The reference actuator's parameter set: every key of the spec with its default, read from
//! TOML over the defaults, overridden by dotted `KEY=VALUE` settings, validated as a whole.

use crate::error::{EmaError, format_number, shown};
use crate::parameter_layout::{FAULT_TABLE, SECTIONS, sections};
use ema_control::ControllerParameters;
use ema_motor::{MotorParameters, ThermalParameters};
use ema_prsm::{GearParameters, PrsmParameters};
use ema_solver::ParameterError;
use ema_structure::{LoadParameters, StructureParameters};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// Every parameter of the reference EMA, grouped as the TOML file groups them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmaParameters {
    /// `motor.*`: winding and rotor.
    pub motor: MotorParameters,
    /// `controller.*`: the cascade controller.
    pub controller: ControllerParameters,
    /// `gear.*`: the reducer between motor and screw.
    pub gear: GearParameters,
    /// `prsm.*`: the roller screw (kinematics, friction, clearance contact).
    pub prsm: PrsmParameters,
    /// `structure.*`: masses and compliances from airframe to control surface.
    pub structure: StructureParameters,
    /// `load.*`: the external hinge load.
    pub load: LoadParameters,
    /// `thermal.*`: the winding's thermal network (off unless a run turns it on).
    pub thermal: ThermalParameters,
}

/// Largest parameter file read, bytes: a complete commented file is about 4 kB, so anything
/// beyond 1 MiB is not a parameter file (and `/dev/zero` cannot exhaust memory).
pub const MAX_PARAMETER_FILE_BYTES: u64 = 1 << 20;

impl EmaParameters {
    /// Checks every value against its allowed range, and the cross-part constraints: the
    /// screw travel per motor radian `r = lead/(2π·ratio)`, the force-to-current scaling
    /// `r/(η·Kt)` and the surface mass `J/arm²` must come out finite and non-zero.
    pub fn validate(&self) -> Result<(), EmaError> {
        self.motor.validate()?;
        self.controller.validate()?;
        self.gear.validate()?;
        self.prsm.validate()?;
        self.structure.validate()?;
        self.load.validate()?;
        self.thermal.validate()?;
        let r = self.travel_per_motor_radian();
        if !(r.is_finite() && r > 0.0) {
            return Err(ParameterError::new(
                "prsm.lead",
                self.prsm.lead,
                format!(
                    "a value giving a finite, non-zero travel per motor radian \
                     r = lead/(2π·gear.ratio) (with gear.ratio = {} it is {} m/rad)",
                    format_number(self.gear.ratio),
                    format_number(r)
                ),
            )
            .into());
        }
        let force_to_current = r / (self.gear.efficiency * self.motor.torque_constant);
        if !(force_to_current.is_finite() && force_to_current > 0.0) {
            return Err(ParameterError::new(
                "motor.torque_constant",
                self.motor.torque_constant,
                format!(
                    "a value giving a finite force-to-current scaling r/(η·Kt) \
                     (it is {} A/N)",
                    format_number(force_to_current)
                ),
            )
            .into());
        }
        let surface_mass = self.structure.surface_mass();
        if !(surface_mass.is_finite() && surface_mass > 0.0) {
            return Err(ParameterError::new(
                "structure.surface_arm",
                self.structure.surface_arm,
                format!(
                    "a value giving a finite, non-zero surface mass J/arm² (with \
                     structure.surface_inertia = {} kg·m² it is {} kg)",
                    format_number(self.structure.surface_inertia),
                    format_number(surface_mass)
                ),
            )
            .into());
        }
        Ok(())
    }

    /// Nut travel per radian of motor angle, `r = lead / (2π · ratio)`, m/rad.
    pub fn travel_per_motor_radian(&self) -> f64 {
        ema_prsm::travel_per_motor_radian(self.prsm.lead, self.gear.ratio)
    }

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

    /// Every dotted key of the parameter set, in file order.
    pub fn keys() -> Vec<String> {
        sections()
            .iter()
            .flat_map(|(section, fields)| {
                fields
                    .iter()
                    .map(move |(field, _)| format!("{section}.{field}"))
            })
            .collect()
    }

    /// The whole parameter set as TOML, with a comment giving each key's unit and meaning.
    pub fn to_commented_toml(&self) -> Result<String, EmaError> {
        let table = self.to_table()?;
        let mut text = String::from(
            "# Reference EMA parameters (SI units). Every key is optional in a --config file;\n\
             # missing keys keep these defaults.\n",
        );
        for (section, fields) in sections() {
            text.push_str(&format!("\n[{section}]\n"));
            let Some(values) = table.get(section).and_then(|v| v.as_table()) else {
                continue;
            };
            for (field, description) in fields {
                if let Some(value) = values.get(*field) {
                    text.push_str(&format!("{field} = {value}  # {description}\n"));
                }
            }
        }
        Ok(text)
    }

    fn to_table(self) -> Result<toml::Table, EmaError> {
        toml::Table::try_from(self).map_err(|e| EmaError::Toml {
            message: e.to_string(),
        })
    }

    /// The parameters a table describes, or the deserialiser's message.
    fn from_table(table: toml::Table) -> Result<Self, String> {
        Self::deserialize(table).map_err(|e| e.message().trim_end().to_owned())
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

/// A `--set` value: TOML syntax when it parses as one value (numbers, booleans, quoted
/// strings), else a number in Rust's syntax (`.5`, `1e400`), else a bare string (so
/// `controller.position_sensor=lvdt` needs no quotes).
fn parse_value(raw: &str) -> toml::Value {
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

fn lookup<'t>(table: &'t toml::Table, key: &str) -> Result<&'t toml::Value, EmaError> {
    let (section, field) = key.split_once('.').ok_or_else(|| unknown_key(key))?;
    table
        .get(section)
        .and_then(|s| s.as_table())
        .and_then(|s| s.get(field))
        .ok_or_else(|| unknown_key(key))
}

/// "a number", "true or false", … for a TOML type name.
fn describe_type(type_str: &str) -> &'static str {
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
fn describe_given(type_str: &str) -> &'static str {
    match type_str {
        "boolean" => "a boolean",
        other => describe_type(other),
    }
}

/// Replaces an existing key's value, refusing unknown keys and values of the wrong type;
/// `setting` is how the caller wrote it, for the message.
fn set_in_table(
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
fn unknown_key(key: &str) -> EmaError {
    EmaError::UnknownKey {
        key: key.to_owned(),
        suggestion: ema_solver::names::nearest_key(key, EmaParameters::keys()),
    }
}

/// 1-based line and column (in characters) of byte `offset` of `text`; an offset inside a
/// character counts as that character.
pub(crate) use crate::input::line_column;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_spec_and_valid() {
        let p = EmaParameters::default();
        p.validate().unwrap();
        assert_eq!(p.structure.anchorage_stiffness, 1.4e7);
        assert_eq!(p.controller.position_gain, 1.43e5);
        assert!((p.travel_per_motor_radian() - 9.558e-5).abs() < 1e-8);
        assert!(
            (p.motor.viscous_friction - 0.002 * 60.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-12
        );
    }

    #[test]
    fn commented_toml_round_trips_and_lists_every_key() {
        let p = EmaParameters::default();
        let text = p.to_commented_toml().unwrap();
        for key in EmaParameters::keys() {
            let field = key.rsplit('.').next().unwrap();
            assert!(text.contains(&format!("{field} = ")), "{key} missing");
        }
        assert_eq!(EmaParameters::from_toml_str(&text).unwrap(), p);
    }

    #[test]
    fn partial_toml_overrides_only_its_keys() {
        let p =
            EmaParameters::from_toml_str("[prsm]\nclearance = 5e-5\n[structure]\nnut_mass = 4\n")
                .unwrap();
        assert_eq!(p.prsm.clearance, 5e-5);
        assert_eq!(p.structure.nut_mass, 4.0);
        assert_eq!(
            p.structure.rod_mass,
            EmaParameters::default().structure.rod_mass
        );
    }

    #[test]
    fn unknown_key_suggests_nearest() {
        let err = EmaParameters::from_toml_str("[prsm]\nclearence = 1e-5\n").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("prsm.clearence"), "{text}");
        assert!(text.contains("prsm.clearance"), "{text}");
        let err = EmaParameters::default()
            .apply_setting("structure.anchorage_stifness=1e8")
            .unwrap_err();
        assert!(err.to_string().contains("structure.anchorage_stiffness"));
    }

    #[test]
    fn settings_parse_numbers_strings_and_booleans() {
        let mut p = EmaParameters::default();
        p.apply_setting("prsm.clearance=5e-5").unwrap();
        p.apply_setting("controller.position_sensor=lvdt").unwrap();
        p.apply_setting("controller.force_feedback=true").unwrap();
        p.apply_setting("structure.nut_mass = 4").unwrap();
        assert_eq!(p.prsm.clearance, 5e-5);
        assert_eq!(
            p.controller.position_sensor,
            ema_control::PositionSensor::Lvdt
        );
        assert!(p.controller.force_feedback);
        assert_eq!(p.structure.nut_mass, 4.0);
    }

    #[test]
    fn settings_refuse_wrong_types_and_bad_ranges() {
        let mut p = EmaParameters::default();
        let err = p.apply_setting("prsm.clearance=wide").unwrap_err();
        assert!(err.to_string().contains("prsm.clearance"), "{err}");
        let err = p.apply_setting("structure.nut_mass=-1").unwrap_err();
        assert!(err.to_string().contains("structure.nut_mass"), "{err}");
        assert!(p.apply_setting("no_equals_sign").is_err());
        let err = p
            .apply_setting("controller.position_sensor=hall")
            .unwrap_err();
        assert!(
            err.to_string().contains("hall") || err.to_string().contains("position_sensor"),
            "{err}"
        );
    }

    #[test]
    fn malformed_toml_reports_line_and_column() {
        let err = EmaParameters::from_toml_str("[prsm]\nclearance = = 3\n").unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }

    #[test]
    fn numbers_read_back_by_key() {
        let mut p = EmaParameters::default();
        p.set_number("structure.transmission_stiffness", 5e8)
            .unwrap();
        assert_eq!(p.number("structure.transmission_stiffness").unwrap(), 5e8);
        assert!(p.number("controller.position_sensor").is_err());
        assert!(p.set_number("gear.efficiency", 1.5).is_err());
    }

    #[test]
    fn file_errors_give_the_line_and_column_of_the_key_and_the_kind() {
        let text = "[structure]\nnut_mass = 1\n\n[prsm]\nlead = 0.002\nclearence = 1e-5\n";
        let err = EmaParameters::from_toml_str(text).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("parameter file, line 6, column 1: "),
            "{err}"
        );
        assert!(matches!(err.root(), EmaError::UnknownKey { .. }));

        // The first bad key in the file is reported, not the first in alphabetical order.
        let text = "[structure]\nnut_mass = \"heavy\"\n[controller]\nspeed_kp = true\n";
        let err = EmaParameters::from_toml_str(text).unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
        assert!(err.to_string().contains("structure.nut_mass"), "{err}");

        let err = EmaParameters::from_toml_str("prsm.clearance = -3\n").unwrap_err();
        assert!(err.to_string().contains("line 1"), "{err}");
        assert!(matches!(err.root(), EmaError::Parameter(p) if p.key == "prsm.clearance"));

        let err =
            EmaParameters::from_toml_str("[controller]\nposition_sensor = \"hall\"\n").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("line 2") && text.contains("hall"), "{text}");
        assert!(text.contains("controller.position_sensor"), "{text}");

        let err = EmaParameters::from_toml_str("prsm = [1, 2]\n").unwrap_err();
        assert!(err.to_string().contains("`prsm` is a section"), "{err}");
    }

    #[test]
    fn syntax_errors_count_columns_in_characters() {
        let err = EmaParameters::from_toml_str("# é\n[prsm]\nlead = ééé\n").unwrap_err();
        assert!(err.to_string().contains("line 3, column 8"), "{err}");
        assert!(matches!(err.root(), EmaError::Toml { .. }));
    }

    #[test]
    fn failed_changes_leave_the_parameters_unchanged() {
        let mut p = EmaParameters::default();
        assert!(p.apply_setting("prsm.load_friction_c=0.001").is_err());
        assert!(
            p.merge_toml_str("[prsm]\nclearance = 1e-5\nlead = -1\n")
                .is_err()
        );
        assert!(p.set_number("structure.nut_mass", f64::NAN).is_err());
        assert_eq!(p, EmaParameters::default());
    }

    #[test]
    fn suggestions_only_for_likely_typos() {
        let suggestion = |key: &str| match unknown_key(key) {
            EmaError::UnknownKey { suggestion, .. } => suggestion,
            other => panic!("{other}"),
        };
        assert_eq!(
            suggestion("nut_mass").as_deref(),
            Some("structure.nut_mass")
        );
        assert_eq!(
            suggestion("structure.clearance").as_deref(),
            Some("prsm.clearance")
        );
        assert_eq!(suggestion("foo"), None);
        assert_eq!(suggestion(""), None);
        assert_eq!(suggestion(&"x".repeat(10_000)), None);
    }

    #[test]
    fn set_values_in_rust_number_syntax_and_refuse_empty_parts() {
        let mut p = EmaParameters::default();
        p.apply_setting("gear.ratio=.5").unwrap();
        assert_eq!(p.gear.ratio, 0.5);
        let err = p.apply_setting("gear.ratio=1e400").unwrap_err();
        assert!(err.to_string().contains("inf"), "{err}");
        assert!(p.apply_setting("=3").is_err());
        assert!(p.apply_setting("gear.ratio=").is_err());
        // A value that would smuggle in a second key is a plain (wrong-type) string.
        let err = p
            .apply_setting("gear.ratio=1\nefficiency = 0.5")
            .unwrap_err();
        assert!(err.to_string().contains("takes a number"), "{err}");
    }

    #[test]
    fn derived_quantities_must_be_finite() {
        let mut p = EmaParameters::default();
        p.prsm.lead = 1e-300;
        p.gear.ratio = 1e300;
        let err = p.validate().unwrap_err();
        assert!(err.to_string().contains("prsm.lead"), "{err}");
        let mut p = EmaParameters::default();
        p.structure.surface_arm = 1e-200;
        let err = p.validate().unwrap_err();
        assert!(err.to_string().contains("structure.surface_arm"), "{err}");
    }
}
