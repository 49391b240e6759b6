//! Models as data: a TOML file that declares any actuator, read by every front end.
//!
//! Contract: [`ModelFile::parse`] (or [`ModelFile::load`]) reads a document of parameter sets
//! (`[parameters]`, `[sets.NAME]`), parts by type under instance names (`[[part]]`:
//! `drive_chain`, `mass`, `spring_damper`, `aerodynamic_load`, and a `chain` declared from its
//! `motor`, `controller` and `screw_drive` blocks) connected at nodes by name, and aliases
//! (`[aliases]`); every name, type, key, value and connection is checked, and the
//! model is built once, so that each error is refused before anything runs, located
//! ([`EmaError::ModelFile`](crate::EmaError::ModelFile): the file, line, column and key, with
//! what is allowed and the nearest name). [`ModelFile::design`] is the
//! [`Design`](crate::design::Design) every analysis takes. The keys are documented in
//! docs/models.md; `models/` holds the reference and the examples.
//!
//! One file per concept: `file` ([`ModelFile`]: read, checked and built once), `reading` (a
//! set's and a part's tables read), `check` (the parts checked together), `nodes` (the
//! ground's and each part's nodes), `declare` (the model the parts declare), beside the
//! document's located reading (`document`), the part types (`parts`), the blocks of a chain
//! (`blocks`), the section settings (`settings`), the writer (`builder`) and the
//! self-contained export (`export`).
//!
//! ```
//! use ema_system::model_file::ModelFile;
//! let file = ModelFile::parse(r#"
//! name = "two chains"
//! [[part]]
//! name = "surface"
//! type = "mass"
//! mass = "structure.surface_mass"
//! [[part]]
//! name = "left"
//! type = "drive_chain"
//! surface = "surface"
//! [[part]]
//! name = "right"
//! type = "drive_chain"
//! surface = "surface"
//! [[part]]
//! name = "aero"
//! type = "aerodynamic_load"
//! node = "surface"
//! "#, None)?;
//! let model = file.design().model()?;
//! assert_eq!(model.state_names()[0], "surface_position");
//! assert!(model.quantity("right.transmission_force").is_ok());
//! # Ok::<(), ema_system::EmaError>(())
//! ```

mod blocks;
pub mod builder;
mod check;
mod declare;
mod document;
mod export;
mod file;
mod nodes;
mod parts;
mod reading;
mod settings;

pub use file::{MAX_MODEL_FILE_BYTES, ModelFile};
pub use nodes::GROUND;
pub use parts::{Block, ChainBlocks, PART_TYPES, PartKind, PartSpec, SURFACE_MASS_KEY, Value};

#[cfg(test)]
mod tests;
