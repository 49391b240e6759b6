//! Chains declared block by block: each block (`motor`, `controller`, `screw_drive`) names
//! the chain (`type = "chain"`) it is a block of; the chain is declared, when the model is
//! built, as a drive chain declared whole is (the same components, wired the same way, on its
//! one parameter set), so that its names, keys, faults and meters are a whole chain's. Here the
//! blocks are linked to their chains and their sections applied to their chains' sets.

use super::document::Source;
use super::parts::{Block, ChainBlocks, PartKind, PartSpec, Setting};
use crate::design::{ChainKind, ParameterSets};
use crate::error::EmaError;

/// A chain's name as messages give it.
fn chain_label(name: &str) -> String {
    if name.is_empty() {
        "`\"\"` (the chain at the top level)".to_owned()
    } else {
        format!("`{name}`")
    }
}

/// A chain's name as a refused value: `""` for the top level's.
fn shown(name: &str) -> &str {
    if name.is_empty() { "\"\"" } else { name }
}

/// Links each block to its chain (of type `chain`, declared above it): one block of each type
/// per chain, every one present, a controller's and a screw drive's motor their chain's own.
/// Gives each chain its blocks and its screw drive's kind.
pub(super) fn link(source: &Source<'_>, parts: &mut [PartSpec]) -> Result<(), EmaError> {
    let of_blocks = |p: &PartSpec| {
        matches!(
            p.kind,
            PartKind::DriveChain {
                blocks: Some(_),
                ..
            }
        )
    };
    let line = |p: &PartSpec| crate::input::line_column(source.text, p.place.span.start).0;
    // Per chain of blocks (by index): its motor, controller and screw drive (by index).
    let mut linked: Vec<(usize, [Option<usize>; 3])> = parts
        .iter()
        .enumerate()
        .filter(|(_, p)| of_blocks(p))
        .map(|(at, _)| (at, [None; 3]))
        .collect();
    for (at, part) in parts.iter().enumerate() {
        let PartKind::Block { block, chain, .. } = &part.kind else {
            continue;
        };
        let above = parts[..at]
            .iter()
            .position(|p| p.name == *chain && of_blocks(p));
        let Some(index) = above else {
            let whole = parts[..at]
                .iter()
                .any(|p| p.name == *chain && matches!(p.kind, PartKind::DriveChain { .. }));
            let later = parts[at + 1..]
                .iter()
                .any(|p| p.name == *chain && of_blocks(p));
            let names: Vec<&str> = parts[..at]
                .iter()
                .filter(|p| of_blocks(p))
                .map(|p| p.name.as_str())
                .collect();
            let allowed = if whole {
                format!(
                    "a chain declared from its blocks (`type = \"chain\"`): {} is a \
                     `drive_chain`, declared whole with its motor, controller and screw drive",
                    chain_label(chain)
                )
            } else if later {
                format!(
                    "a chain declared above its blocks: {} is declared further down; move it up",
                    chain_label(chain)
                )
            } else if names.is_empty() {
                "the name of a chain declared from its blocks (`type = \"chain\"`) above: \
                 the file declares none above this block"
                    .to_owned()
            } else {
                let suggestion = crate::error::nearest(chain, names.iter().copied())
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                format!(
                    "the name of a chain declared from its blocks (`type = \"chain\"`) above: \
                     {}{suggestion}",
                    names
                        .iter()
                        .map(|n| chain_label(n))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            return Err(source.refuse(part.place_of("chain"), shown(chain), allowed));
        };
        let slot = match block {
            Block::Motor => 0,
            Block::Controller => 1,
            Block::ScrewDrive { .. } => 2,
        };
        let Some((_, blocks)) = linked.iter_mut().find(|(c, _)| *c == index) else {
            continue;
        };
        if let Some(first) = blocks[slot] {
            return Err(source.refuse(
                part.place_of("chain"),
                shown(chain),
                format!(
                    "a chain with one {kind}: line {} declares the {kind} `{}` of the chain {} \
                     already",
                    line(&parts[first]),
                    parts[first].name,
                    chain_label(chain),
                    kind = block.type_name()
                ),
            ));
        }
        blocks[slot] = Some(at);
    }
    for (chain, blocks) in &linked {
        let missing: Vec<&str> = ["motor", "controller", "screw_drive"]
            .iter()
            .zip(blocks)
            .filter(|(_, b)| b.is_none())
            .map(|(kind, _)| *kind)
            .collect();
        if !missing.is_empty() {
            let name = &parts[*chain].name;
            return Err(source.refuse(
                parts[*chain].place_of("name"),
                name,
                format!(
                    "a chain with a motor, a controller and a screw_drive, each a part naming \
                     it (`chain = \"{name}\"`): {} has no {}",
                    chain_label(name),
                    missing.join(" and no ")
                ),
            ));
        }
    }
    for (chain, blocks) in &linked {
        let [Some(motor), Some(controller), Some(screw_drive)] = *blocks else {
            continue;
        };
        let own = &parts[motor].name;
        for wired in [controller, screw_drive] {
            let part = &parts[wired];
            let PartKind::Block {
                block,
                motor: Some(named),
                ..
            } = &part.kind
            else {
                continue;
            };
            if named == own {
                continue;
            }
            let other = parts.iter().find_map(|p| match &p.kind {
                PartKind::Block {
                    block: Block::Motor,
                    chain,
                    ..
                } if p.name == *named => Some(chain),
                _ => None,
            });
            let why = match other {
                Some(theirs) => format!(
                    "`{named}` is the motor of the chain {}",
                    chain_label(theirs)
                ),
                None => format!("`{named}` is no motor"),
            };
            return Err(source.refuse(
                part.place_of(block.motor_key().unwrap_or("name")),
                named,
                format!(
                    "the motor of its own chain {}, `{own}`: {why}",
                    chain_label(&parts[*chain].name)
                ),
            ));
        }
        let names = ChainBlocks {
            motor: own.clone(),
            controller: parts[controller].name.clone(),
            screw_drive: parts[screw_drive].name.clone(),
        };
        let drive = match parts[screw_drive].kind {
            PartKind::Block {
                block: Block::ScrewDrive { kind },
                ..
            } => kind,
            _ => ChainKind::Geared,
        };
        if let PartKind::DriveChain { kind, blocks, .. } = &mut parts[*chain].kind {
            *kind = drive;
            *blocks = Some(names);
        }
    }
    Ok(())
}

/// The sets with each chain of blocks' set overridden by its blocks' sections; refused when
/// another chain reads that set, or a set is declared `from` it (it would not see them).
pub(super) fn apply_settings(
    source: &Source<'_>,
    parts: &[PartSpec],
    mut sets: ParameterSets,
    derived: &[(&str, &str)],
) -> Result<ParameterSets, EmaError> {
    for chain in parts {
        let PartKind::DriveChain {
            set,
            blocks: Some(blocks),
            ..
        } = &chain.kind
        else {
            continue;
        };
        let settings: Vec<Setting> = [&blocks.motor, &blocks.controller, &blocks.screw_drive]
            .into_iter()
            .filter_map(|name| parts.iter().find(|p| p.name == *name))
            .flat_map(|p| p.settings.iter().cloned())
            .collect();
        let Some(first) = settings.first() else {
            continue;
        };
        let sharing = parts.iter().find(|p| {
            p.name != chain.name
                && matches!(&p.kind, PartKind::DriveChain { set: s, .. } if s == set)
        });
        let from = derived.iter().find(|(_, f)| f == set);
        let why = match (sharing, from) {
            (Some(other), _) => Some(format!(
                "the chain {} reads it too",
                chain_label(&other.name)
            )),
            (None, Some((other, _))) => Some(format!(
                "the set `{other}` is declared `from` it, before the blocks' values"
            )),
            (None, None) => None,
        };
        if let Some(why) = why {
            return Err(source.refuse(
                &first.place,
                &first.key,
                format!(
                    "a block's parameter only in a set its chain {} alone reads (`{}`): {why}; \
                     give the chain a set of its own (`parameters`), or set the value in the set",
                    chain_label(&chain.name),
                    if set.is_empty() { "\"\"" } else { set }
                ),
            ));
        }
        let overridden =
            super::settings::apply_settings(source, &chain.place, &settings, set, *sets.get(set)?)?;
        sets = sets.with_set(set, overridden);
    }
    Ok(sets)
}

#[cfg(test)]
mod tests;
