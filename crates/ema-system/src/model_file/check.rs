//! The parts checked together, in declaration order: names, nodes and parameter sets.

use super::document::Source;
use super::nodes::{GROUND, node_names};
use super::parts::{PartKind, PartSpec, Value};
use super::reading::check_set_name;
use crate::design::ParameterSets;
use crate::error::EmaError;
use std::collections::HashMap;

/// Names, nodes and sets, checked in declaration order: a node is used after the part that
/// declares it.
pub(super) fn check_parts(
    source: &Source<'_>,
    parts: &[PartSpec],
    sets: &ParameterSets,
) -> Result<(), EmaError> {
    let mut names: HashMap<&str, &PartSpec> = HashMap::new();
    let mut nodes: Vec<String> = vec![GROUND.to_owned()];
    let declared_later = |node: &str, at: usize| {
        parts[at + 1..]
            .iter()
            .any(|p| node_names(p).iter().any(|n| n == node))
    };
    for (at, part) in parts.iter().enumerate() {
        if let Some(first) = names.insert(part.name.as_str(), part) {
            let (line, _) = crate::input::line_column(source.text, first.place.span.start);
            return Err(source.refuse(
                part.place_of("name"),
                &part.name,
                format!(
                    "a name no other part has: line {line} declares `{}` already",
                    part.name
                ),
            ));
        }
        let is_chain = matches!(part.kind, PartKind::DriveChain { .. });
        let (scope, _) = part.scope_and_instance();
        if !scope.is_empty() {
            let previous = at.checked_sub(1).map(|p| &parts[p]);
            let follows =
                previous.is_some_and(|p| p.name == scope || p.scope_and_instance().0 == scope);
            let chain = parts[..at]
                .iter()
                .any(|p| p.name == scope && matches!(p.kind, PartKind::DriveChain { .. }));
            if is_chain || !chain || !follows {
                return Err(source.refuse(
                    part.place_of("name"),
                    &part.name,
                    format!(
                        "a name in a chain's scope (`CHAIN.NAME`) only for a part that is not a \
                         chain and follows its chain `{scope}` or another part of its scope \
                         directly (they are declared in the chain's scope, with it)"
                    ),
                ));
            }
        }
        if part.name.is_empty() && !is_chain {
            return Err(source.refuse(
                part.place_of("name"),
                "",
                "a non-empty name (only a drive chain may be named `\"\"`: the top level, as the \
                 reference's names are)"
                    .into(),
            ));
        }
        if is_chain && !part.name.is_empty() {
            check_set_name(source, part.place_of("name"), &part.name)?;
        }
        let connect = |key: &str, node: &str| -> Result<(), EmaError> {
            if nodes.iter().any(|n| n == node) {
                return Ok(());
            }
            let allowed = if declared_later(node, at) {
                format!(
                    "a node declared above this part: `{node}` is declared further down; move its part up"
                )
            } else {
                let suggestion = crate::error::nearest(node, nodes.iter().map(String::as_str))
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                format!("a node of the model: {}{suggestion}", nodes.join(", "))
            };
            Err(source.refuse(part.place_of(key), node, allowed))
        };
        match &part.kind {
            PartKind::DriveChain { surface, .. } => {
                if let Some(surface) = surface {
                    connect("surface", surface)?;
                }
            }
            PartKind::SpringDamper { from, to, .. } => {
                connect("from", from)?;
                connect("to", to)?;
                if from == to {
                    return Err(source.refuse(
                        part.place_of("to"),
                        to,
                        "a node other than `from`: a spring between a node and itself does nothing"
                            .into(),
                    ));
                }
            }
            PartKind::AerodynamicLoad { node, .. } => connect("node", node)?,
            PartKind::Mass { .. } | PartKind::Block { .. } => {}
        }
        for (key, value) in values(part) {
            if let Some(set) = value.set()
                && sets.get(set).is_err()
            {
                return Err(source.refuse(
                    part.place_of(key),
                    set,
                    format!("a parameter set of the file: {}", listed(sets.scopes())),
                ));
            }
        }
        nodes.extend(node_names(part));
    }
    Ok(())
}

/// A part's values, by key.
pub(super) fn values(part: &PartSpec) -> Vec<(&'static str, &Value)> {
    match &part.kind {
        PartKind::Mass { mass } => vec![("mass", mass)],
        PartKind::SpringDamper {
            stiffness, damping, ..
        } => vec![("stiffness", stiffness), ("damping", damping)],
        PartKind::AerodynamicLoad {
            stiffness,
            constant_force,
            ..
        } => vec![("stiffness", stiffness), ("constant_force", constant_force)],
        PartKind::DriveChain { .. } | PartKind::Block { .. } => Vec::new(),
    }
}

pub(super) fn listed<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names
        .map(|s| {
            if s.is_empty() {
                "`\"\"` (the shared set)".to_owned()
            } else {
                format!("`{s}`")
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}
