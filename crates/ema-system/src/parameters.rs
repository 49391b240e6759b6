//! The reference actuator's parameter set: every key of the spec with its default, read from
//! TOML over the defaults, overridden by dotted `KEY=VALUE` settings, validated as a whole.

use crate::error::EmaError;
use ema_control::ControllerParameters;
use ema_motor::MotorParameters;
use ema_prsm::{GearParameters, PrsmParameters};
use ema_structure::{LoadParameters, StructureParameters};
use serde::{Deserialize, Serialize};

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
}

/// The sections of the parameter file, each with the (field, unit and meaning) list of its
/// crate.
fn sections() -> [(&'static str, &'static [(&'static str, &'static str)]); 6] {
    [
        ("motor", MotorParameters::describe()),
        ("controller", ControllerParameters::describe()),
        ("gear", GearParameters::describe()),
        ("prsm", PrsmParameters::describe()),
        ("structure", StructureParameters::describe()),
        ("load", LoadParameters::describe()),
    ]
}

impl EmaParameters {
    /// Checks every value against its allowed range, and the cross-part constraints.
    pub fn validate(&self) -> Result<(), EmaError> {
        self.motor.validate()?;
        self.controller.validate()?;
        self.gear.validate()?;
        self.prsm.validate()?;
        self.structure.validate()?;
        self.load.validate()?;
        Ok(())
    }

    /// Nut travel per radian of motor angle, `r = lead / (2π · ratio)`, m/rad.
    pub fn travel_per_motor_radian(&self) -> f64 {
        ema_prsm::travel_per_motor_radian(self.prsm.lead, self.gear.ratio)
    }

    /// Parses a (partial) TOML document over the defaults and validates the result.
    ///
    /// Unknown keys are refused with the nearest valid key suggested; malformed TOML is
    /// reported with its line and column.
    pub fn from_toml_str(text: &str) -> Result<Self, EmaError> {
        let mut parameters = Self::default();
        parameters.merge_toml_str(text)?;
        Ok(parameters)
    }

    /// Overlays a (partial) TOML document on these parameters and validates the result.
    pub fn merge_toml_str(&mut self, text: &str) -> Result<(), EmaError> {
        let overlay: toml::Table = toml::from_str(text).map_err(|e| EmaError::Toml {
            message: toml_message(text, &e),
        })?;
        let mut base = self.to_table()?;
        for (section, value) in overlay {
            let Some(fields) = value.as_table() else {
                return Err(unknown_or_misplaced(&section));
            };
            for (field, item) in fields {
                let key = format!("{section}.{field}");
                set_in_table(&mut base, &key, item.clone())?;
            }
        }
        *self = Self::from_table(base)?;
        self.validate()
    }

    /// Applies one `KEY=VALUE` setting with a dotted key (`prsm.clearance=5e-5`,
    /// `controller.position_sensor=lvdt`), then validates.
    pub fn apply_setting(&mut self, setting: &str) -> Result<(), EmaError> {
        let (key, raw) = setting.split_once('=').ok_or_else(|| EmaError::Setting {
            setting: setting.to_owned(),
            reason: "expected KEY=VALUE, e.g. prsm.clearance=5e-5".to_owned(),
        })?;
        let key = key.trim();
        let raw = raw.trim();
        let value = parse_value(raw);
        let mut table = self.to_table()?;
        set_in_table(&mut table, key, value)?;
        *self = Self::from_table(table)?;
        self.validate()
    }

    /// Sets a numeric parameter by its dotted key (used by sweeps).
    pub fn set_number(&mut self, key: &str, value: f64) -> Result<(), EmaError> {
        let mut table = self.to_table()?;
        set_in_table(&mut table, key, toml::Value::Float(value))?;
        *self = Self::from_table(table)?;
        self.validate()
    }

    /// Reads a numeric parameter by its dotted key.
    pub fn number(&self, key: &str) -> Result<f64, EmaError> {
        let table = self.to_table()?;
        match lookup(&table, key)? {
            toml::Value::Float(v) => Ok(*v),
            toml::Value::Integer(v) => Ok(*v as f64),
            other => Err(EmaError::Setting {
                setting: key.to_owned(),
                reason: format!("`{key}` is not a number (it is {})", other.type_str()),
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

    fn from_table(table: toml::Table) -> Result<Self, EmaError> {
        Self::deserialize(table).map_err(|e| EmaError::Toml {
            message: e.message().to_owned(),
        })
    }
}

/// A `--set` value: TOML syntax when it parses (numbers, booleans, quoted strings), else a bare
/// string (so `controller.position_sensor=lvdt` needs no quotes).
fn parse_value(raw: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("value = {raw}")) {
        Ok(mut table) => table
            .remove("value")
            .unwrap_or_else(|| toml::Value::String(raw.to_owned())),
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

/// Replaces an existing key's value, refusing unknown keys and values of the wrong type.
fn set_in_table(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), EmaError> {
    let current = lookup(table, key)?.clone();
    let value = match (&current, value) {
        // Integers are accepted where a float is expected: `structure.nut_mass = 3`.
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (current, value) if current.same_type(&value) => value,
        (current, value) => {
            return Err(EmaError::Setting {
                setting: format!("{key} = {value}"),
                reason: format!(
                    "`{key}` takes a {}, not a {}",
                    current.type_str(),
                    value.type_str()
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

fn unknown_or_misplaced(section: &str) -> EmaError {
    unknown_key(section)
}

fn unknown_key(key: &str) -> EmaError {
    let keys = EmaParameters::keys();
    let nearest = keys
        .iter()
        .min_by_key(|candidate| edit_distance(key, candidate).min(field_distance(key, candidate)))
        .cloned();
    EmaError::UnknownKey {
        key: key.to_owned(),
        suggestion: nearest,
    }
}

/// Distance between the last components, so `clearence` finds `prsm.clearance`.
fn field_distance(key: &str, candidate: &str) -> usize {
    let field = key.rsplit('.').next().unwrap_or(key);
    let candidate_field = candidate.rsplit('.').next().unwrap_or(candidate);
    edit_distance(field, candidate_field) + 1
}

/// Levenshtein distance (small strings only).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != *cb);
            current[j + 1] = substitution.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        previous = current;
    }
    previous[b.len()]
}

/// A TOML parse error as "line L, column C: message".
fn toml_message(text: &str, error: &toml::de::Error) -> String {
    match error.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |p| p + 1) + 1;
            format!("line {line}, column {column}: {}", error.message())
        }
        None => error.message().to_owned(),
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
}
