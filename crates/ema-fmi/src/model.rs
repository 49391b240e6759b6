//! What an FMU is of: a design with the parameter sets that are its start values, and the
//! resource file it travels with. The reference (`ema fmu`) and any model file
//! (`ema fmu --model FILE`) are the same kind of thing to the rest of the crate: its
//! variables come from the design's model and its [`ParameterSets::keys`], its instances
//! build and integrate the design; only the resource file, the identifying strings and the
//! inputs' descriptions differ.
//!
//! Contract: [`FmuModel::reference`] is today's FMU (`resources/parameters.toml`, the
//! reference's token); [`FmuModel::from_file`] ships a model file as one self-contained
//! document (`resources/model.toml`, [`ModelFile::self_contained`]) under a token made from
//! that document, so that a description and resources of different FMUs are refused at
//! instantiation; [`FmuModel::load`] reads back whichever the resource directory holds.

use crate::error::FmuError;
use ema_solver::model::Model;
use ema_solver::quantity::{self, PhysicalQuantity};
use ema_system::EmaParameters;
use ema_system::design::{Design, ParameterSets};
use ema_system::model_file::{ModelFile, PartKind};
use std::path::Path;

/// The parameter file the reference's FMU carries in its `resources/` folder.
pub const PARAMETER_FILE: &str = "parameters.toml";

/// The self-contained model file a model's FMU carries in its `resources/` folder.
pub const MODEL_FILE: &str = "model.toml";

/// The instantiation token of the reference's FMU.
pub const REFERENCE_TOKEN: &str = "{6d1c0f5e-ema-fmi-3-0-reference-actuator}";

/// The start of a model's token; the rest is a digest of its `resources/model.toml`.
const MODEL_TOKEN_PREFIX: &str = "{ema-fmi-3-0-model-";

/// The physical quantity of an input, which gives its unit and the range it accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// A rod-position command, m.
    Length,
    /// A command's slope, m/s.
    Velocity,
    /// An external force, N.
    Force,
}

impl InputKind {
    /// Its SI unit: its quantity's.
    pub fn unit(self) -> &'static str {
        match self {
            InputKind::Length => quantity::Length::UNIT.name,
            InputKind::Velocity => quantity::Velocity::UNIT.name,
            InputKind::Force => <ema_solver::ports::Force>::UNIT.name,
        }
    }
}

/// An input of the model description: what it is and what it says.
#[derive(Debug, Clone, PartialEq)]
pub struct InputInfo {
    /// Its quantity.
    pub kind: InputKind,
    /// Its description.
    pub description: String,
}

/// Where a model comes from.
#[derive(Debug, Clone)]
enum Origin {
    /// The reference EMA on one parameter set.
    Reference,
    /// A model file, self-contained (its text is what the FMU ships).
    File(ModelFile),
}

/// A design and what the FMU of it is called and carries (see the module documentation).
#[derive(Debug, Clone)]
pub struct FmuModel {
    origin: Origin,
    design: Design,
}

impl FmuModel {
    /// The reference EMA with `parameters` as the start values: today's FMU.
    pub fn reference(parameters: &EmaParameters) -> Self {
        Self {
            origin: Origin::Reference,
            design: Design::reference(parameters),
        }
    }

    /// The model of `file` with `sets` (its own scopes) as the start values, as the one
    /// self-contained document the FMU ships.
    ///
    /// # Errors
    /// As [`ModelFile::self_contained`].
    pub fn from_file(file: &ModelFile, sets: &ParameterSets) -> Result<Self, FmuError> {
        Ok(Self::of_file(file.self_contained(sets)?))
    }

    fn of_file(file: ModelFile) -> Self {
        Self {
            design: file.design(),
            origin: Origin::File(file),
        }
    }

    /// The model the FMU's resource directory holds: `model.toml` for a model's FMU,
    /// `parameters.toml` for the reference's (exactly one of them).
    ///
    /// # Errors
    /// [`FmuError::MissingResources`] without a directory; [`FmuError::AmbiguousResources`]
    /// if it holds both; [`FmuError::Model`] if the file is missing, unreadable (not a
    /// regular file, over the size limit) or refused: the defaults are never taken in its
    /// place.
    pub fn load(resource_directory: Option<&Path>) -> Result<Self, FmuError> {
        let directory = resource_directory.ok_or(FmuError::MissingResources)?;
        let model = directory.join(MODEL_FILE);
        let parameters = directory.join(PARAMETER_FILE);
        // `symlink_metadata`: a dangling link or a FIFO is there, and refused by the reader.
        let present = |path: &Path| path.symlink_metadata().is_ok();
        match (present(&model), present(&parameters)) {
            (true, true) => Err(FmuError::AmbiguousResources {
                directory: directory.display().to_string(),
            }),
            (true, false) => Ok(Self::of_file(ModelFile::load(&model)?)),
            (false, _) => {
                let no_settings: [&str; 0] = [];
                let start = EmaParameters::from_layers(Some(&parameters), &no_settings)?;
                Ok(Self::reference(&start))
            }
        }
    }

    /// The design, on the start values.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// The start values.
    pub fn parameters(&self) -> &ParameterSets {
        self.design.parameters()
    }

    /// The model file, for a model's FMU.
    pub fn file(&self) -> Option<&ModelFile> {
        match &self.origin {
            Origin::Reference => None,
            Origin::File(file) => Some(file),
        }
    }

    /// The model description's `modelName`.
    pub fn model_name(&self) -> &str {
        match &self.origin {
            Origin::Reference => "ema",
            Origin::File(file) => file.name(),
        }
    }

    /// The model description's `description` of `model` (this design's, built).
    pub fn description(&self, model: &Model) -> String {
        match &self.origin {
            Origin::Reference => format!(
                "Aircraft electro-mechanical actuator with a planetary roller screw: motor, \
                 cascade controller, gear, roller screw with friction and clearance, structure \
                 and aerodynamic load ({} states)",
                model.state_count()
            ),
            Origin::File(file) => {
                let chains: Vec<String> = file
                    .parts()
                    .iter()
                    .filter(|p| matches!(p.kind, PartKind::DriveChain { .. }))
                    .map(|p| chain_label(&p.name))
                    .collect();
                format!(
                    "Electro-mechanical actuator model `{}` from a model file: {} drive \
                     chain{} ({}), {} parts, {} states",
                    file.name(),
                    chains.len(),
                    if chains.len() == 1 { "" } else { "s" },
                    chains.join(", "),
                    file.parts().len(),
                    model.state_count()
                )
            }
        }
    }

    /// The instantiation token: the reference's, or one made from the shipped document.
    pub fn instantiation_token(&self) -> String {
        match &self.origin {
            Origin::Reference => REFERENCE_TOKEN.to_owned(),
            Origin::File(file) => {
                format!(
                    "{MODEL_TOKEN_PREFIX}{:016x}}}",
                    digest(file.text().as_bytes())
                )
            }
        }
    }

    /// The files of the FMU's `resources/` folder, by name, with their text.
    ///
    /// # Errors
    /// The parameter set cannot be written (it always can).
    pub fn resources(&self) -> Result<Vec<(&'static str, String)>, FmuError> {
        Ok(match &self.origin {
            Origin::Reference => vec![(
                PARAMETER_FILE,
                self.parameters().get("")?.to_commented_toml()?,
            )],
            Origin::File(file) => vec![(MODEL_FILE, file.text().to_owned())],
        })
    }

    /// What each input of `model` is, in the model's order.
    ///
    /// # Errors
    /// [`FmuError::OutOfRange`] for an input no part reads as a quantity the FMU knows.
    pub fn inputs(&self, model: &Model) -> Result<Vec<InputInfo>, FmuError> {
        let readers = match &self.origin {
            Origin::Reference => Vec::new(),
            Origin::File(file) => readers(file),
        };
        model
            .input_names()
            .iter()
            .zip(model.input_units())
            .map(|(name, &declared)| {
                let input = match &self.origin {
                    Origin::Reference => reference_input(name),
                    Origin::File(_) => file_input(name, &readers),
                }?;
                // The parts that read it and the model that declared it must agree on what it
                // is, or its range and its unit would be of different quantities.
                if input.kind.unit() == declared.name {
                    Ok(input)
                } else {
                    Err(FmuError::OutOfRange {
                        name: name.clone(),
                        value: format!("an input declared in {}", declared.name),
                        allowed: format!(
                            "an input in {}, as the parts that read it read it",
                            input.kind.unit()
                        ),
                    })
                }
            })
            .collect()
    }
}

/// A chain's name as the description gives it.
fn chain_label(name: &str) -> String {
    if name.is_empty() {
        "one at the top level".to_owned()
    } else {
        format!("`{name}`")
    }
}

/// The reference's three inputs, described as today's FMU describes them.
fn reference_input(name: &str) -> Result<InputInfo, FmuError> {
    let (kind, description) = match name {
        "position_command" => (
            InputKind::Length,
            "Rod-position command (positive: rod extension)",
        ),
        "command_rate" => (
            InputKind::Velocity,
            "Slope of the position command, read by the velocity feed-forward only \
             (controller.velocity_feedforward); 0 unless the host gives it",
        ),
        "external_force" => (
            InputKind::Force,
            "External hinge force at the rod, added to load.external_force \
             (positive resists extension)",
        ),
        other => return Err(unknown_input(other)),
    };
    Ok(InputInfo {
        kind,
        description: description.into(),
    })
}

fn unknown_input(name: &str) -> FmuError {
    FmuError::OutOfRange {
        name: name.to_owned(),
        value: "an input".into(),
        allowed: "an input read by a drive chain (a command or its slope) or by an \
                  aerodynamic load (an external force): the FMU gives each its unit and range"
            .into(),
    }
}

/// Who reads an input: the part and what it reads it as.
#[derive(Debug)]
struct Reader {
    input: String,
    kind: InputKind,
    part: String,
    /// The node an aerodynamic load acts on.
    node: Option<String>,
}

/// Every input a part of `file` reads, in part order.
fn readers(file: &ModelFile) -> Vec<Reader> {
    let mut readers = Vec::new();
    for part in file.parts() {
        // Every part type is named, so that a new one that reads an input cannot be missed.
        match &part.kind {
            PartKind::DriveChain {
                command,
                command_rate,
                ..
            } => {
                for (input, kind) in [
                    (command, InputKind::Length),
                    (command_rate, InputKind::Velocity),
                ] {
                    readers.push(Reader {
                        input: input.clone(),
                        kind,
                        part: part.name.clone(),
                        node: None,
                    });
                }
            }
            PartKind::AerodynamicLoad { node, input, .. } => readers.push(Reader {
                input: input.clone(),
                kind: InputKind::Force,
                part: part.name.clone(),
                node: Some(node.clone()),
            }),
            PartKind::Mass { .. } | PartKind::SpringDamper { .. } | PartKind::Block { .. } => {}
        }
    }
    readers
}

/// A model file's input, described from the parts that read it.
fn file_input(name: &str, readers: &[Reader]) -> Result<InputInfo, FmuError> {
    let reading: Vec<&Reader> = readers.iter().filter(|r| r.input == name).collect();
    let Some(first) = reading.first() else {
        return Err(unknown_input(name));
    };
    let chains = || {
        let names: Vec<String> = reading.iter().map(|r| chain_label(&r.part)).collect();
        if names.len() == 1 {
            format!("the drive chain {}", names.join(""))
        } else {
            format!("the drive chains {}", names.join(", "))
        }
    };
    let description = match first.kind {
        InputKind::Length => {
            format!(
                "Rod-position command of {} (positive: rod extension)",
                chains()
            )
        }
        InputKind::Velocity => format!(
            "Slope of the position command of {}, read by the velocity feed-forward only \
             (controller.velocity_feedforward); 0 unless the host gives it",
            chains()
        ),
        InputKind::Force => {
            let loads: Vec<String> = reading
                .iter()
                .map(|r| {
                    format!(
                        "the aerodynamic load `{}` on `{}`",
                        r.part,
                        r.node.as_deref().unwrap_or_default()
                    )
                })
                .collect();
            format!(
                "External force through {}, added to its constant force (positive resists \
                 extension)",
                loads.join(" and ")
            )
        }
    };
    Ok(InputInfo {
        kind: first.kind,
        description,
    })
}

/// FNV-1a, 64 bits: a digest of the shipped document for the token (not a security
/// measure: it tells apart the descriptions and resources of different FMUs).
fn digest(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_is_today_s_token_and_file() {
        let model = FmuModel::reference(&EmaParameters::default());
        assert_eq!(model.instantiation_token(), REFERENCE_TOKEN);
        let resources = model.resources().unwrap();
        assert_eq!(resources.len(), 1);
        assert_eq!(resources[0].0, PARAMETER_FILE);
        assert_eq!(
            resources[0].1,
            EmaParameters::default().to_commented_toml().unwrap()
        );
    }
}
