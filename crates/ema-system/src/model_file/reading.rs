//! A model file's tables read: a parameter set with its section settings, and a part by its
//! type with its keys, each error located at its key.

use super::document::{Place, Source, Table, toml_literal};
use super::parts::{Block, ChainBlocks, PART_TYPES, PartKind, PartSpec, Setting, Value};
use crate::design::ChainKind;
use crate::error::{EmaError, SECTIONS};
use crate::parameters::EmaParameters;
use std::path::{Path, PathBuf};

/// Refuses a set name that would read as a section of a key (`prsm.clearance`).
pub(super) fn check_set_name(
    source: &Source<'_>,
    place: &Place,
    name: &str,
) -> Result<(), EmaError> {
    if SECTIONS.contains(&name) || name.contains('.') || name.is_empty() {
        return Err(source.refuse(
            place,
            name,
            format!(
                "a name without `.` that is not a parameter section ({}): scoped keys \
                 (`NAME.prsm.clearance`) would be ambiguous",
                SECTIONS.join(", ")
            ),
        ));
    }
    Ok(())
}

/// A parameter set: `start`, then the parameter file `file` (relative to `base`), then the
/// sections' keys, with names and types checked key by key and the ranges once at the end.
pub(super) fn read_set(
    source: &Source<'_>,
    table: &Table<'_, '_>,
    scope: &str,
    start: EmaParameters,
    base: Option<&Path>,
) -> Result<EmaParameters, EmaError> {
    let mut allowed: Vec<&str> = vec!["file", "from"];
    allowed.extend(SECTIONS);
    table.only(source, &allowed, "a parameter set")?;
    let mut parameters = start;
    if let Some(file) = table.string(source, "file")? {
        let path = base.map_or_else(|| PathBuf::from(file), |b| b.join(file));
        parameters
            .merge_toml_file(&path)
            .map_err(|e| source.at(&table.place_of("file"), e.scoped(scope)))?;
    }
    let settings = section_settings(source, table, &SECTIONS)?;
    super::settings::apply_settings(source, &table.place, &settings, scope, parameters)
}

/// The fields of the sections `sections` of `table` (`[…prsm] clearance = 5e-5`), each as a
/// setting with its place.
pub(super) fn section_settings(
    source: &Source<'_>,
    table: &Table<'_, '_>,
    sections: &[&str],
) -> Result<Vec<Setting>, EmaError> {
    let mut settings = Vec::new();
    for section in sections {
        let Some(fields) = table.table(source, section)? else {
            continue;
        };
        for (field, item) in fields.entries() {
            settings.push(Setting {
                setting: format!("{section}.{field}={}", toml_literal(item.value, source)?),
                place: fields.place_of(field),
                key: format!("{section}.{field}"),
            });
        }
    }
    Ok(settings)
}

/// One `[[part]]` table.
pub(super) fn read_part(source: &Source<'_>, table: &Table<'_, '_>) -> Result<PartSpec, EmaError> {
    let types: Vec<&str> = PART_TYPES.iter().map(|(t, _)| *t).collect();
    let Some(kind) = table.string(source, "type")? else {
        return Err(source.refuse(
            &table.place,
            "a part without `type`",
            format!("a part with a `type`: {}", types.join(", ")),
        ));
    };
    let Some((_, keys)) = PART_TYPES.iter().find(|(t, _)| *t == kind) else {
        let suggestion = crate::error::nearest(kind, types.iter().copied())
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        return Err(source.refuse(
            &table.place_of("type"),
            kind,
            format!("a part type: {}{suggestion}", types.join(", ")),
        ));
    };
    table.only(source, keys, &format!("a `{kind}` part"))?;
    let Some(name) = table.string(source, "name")? else {
        return Err(source.refuse(
            &table.place,
            "a part without `name`",
            "a part with a `name`".into(),
        ));
    };
    let text = |key: &str, default: &str| -> Result<String, EmaError> {
        Ok(table.string(source, key)?.unwrap_or(default).to_owned())
    };
    let required = |key: &str, what: &str| -> Result<String, EmaError> {
        match table.string(source, key)? {
            Some(value) => Ok(value.to_owned()),
            None => Err(source.refuse(
                &table.place,
                &format!("a `{kind}` without `{key}`"),
                format!("a `{kind}` with `{key}` ({what})"),
            )),
        }
    };
    let value = |key: &str, default: Option<Value>| -> Result<Value, EmaError> {
        match (super::parts::read_value(source, table, key)?, default) {
            (Some(value), _) | (None, Some(value)) => Ok(value),
            (None, None) => Err(source.refuse(
                &table.place,
                &format!("a `{kind}` without `{key}`"),
                format!("a `{kind}` with `{key}` (a number or a parameter key)"),
            )),
        }
    };
    let key = |key: &str| Value::Key {
        key: key.to_owned(),
        set: None,
        scale: 1.0,
    };
    let chain_kind = || -> Result<ChainKind, EmaError> {
        match table.string(source, "kind")?.unwrap_or("geared") {
            "geared" => Ok(ChainKind::Geared),
            "direct" => Ok(ChainKind::DirectDrive),
            other => Err(source.refuse(
                &table.place_of("kind"),
                other,
                "`geared` (motor, gear, screw) or `direct` (the motor on the screw)".into(),
            )),
        }
    };
    let chain = |blocks: Option<ChainBlocks>| -> Result<PartKind, EmaError> {
        Ok(PartKind::DriveChain {
            // A chain of blocks takes its screw drive's kind when its blocks are linked.
            kind: if blocks.is_some() {
                ChainKind::Geared
            } else {
                chain_kind()?
            },
            blocks,
            set: text("parameters", name)?,
            surface: table.string(source, "surface")?.map(str::to_owned),
            command: text("command", "position_command")?,
            command_rate: text("command_rate", "command_rate")?,
        })
    };
    let block = |block: Block| -> Result<PartKind, EmaError> {
        Ok(PartKind::Block {
            block,
            chain: required("chain", "the name of the chain it is a block of")?,
            motor: match block.motor_key() {
                Some(key) => table.string(source, key)?.map(str::to_owned),
                None => None,
            },
        })
    };
    let mut settings = Vec::new();
    let kind = match kind {
        "drive_chain" => chain(None)?,
        "chain" => chain(Some(ChainBlocks::default()))?,
        "motor" | "controller" | "screw_drive" => {
            let read = match kind {
                "motor" => Block::Motor,
                "controller" => Block::Controller,
                _ => Block::ScrewDrive {
                    kind: chain_kind()?,
                },
            };
            if read
                == (Block::ScrewDrive {
                    kind: ChainKind::DirectDrive,
                })
                && table.get("gear").is_some()
            {
                return Err(source.refuse(
                    &table.place_of("gear"),
                    "a `gear` section",
                    "none for a direct drive (`kind = \"direct\"`): it has no gear, and \
                     reads no `gear` parameter"
                        .into(),
                ));
            }
            settings = section_settings(source, table, read.sections())?;
            block(read)?
        }
        "mass" => PartKind::Mass {
            mass: value("mass", None)?,
        },
        "spring_damper" => PartKind::SpringDamper {
            from: required("from", "the upstream node")?,
            to: required("to", "the downstream node, or `ground`")?,
            stiffness: value("stiffness", None)?,
            damping: value("damping", Some(Value::Number(0.0)))?,
        },
        _ => PartKind::AerodynamicLoad {
            node: required("node", "the node it loads")?,
            stiffness: value("stiffness", Some(key("structure.aero_stiffness")))?,
            constant_force: value("constant_force", Some(key("load.external_force")))?,
            input: text("input", "external_force")?,
        },
    };
    let keys = table
        .entries()
        .into_iter()
        .map(|(k, _)| (k.to_owned(), table.place_of(k)))
        .collect();
    Ok(PartSpec {
        name: name.to_owned(),
        kind,
        place: table.place.clone(),
        keys,
        settings,
    })
}
