//! A model file written by a program: the same document [`ModelFile::parse`] reads, put
//! together part by part, so that a model built in code and the file that declares it are one
//! mechanism, and equal.
//!
//! Contract: [`ModelDocument`] holds a model file's contents: its name, the shared parameter
//! set, the named sets (`[sets.NAME]`, each written as its differences from the shared set),
//! the parts (`[[part]]`, each a type, a name and its keys as TOML values, in the order given)
//! and the aliases. Every change is checked at once by reading the document as a model file:
//! a change the file would refuse is refused, with the file's message (the key, what is
//! allowed, the nearest name), and leaves the document as it was. [`ModelDocument::to_toml`]
//! is the text, [`ModelDocument::model_file`] the model file it reads as. Lines and columns in
//! messages are those of [`ModelDocument::to_toml`]'s text.
//!
//! ```
//! use ema_system::EmaParameters;
//! use ema_system::model_file::ModelFile;
//! use ema_system::model_file::builder::ModelDocument;
//!
//! let p = EmaParameters::default();
//! let mut doc = ModelDocument::new("redundant pair", &p);
//! doc.part("mass", "surface", &[("mass", "structure.surface_mass".into())])?;
//! let mut right = p;
//! right.prsm.clearance = 5e-5;
//! doc.drive_chain("left", None, &[("surface", "surface".into())])?;
//! doc.drive_chain("right", Some(&right), &[("surface", "surface".into())])?;
//! doc.part("aerodynamic_load", "aero", &[("node", "surface".into()), ("constant_force", 0.0.into())])?;
//! let file = doc.model_file()?;
//! assert_eq!(file.parameters().number("right.prsm.clearance")?, 5e-5);
//! // The text reads back as the same model.
//! let again = ModelFile::parse(&doc.to_toml(), None)?;
//! assert_eq!(format!("{:?}", again.design().model()?), format!("{:?}", file.design().model()?));
//! // A node that does not exist is refused with the nearest, and the part is not added.
//! let refused = doc.part("aerodynamic_load", "gust", &[("node", "surfce".into())]).unwrap_err();
//! assert!(refused.to_string().contains("did you mean `surface`"), "{refused}");
//! assert_eq!(doc.part_count(), 4);
//! # Ok::<(), ema_system::EmaError>(())
//! ```

use super::{ModelFile, Value};
use crate::error::{EmaError, SECTIONS};
use crate::parameters::EmaParameters;

/// A part as [`ModelDocument::parts`] takes it: its type, its name and its keys.
pub type PartFields<'a> = (&'a str, &'a str, &'a [(&'a str, toml::Value)]);

/// One `[[part]]` of a document.
#[derive(Debug, Clone, PartialEq)]
struct Part {
    kind: String,
    name: String,
    fields: Vec<(String, toml::Value)>,
}

/// A model file's contents, written by a program (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDocument {
    name: String,
    shared: EmaParameters,
    sets: Vec<(String, EmaParameters)>,
    parts: Vec<Part>,
    aliases: Vec<(String, String)>,
}

impl ModelDocument {
    /// An empty document named `name` whose shared set (`[parameters]`) is `shared`.
    pub fn new(name: &str, shared: &EmaParameters) -> Self {
        Self {
            name: name.to_owned(),
            shared: *shared,
            sets: Vec::new(),
            parts: Vec::new(),
            aliases: Vec::new(),
        }
    }

    /// The reference EMA on `parameters`, as `models/reference.toml` declares it: one geared
    /// chain at the top level owning its surface, the aerodynamic load on that surface, and
    /// the alias `current`. Checked when it is read ([`ModelDocument::model_file`]).
    pub fn reference(parameters: &EmaParameters) -> Self {
        let mut document = Self::new("reference", parameters);
        document.push_part("drive_chain", "", &[]);
        document.push_part("aerodynamic_load", "aero", &[("node", "surface".into())]);
        document
            .aliases
            .push(("current".to_owned(), "motor_current".to_owned()));
        document
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// How many parts it has.
    pub fn part_count(&self) -> usize {
        self.parts.len()
    }

    /// The shared set.
    pub fn shared(&self) -> &EmaParameters {
        &self.shared
    }

    /// Adds the parameter set `name` (`[sets.NAME]`), which a drive chain names with its
    /// `parameters` key.
    ///
    /// # Errors
    /// A set of that name already; a name the file refuses (a section's, one with `.`).
    pub fn set(&mut self, name: &str, parameters: &EmaParameters) -> Result<&mut Self, EmaError> {
        self.checked(|document| document.add_set(name, parameters))
    }

    /// Adds a part of type `kind` (`mass`, `spring_damper`, `aerodynamic_load`,
    /// `drive_chain`, `chain` and its blocks `motor`, `controller`, `screw_drive`) under
    /// `name` with the keys `fields` (each as the file writes it: a number, a string, an
    /// inline table `{ key = …, scale = … }`, a block's section `{ clearance = 5e-5 }`). A
    /// chain's blocks follow it: until the last is added the chain is refused as incomplete,
    /// so add a chain and its blocks with [`ModelDocument::parts`].
    ///
    /// # Errors
    /// Whatever the file refuses of it: an unknown type or key (with the nearest), a value of
    /// the wrong type or out of range, two parts under one name, a node that does not exist.
    pub fn part(
        &mut self,
        kind: &str,
        name: &str,
        fields: &[(&str, toml::Value)],
    ) -> Result<&mut Self, EmaError> {
        self.checked(|document| {
            document.push_part(kind, name, fields);
            Ok(())
        })
    }

    /// Adds the parts `parts` (type, name, keys), checked once all are added: a `chain` with
    /// its blocks.
    ///
    /// # Errors
    /// As [`ModelDocument::part`]; refused, none is added.
    pub fn parts(&mut self, parts: &[PartFields<'_>]) -> Result<&mut Self, EmaError> {
        self.checked(|document| {
            for (kind, name, fields) in parts {
                document.push_part(kind, name, fields);
            }
            Ok(())
        })
    }

    /// Adds a drive chain under `name` with the keys `fields` (`kind`, `surface`, …): with
    /// `parameters`, on a set of its own under its name (`[sets.NAME]`, so that its keys are
    /// `NAME.prsm.clearance`); without, on the file's default (a copy of the shared set, or
    /// the set its `parameters` key names; the shared set itself for the chain at the top
    /// level, named `""`).
    ///
    /// # Errors
    /// As [`ModelDocument::part`]; `parameters` for the chain at the top level (it reads the
    /// shared set: give them to [`ModelDocument::new`]) or for a chain whose fields name a set.
    pub fn drive_chain(
        &mut self,
        name: &str,
        parameters: Option<&EmaParameters>,
        fields: &[(&str, toml::Value)],
    ) -> Result<&mut Self, EmaError> {
        self.checked(|document| {
            if let Some(parameters) = parameters {
                let refuse = |allowed: &str| EmaError::InvalidOption {
                    name: format!("parameters of the drive chain `{name}`"),
                    value: "a parameter set of its own".into(),
                    allowed: allowed.to_owned(),
                };
                if name.is_empty() {
                    return Err(refuse(
                        "none for the chain at the top level: it reads the shared set, which \
                         is the document's (`[parameters]`)",
                    ));
                }
                if fields.iter().any(|(key, _)| *key == "parameters") {
                    return Err(refuse(
                        "none for a chain whose `parameters` key names the set it reads",
                    ));
                }
                document.add_set(name, parameters)?;
            }
            document.push_part("drive_chain", name, fields);
            Ok(())
        })
    }

    /// Adds the alias `alias` of the quantity `target` (`[aliases]`).
    ///
    /// # Errors
    /// A name the model already has; a target it does not have.
    pub fn alias(&mut self, alias: &str, target: &str) -> Result<&mut Self, EmaError> {
        self.checked(|document| {
            document.aliases.retain(|(a, _)| a != alias);
            document.aliases.push((alias.to_owned(), target.to_owned()));
            Ok(())
        })
    }

    /// The model file's text: `name`, `[parameters]` and `[sets.NAME]` (each as its
    /// differences from the defaults, or from the shared set), the parts, the aliases.
    pub fn to_toml(&self) -> String {
        let mut text = format!("name = {}\n", toml::Value::String(self.name.clone()));
        let defaults = EmaParameters::default();
        text += &set_text("parameters", &self.shared, &defaults, false);
        for (name, parameters) in &self.sets {
            let header = format!("sets.{}", key_text(name));
            text += &set_text(&header, parameters, &self.shared, true);
        }
        for part in &self.parts {
            text += &format!(
                "\n[[part]]\nname = {}\ntype = {}\n",
                toml::Value::String(part.name.clone()),
                toml::Value::String(part.kind.clone())
            );
            for (key, value) in &part.fields {
                text += &format!("{} = {}\n", key_text(key), value_text(value));
            }
        }
        if !self.aliases.is_empty() {
            text += "\n[aliases]\n";
            for (alias, target) in &self.aliases {
                text += &format!(
                    "{} = {}\n",
                    key_text(alias),
                    toml::Value::String(target.clone())
                );
            }
        }
        text
    }

    /// The model file it reads as.
    ///
    /// # Errors
    /// As [`ModelFile::parse`] (the place is in [`ModelDocument::to_toml`]'s text, named
    /// `<NAME>` in messages); a set that does not read back as given.
    pub fn model_file(&self) -> Result<ModelFile, EmaError> {
        let file = ModelFile::parse(&self.to_toml(), None).map_err(|error| match error {
            EmaError::ModelFile {
                path: None,
                line,
                column,
                key,
                error,
            } => EmaError::ModelFile {
                path: Some(format!("<{}>", self.name)),
                line,
                column,
                key,
                error,
            },
            other => other,
        })?;
        // Every set is written as its differences, each value as TOML writes a number: it
        // must read back to the bit.
        let sets = file.parameters();
        let written = std::iter::once(("", &self.shared))
            .chain(self.sets.iter().map(|(n, p)| (n.as_str(), p)));
        for (name, parameters) in written {
            if sets.get(name)? != parameters {
                return Err(EmaError::InvalidOption {
                    name: "parameter set".into(),
                    value: if name.is_empty() {
                        "the shared set".into()
                    } else {
                        format!("`{name}`")
                    },
                    allowed: "a set that the model file reads back as given (please report \
                              this: the set's text does not read back to the bit)"
                        .into(),
                });
            }
        }
        Ok(file)
    }

    /// Applies `change`, then reads the document: refused, the document is left as it was.
    fn checked(
        &mut self,
        change: impl FnOnce(&mut Self) -> Result<(), EmaError>,
    ) -> Result<&mut Self, EmaError> {
        let before = self.clone();
        let outcome = change(self).and_then(|()| self.model_file().map(|_| ()));
        match outcome {
            Ok(()) => Ok(self),
            Err(error) => {
                *self = before;
                Err(error)
            }
        }
    }

    fn add_set(&mut self, name: &str, parameters: &EmaParameters) -> Result<(), EmaError> {
        if self.sets.iter().any(|(n, _)| n == name) {
            return Err(EmaError::InvalidOption {
                name: "parameter set".into(),
                value: name.to_owned(),
                allowed: format!("a name no other set has: `{name}` is declared already"),
            });
        }
        self.sets.push((name.to_owned(), *parameters));
        Ok(())
    }

    fn push_part(&mut self, kind: &str, name: &str, fields: &[(&str, toml::Value)]) {
        self.parts.push(Part {
            kind: kind.to_owned(),
            name: name.to_owned(),
            fields: fields
                .iter()
                .map(|(k, v)| ((*k).to_owned(), v.clone()))
                .collect(),
        });
    }
}

impl Value {
    /// The value as a model file writes it: a number, a key (`"structure.surface_mass"`) or
    /// an inline table `{ key = …, scale = …, set = … }`.
    pub fn to_toml(&self) -> toml::Value {
        match self {
            Self::Number(value) => toml::Value::Float(*value),
            Self::Key {
                key,
                set: None,
                scale,
            } if *scale == 1.0 => toml::Value::String(key.clone()),
            Self::Key { key, set, scale } => {
                let mut table = toml::Table::new();
                table.insert("key".into(), toml::Value::String(key.clone()));
                table.insert("scale".into(), toml::Value::Float(*scale));
                if let Some(set) = set {
                    table.insert("set".into(), toml::Value::String(set.clone()));
                }
                toml::Value::Table(table)
            }
        }
    }
}

/// `value` as TOML writes it, numbers in the shorter of the decimal and the scientific form
/// (`5e-5`, not `0.00005`; `1e-300` is not three hundred digits), each reading back to the
/// bit.
fn value_text(value: &toml::Value) -> String {
    match value {
        toml::Value::Float(number) if number.is_finite() => {
            let decimal = value.to_string();
            let scientific = format!("{number:e}");
            if scientific.len() < decimal.len() {
                scientific
            } else {
                decimal
            }
        }
        toml::Value::Table(table) => {
            let fields: Vec<String> = table
                .iter()
                .map(|(key, value)| format!("{} = {}", key_text(key), value_text(value)))
                .collect();
            format!("{{ {} }}", fields.join(", "))
        }
        other => other.to_string(),
    }
}

/// `key` as a TOML key: bare when it can be, quoted otherwise.
pub(super) fn key_text(key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        key.to_owned()
    } else {
        toml::Value::String(key.to_owned()).to_string()
    }
}

/// The tables `[HEADER.SECTION]` of the values of `parameters` that differ from `base`; with
/// `always`, `[HEADER]` even when none does (so that the set exists).
fn set_text(
    header: &str,
    parameters: &EmaParameters,
    base: &EmaParameters,
    always: bool,
) -> String {
    let (Ok(table), Ok(base)) = (
        toml::Table::try_from(*parameters),
        toml::Table::try_from(*base),
    ) else {
        return String::new();
    };
    let mut text = String::new();
    for section in SECTIONS {
        let (Some(fields), Some(base_fields)) = (
            table.get(section).and_then(toml::Value::as_table),
            base.get(section).and_then(toml::Value::as_table),
        ) else {
            continue;
        };
        let changed: Vec<String> = fields
            .iter()
            .filter(|(field, value)| base_fields.get(*field) != Some(*value))
            .map(|(field, value)| format!("{} = {}\n", key_text(field), value_text(value)))
            .collect();
        if !changed.is_empty() {
            text += &format!("\n[{header}.{section}]\n{}", changed.concat());
        }
    }
    if text.is_empty() && always {
        text = format!("\n[{header}]\n");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Design;
    use std::path::Path;

    fn model_text(file: &ModelFile) -> String {
        format!("{:?}", file.design().model().unwrap())
    }

    fn example(name: &str) -> ModelFile {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models")
            .join(name);
        ModelFile::load(&path).unwrap()
    }

    #[test]
    fn the_reference_document_is_the_reference_and_its_file() {
        let mut p = EmaParameters::default();
        p.prsm.clearance = 3.25e-5;
        p.structure.nut_mass = 2.0 / 3.0;
        let document = ModelDocument::reference(&p);
        let file = document.model_file().unwrap();
        assert_eq!(file.parameters().get("").unwrap(), &p);
        assert_eq!(
            model_text(&file),
            format!("{:?}", Design::reference(&p).model().unwrap())
        );
        let defaults = ModelDocument::reference(&EmaParameters::default())
            .model_file()
            .unwrap();
        let shipped = example("reference.toml");
        assert_eq!(model_text(&defaults), model_text(&shipped));
        assert_eq!(defaults.parameters(), shipped.parameters());
    }

    #[test]
    fn a_pair_with_a_set_per_chain_is_the_file_that_declares_it() {
        let p = EmaParameters::default();
        let mut document = ModelDocument::new("redundant pair", &p);
        document
            .part(
                "mass",
                "surface",
                &[("mass", "structure.surface_mass".into())],
            )
            .unwrap();
        for side in ["left", "right"] {
            document
                .drive_chain(side, None, &[("surface", "surface".into())])
                .unwrap();
        }
        document
            .part(
                "aerodynamic_load",
                "aero",
                &[("node", "surface".into()), ("constant_force", 0.0.into())],
            )
            .unwrap();
        let built = document.model_file().unwrap();
        let shipped = example("redundant_pair.toml");
        assert_eq!(model_text(&built), model_text(&shipped));
        assert_eq!(built.parameters(), shipped.parameters());

        // A set of its own, written as its differences from the shared set.
        let mut right = p;
        right.prsm.clearance = 5e-5;
        right.controller.position_sensor = ema_control::PositionSensor::Lvdt;
        let mut own = ModelDocument::new("pair", &p);
        own.part(
            "mass",
            "surface",
            &[("mass", "structure.surface_mass".into())],
        )
        .unwrap();
        own.drive_chain("right", Some(&right), &[("surface", "surface".into())])
            .unwrap();
        let text = own.to_toml();
        assert!(
            text.contains("[sets.right.prsm]\nclearance = 5e-5\n"),
            "{text}"
        );
        assert!(!text.contains("[parameters"), "{text}");
        let file = own.model_file().unwrap();
        assert_eq!(file.parameters().get("right").unwrap(), &right);
    }

    #[test]
    fn the_reference_with_its_blocks_apart_is_its_file() {
        let mut document = ModelDocument::new("reference, blocks apart", &EmaParameters::default());
        let motor: &[(&str, toml::Value)] = &[("chain", "".into())];
        let controller: &[(&str, toml::Value)] =
            &[("chain", "".into()), ("drives", "motor".into())];
        let screw: &[(&str, toml::Value)] = &[
            ("chain", "".into()),
            ("driven_by", "motor".into()),
            ("kind", "geared".into()),
        ];
        // Alone, the chain lacks its blocks.
        let error = document.part("chain", "", &[]).unwrap_err().to_string();
        assert!(
            error.contains("has no motor and no controller and no screw_drive"),
            "{error}"
        );
        assert_eq!(document.part_count(), 0);
        document
            .parts(&[
                ("chain", "", &[]),
                ("motor", "motor", motor),
                ("controller", "controller", controller),
                ("screw_drive", "screw", screw),
            ])
            .unwrap()
            .part("aerodynamic_load", "aero", &[("node", "surface".into())])
            .unwrap()
            .alias("current", "motor_current")
            .unwrap();
        let built = document.model_file().unwrap();
        let shipped = example("reference_blocks_apart.toml");
        assert_eq!(model_text(&built), model_text(&shipped));
        assert_eq!(built.parameters(), shipped.parameters());
        let declared = |file: &ModelFile| -> Vec<(String, crate::model_file::PartKind)> {
            file.parts()
                .iter()
                .map(|p| (p.name.clone(), p.kind.clone()))
                .collect()
        };
        assert_eq!(declared(&built), declared(&shipped));
    }

    #[test]
    fn a_refused_change_leaves_the_document_as_it_was() {
        let p = EmaParameters::default();
        let mut document = ModelDocument::new("m", &p);
        document
            .part("mass", "surface", &[("mass", 30.0.into())])
            .unwrap();
        let before = document.clone();
        let error = document
            .part("mas", "bracket", &[("mass", 1.0.into())])
            .unwrap_err()
            .to_string();
        assert!(error.starts_with("model file <m>, line "), "{error}");
        assert!(error.contains("did you mean `mass`"), "{error}");
        assert_eq!(document, before);
        let error = document
            .part("mass", "surface", &[("mass", 1.0.into())])
            .unwrap_err()
            .to_string();
        assert!(error.contains("declares `surface` already"), "{error}");
        let error = document
            .drive_chain("", Some(&p), &[])
            .unwrap_err()
            .to_string();
        assert!(error.contains("top level"), "{error}");
        let error = document
            .drive_chain("prsm", None, &[("surface", "surface".into())])
            .unwrap_err()
            .to_string();
        assert!(error.contains("parameter section"), "{error}");
        let error = document.alias("x", "nothing").unwrap_err().to_string();
        assert!(error.contains("nothing"), "{error}");
        assert_eq!(document, before);
    }

    #[test]
    fn values_are_written_as_the_file_reads_them() {
        let values = [
            Value::Number(2.5e-7),
            Value::Key {
                key: "structure.surface_mass".into(),
                set: None,
                scale: 1.0,
            },
            Value::Key {
                key: "structure.aero_stiffness".into(),
                set: Some("left".into()),
                scale: 0.5,
            },
        ];
        let texts: Vec<String> = values.iter().map(|v| value_text(&v.to_toml())).collect();
        assert_eq!(texts[0], "2.5e-7");
        assert_eq!(texts[1], "\"structure.surface_mass\"");
        assert_eq!(
            texts[2],
            "{ key = \"structure.aero_stiffness\", scale = 0.5, set = \"left\" }"
        );
        for number in [1e-300, 0.1 + 0.2, -3.0, 1e15, 123456.789, 2.0 / 3.0] {
            let text = value_text(&toml::Value::Float(number));
            let read: toml::Table = toml::from_str(&format!("x = {text}")).unwrap();
            assert_eq!(read["x"].as_float(), Some(number), "{text}");
            assert!(text.len() <= 24, "{text}");
        }
    }
}
