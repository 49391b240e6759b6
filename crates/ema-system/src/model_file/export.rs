//! A model file as one self-contained document: what an FMU ships, so that the model reads
//! back without the parameter files it named (they are relative to a file the FMU does not
//! have) and with the start values a user gave.
//!
//! Contract: [`ModelFile::self_contained`] writes every key of every parameter set out in full
//! (`[parameters.SECTION]` for the shared set, `[sets.SCOPE.SECTION]` for the others, in the
//! sets' order, no `file` and no `from`) beside the file's own parts and aliases (a block's
//! sections dropped: they are in its chain's set), reads the document back, and refuses it
//! unless it gives the same sets, parts and aliases.

use super::ModelFile;
use crate::design::ParameterSets;
use crate::error::EmaError;

/// The refusal of an export that would not read back to the same model.
fn refused(value: String, allowed: &str) -> EmaError {
    EmaError::InvalidOption {
        name: "self-contained model file".into(),
        value,
        allowed: allowed.into(),
    }
}

impl ModelFile {
    /// This model with the parameter sets `sets` (the file's own scopes, in its order) as one
    /// document that names no other file: read back by [`ModelFile::parse`] without a path,
    /// it declares the same model on `sets`. Its [`ModelFile::text`] is the document.
    ///
    /// # Errors
    /// Sets whose scopes are not the file's; a value out of range (as the file's own
    /// reading would refuse it); a document that would not read back to the same sets, parts
    /// and aliases.
    pub fn self_contained(&self, sets: &ParameterSets) -> Result<ModelFile, EmaError> {
        let ours: Vec<&str> = self.parameters.scopes().collect();
        let given: Vec<&str> = sets.scopes().collect();
        if ours != given {
            return Err(refused(
                format!("parameter sets {given:?}"),
                &format!("the sets of the model file, in its order: {ours:?}"),
            ));
        }
        sets.validate()?;
        let mut rest: toml::Table =
            self.text
                .parse()
                .map_err(|e: toml::de::Error| EmaError::Toml {
                    message: e.message().trim_end().to_owned(),
                })?;
        rest.remove("parameters");
        rest.remove("sets");
        // A block's sections are in its chain's set, written in full below.
        if let Some(toml::Value::Array(parts)) = rest.get_mut("part") {
            for part in parts.iter_mut().filter_map(toml::Value::as_table_mut) {
                let block = part
                    .get("type")
                    .and_then(toml::Value::as_str)
                    .is_some_and(|t| ["motor", "controller", "screw_drive"].contains(&t));
                if block {
                    part.retain(|key, _| !crate::error::SECTIONS.contains(&key));
                }
            }
        }
        rest.insert("name".into(), toml::Value::String(self.name.clone()));
        let declared = toml::to_string(&rest).map_err(|e| EmaError::Toml {
            message: e.to_string(),
        })?;
        let mut document = format!(
            "# The model `{}` as one self-contained file: every parameter set written out in \
             full, in the order of its sets.\n",
            self.name.replace('\n', " ")
        );
        document.push_str(&declared);
        for scope in sets.scopes() {
            let prefix = if scope.is_empty() {
                "parameters".to_owned()
            } else {
                format!("sets.{}", super::builder::key_text(scope))
            };
            let text = sets.get(scope)?.to_commented_toml()?;
            // The parameter file's sections under the set's table; its heading comment goes.
            let mut in_section = false;
            for line in text.lines() {
                if let Some(section) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                    document.push_str(&format!("\n[{prefix}.{section}]\n"));
                    in_section = true;
                } else if in_section && !line.is_empty() {
                    document.push_str(line);
                    document.push('\n');
                }
            }
        }
        let read = ModelFile::parse(&document, None)?;
        if read.parameters != *sets {
            return Err(refused(
                "its parameter sets".into(),
                "a document that reads back to the sets it was written from",
            ));
        }
        let declaration = |file: &ModelFile| -> Vec<(String, super::PartKind)> {
            file.parts
                .iter()
                .map(|p| (p.name.clone(), p.kind.clone()))
                .collect()
        };
        let sorted = |file: &ModelFile| {
            let mut aliases = file.aliases.as_ref().clone();
            aliases.sort();
            aliases
        };
        if declaration(&read) != declaration(self) || sorted(&read) != sorted(self) {
            return Err(refused(
                "its parts or aliases".into(),
                "a document that reads back to the parts and aliases of the file",
            ));
        }
        Ok(read)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn models() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
    }

    #[test]
    fn every_shipped_model_reads_back_alone_to_the_same_model() {
        for entry in std::fs::read_dir(models()).unwrap() {
            let path = entry.unwrap().path();
            let file = ModelFile::load(&path).unwrap();
            let alone = file.self_contained(file.parameters()).unwrap();
            assert!(!alone.text().contains("file ="), "{}", path.display());
            assert_eq!(alone.name(), file.name());
            assert_eq!(alone.parameters(), file.parameters(), "{}", path.display());
            let (a, b) = (
                file.design().model().unwrap(),
                alone.design().model().unwrap(),
            );
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "{}", path.display());
        }
    }

    #[test]
    fn a_parameter_file_and_settings_are_written_in() {
        let dir = std::env::temp_dir().join(format!("ema-export-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("stiff.toml"), "[prsm]\ncontact_stiffness = 2e8\n").unwrap();
        let text = r#"name = "pair"
[sets."left side"]
file = "stiff.toml"
[[part]]
name = "surface"
type = "mass"
mass = { key = "structure.surface_mass", scale = 1.5 }
[[part]]
name = "left"
type = "drive_chain"
parameters = "left side"
surface = "surface"
[[part]]
name = "right"
type = "drive_chain"
surface = "surface"
[[part]]
name = "aero"
type = "aerodynamic_load"
node = "surface"
"#;
        let path = dir.join("pair.toml");
        std::fs::write(&path, text).unwrap();
        let file = ModelFile::load(&path).unwrap();
        let mut sets = file.parameters().clone();
        sets.apply_setting("right.prsm.clearance=5e-5").unwrap();
        let alone = file.self_contained(&sets).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let read = ModelFile::parse(alone.text(), None).unwrap();
        assert_eq!(
            read.parameters().number("right.prsm.clearance").unwrap(),
            5e-5
        );
        assert_eq!(
            read.parameters()
                .number("left side.prsm.contact_stiffness")
                .unwrap(),
            2e8
        );
        assert_eq!(
            format!("{:?}", read.design().model().unwrap()),
            format!("{:?}", file.design().with_parameters(sets).model().unwrap())
        );
    }

    #[test]
    fn sets_of_other_scopes_are_refused() {
        let file = ModelFile::load(&models().join("redundant_pair.toml")).unwrap();
        let error = file
            .self_contained(&ParameterSets::single(Default::default()))
            .unwrap_err();
        assert!(
            error.to_string().contains("the sets of the model file"),
            "{error}"
        );
    }
}
