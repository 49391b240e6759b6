//! The part types a model file declares, their keys, and the values they take: a number, or a
//! key of a parameter set (scaled), so that sweeps and tolerances of that key act on the part.

use super::document::{Place, Source, Table, describe, number};

use crate::design::ChainKind;
use crate::error::EmaError;
use crate::parameters::EmaParameters;

/// The key of a set that is not a stored parameter but derived from two: the surface's
/// translational mass `structure.surface_inertia / structure.surface_arm²`, kg.
pub const SURFACE_MASS_KEY: &str = "structure.surface_mass";

/// Every part type, with its keys (`name` and `type` first), in the order docs/models.md
/// gives them. A block's keys end with the parameter sections it reads, each a table of
/// overrides of its chain's set.
pub const PART_TYPES: [(&str, &[&str]); 8] = [
    (
        "drive_chain",
        &[
            "name",
            "type",
            "kind",
            "parameters",
            "surface",
            "command",
            "command_rate",
        ],
    ),
    ("mass", &["name", "type", "mass"]),
    (
        "spring_damper",
        &["name", "type", "from", "to", "stiffness", "damping"],
    ),
    (
        "aerodynamic_load",
        &[
            "name",
            "type",
            "node",
            "stiffness",
            "constant_force",
            "input",
        ],
    ),
    (
        "chain",
        &[
            "name",
            "type",
            "parameters",
            "surface",
            "command",
            "command_rate",
        ],
    ),
    ("motor", &["name", "type", "chain", "motor", "thermal"]),
    (
        "controller",
        &["name", "type", "chain", "drives", "controller"],
    ),
    (
        "screw_drive",
        &["name", "type", "chain", "driven_by", "kind", "gear", "prsm"],
    ),
];

/// A block of a drive chain declared apart: one of the components the chain is made of, with
/// the sections of the chain's parameter set it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Block {
    /// The motor ([`ema_motor::Motor`]) and its winding's condition: `motor`, `thermal`.
    Motor,
    /// The cascade controller ([`ema_control::CascadeController`]: its position sensing and
    /// its loops, two parts that share its signals): `controller`.
    Controller,
    /// The screw drive ([`ema_prsm::ScrewDrive`]: the gear, the roller screw, its friction
    /// and the clearance contact, one part): `gear`, `prsm`.
    ScrewDrive {
        /// Geared, or direct (no gear: the chain is a direct drive).
        kind: ChainKind,
    },
}

impl Block {
    /// Its part type (`screw_drive`).
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Motor => "motor",
            Self::Controller => "controller",
            Self::ScrewDrive { .. } => "screw_drive",
        }
    }

    /// The key that names the motor it is wired to (`drives`, `driven_by`; none for a motor).
    pub fn motor_key(&self) -> Option<&'static str> {
        match self {
            Self::Motor => None,
            Self::Controller => Some("drives"),
            Self::ScrewDrive { .. } => Some("driven_by"),
        }
    }

    /// The sections of its chain's set it reads (a direct drive reads no `gear`).
    pub fn sections(&self) -> &'static [&'static str] {
        match self {
            Self::Motor => &["motor", "thermal"],
            Self::Controller => &["controller"],
            Self::ScrewDrive {
                kind: ChainKind::Geared,
            } => &["gear", "prsm"],
            Self::ScrewDrive {
                kind: ChainKind::DirectDrive,
            } => &["prsm"],
        }
    }
}

/// The blocks a chain of type `chain` is assembled from, by part name.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ChainBlocks {
    /// Its motor.
    pub motor: String,
    /// Its controller.
    pub controller: String,
    /// Its screw drive.
    pub screw_drive: String,
}

/// One parameter a part sets in a set (`prsm.clearance=5e-5`), where the file sets it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Setting {
    /// `SECTION.FIELD=VALUE`.
    pub(crate) setting: String,
    /// Where the field is.
    pub(crate) place: Place,
    /// `SECTION.FIELD`.
    pub(crate) key: String,
}

/// A number a part takes: given, or a key of a parameter set times a factor.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number, in the part's SI unit.
    Number(f64),
    /// `scale ×` the number `key` of the set `set` (`None`: the part's own set, the shared
    /// one for a part outside a chain).
    Key {
        /// A key of [`EmaParameters`] (`structure.aero_stiffness`) or [`SURFACE_MASS_KEY`].
        key: String,
        /// The set it is read from.
        set: Option<String>,
        /// The factor on it.
        scale: f64,
    },
}

impl Value {
    /// The value given the parameter sets (`set_of` finds a set by name).
    pub(crate) fn resolve<'p>(
        &self,
        own_set: &str,
        set_of: impl Fn(&str) -> Result<&'p EmaParameters, EmaError>,
    ) -> Result<f64, EmaError> {
        match self {
            Self::Number(value) => Ok(*value),
            Self::Key { key, set, scale } => {
                let parameters = set_of(set.as_deref().unwrap_or(own_set))?;
                let value = if key == SURFACE_MASS_KEY {
                    parameters.structure.surface_mass()
                } else {
                    parameters.number(key)?
                };
                Ok(scale * value)
            }
        }
    }

    /// The parameter key a constructor's errors should name: the set's key when the value
    /// comes from one, else the part's (`bracket.mass`).
    pub(crate) fn error_key(&self, part: &str, field: &str) -> String {
        match self {
            Self::Number(_) => format!("{part}.{field}"),
            Self::Key { key, .. } => key.clone(),
        }
    }

    /// Whether it is the part's own set's number `key`, unscaled: a parameter the part reads
    /// as it stands, which a dual-number pass may differentiate by.
    pub(crate) fn is_own_parameter(&self, key: &str) -> bool {
        matches!(self, Self::Key { key: k, set: None, scale } if k == key && *scale == 1.0)
    }

    /// The set it names, if any.
    pub(crate) fn set(&self) -> Option<&str> {
        match self {
            Self::Key { set, .. } => set.as_deref(),
            Self::Number(_) => None,
        }
    }
}

/// One part of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct PartSpec {
    /// Its full name (`left`, `inboard.aero`; `""` for a chain at the top level).
    pub name: String,
    /// What it is.
    pub kind: PartKind,
    /// Where it is declared (its table).
    pub(crate) place: Place,
    /// Where each of its keys is, by key.
    pub(crate) keys: Vec<(String, Place)>,
    /// The parameters a block sets in its chain's set (its sections' tables).
    pub(crate) settings: Vec<Setting>,
}

impl PartSpec {
    /// The place of its key `key` (its table's when absent).
    pub(crate) fn place_of(&self, key: &str) -> &Place {
        self.keys
            .iter()
            .find(|(k, _)| k == key)
            .map_or(&self.place, |(_, p)| p)
    }

    /// Its scope and instance name (`inboard.aero` → (`inboard`, `aero`)).
    pub(crate) fn scope_and_instance(&self) -> (&str, &str) {
        self.name.rsplit_once('.').unwrap_or(("", &self.name))
    }
}

/// The part types.
#[derive(Debug, Clone, PartialEq)]
pub enum PartKind {
    /// A drive chain (`crate::chain::DriveChain`) declared in the scope of its name: whole
    /// (`drive_chain`) or assembled from its blocks (`chain`).
    DriveChain {
        /// Geared or direct (for a chain of blocks, its screw drive's).
        kind: ChainKind,
        /// The blocks it is assembled from; `None`: declared whole.
        blocks: Option<ChainBlocks>,
        /// Its parameter set.
        set: String,
        /// The node it drives; `None`: it declares its own surface (`<name>.surface`).
        surface: Option<String>,
        /// The input of its position command, m.
        command: String,
        /// The input of the command's slope, m/s.
        command_rate: String,
    },
    /// A mass, whose node has its name.
    Mass {
        /// Its mass, kg.
        mass: Value,
    },
    /// A spring–damper between two nodes (`ground` for the airframe).
    SpringDamper {
        /// The upstream node.
        from: String,
        /// The downstream node.
        to: String,
        /// N/m.
        stiffness: Value,
        /// N·s/m.
        damping: Value,
    },
    /// An aerodynamic load on a node.
    AerodynamicLoad {
        /// The node it loads.
        node: String,
        /// N/m.
        stiffness: Value,
        /// A constant external force, N.
        constant_force: Value,
        /// The input of the external force, N.
        input: String,
    },
    /// A block of a chain of type `chain`, declared by its chain.
    Block {
        /// Which block.
        block: Block,
        /// The chain it is a block of (`""`: the chain at the top level).
        chain: String,
        /// The motor it is wired to, if the file names it: the one a controller drives
        /// (`drives`), the one a screw drive is driven by (`driven_by`).
        motor: Option<String>,
    },
}

/// Reads a value: a number, a key (`"structure.aero_stiffness"`), or a table `{ key = …,
/// scale = …, set = … }`. `None` when absent.
pub(crate) fn read_value(
    source: &Source<'_>,
    table: &Table<'_, '_>,
    field: &str,
) -> Result<Option<Value>, EmaError> {
    let Some(item) = table.get(field) else {
        return Ok(None);
    };
    let place = table.place_of(field);
    let allowed = || {
        format!(
            "a number, a parameter key (`\"structure.aero_stiffness\"`, `\"{SURFACE_MASS_KEY}\"`) \
             or a table `{{ key = \"…\", scale = 0.5, set = \"left\" }}`"
        )
    };
    let value = item.value.get_ref();
    if let Some(n) = number(value) {
        if !n.is_finite() {
            return Err(source.refuse(&place, &describe(value), "a finite number".into()));
        }
        return Ok(Some(Value::Number(n)));
    }
    match value {
        toml::de::DeValue::String(key) => {
            check_key(source, &place, key)?;
            Ok(Some(Value::Key {
                key: key.to_string(),
                set: None,
                scale: 1.0,
            }))
        }
        toml::de::DeValue::Table(inner) => {
            let inner = Table {
                table: inner,
                place: place.clone(),
            };
            inner.only(source, &["key", "scale", "set"], "a parameter value")?;
            let Some(key) = inner.string(source, "key")? else {
                return Err(source.refuse(&place, "a table without `key`", allowed()));
            };
            check_key(source, &inner.place_of("key"), key)?;
            let scale = match inner.get("scale") {
                Some(item) => match number(item.value.get_ref()) {
                    Some(s) if s.is_finite() => s,
                    _ => {
                        return Err(source.refuse(
                            &inner.place_of("scale"),
                            &describe(item.value.get_ref()),
                            "a finite number".into(),
                        ));
                    }
                },
                None => 1.0,
            };
            Ok(Some(Value::Key {
                key: key.to_owned(),
                set: inner.string(source, "set")?.map(str::to_owned),
                scale,
            }))
        }
        other => Err(source.refuse(&place, &describe(other), allowed())),
    }
}

/// Refuses a key that is no number of a parameter set, offering the nearest.
fn check_key(source: &Source<'_>, place: &Place, key: &str) -> Result<(), EmaError> {
    let defaults = EmaParameters::default();
    if key == SURFACE_MASS_KEY || defaults.number(key).is_ok() {
        return Ok(());
    }
    let mut keys = EmaParameters::keys();
    keys.push(SURFACE_MASS_KEY.to_owned());
    let suggestion = crate::error::nearest(key, keys.iter().map(String::as_str))
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default();
    Err(source.refuse(
        place,
        key,
        format!(
            "a numeric parameter key (as `ema params` prints them, e.g. `structure.aero_stiffness`) \
             or `{SURFACE_MASS_KEY}`{suggestion}"
        ),
    ))
}
