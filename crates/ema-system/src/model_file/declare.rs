//! The model a model file declares: its inputs, each with its quantity, its nodes by name, and
//! each part declared on them.

use super::nodes::{GROUND, node_names};
use super::parts::{PartKind, PartSpec, Value};
use crate::chain::ChainConnections;
use crate::design::ChainContext;
use crate::error::EmaError;
use ema_solver::model::{Input, Length, ModelBuilder, TranslationalNode, Velocity};
use ema_solver::ports::Force;
use ema_structure::{AerodynamicConnections, AerodynamicLoad, Mass, SpringDamper};
use std::collections::HashMap;

/// The inputs the parts read, each with its quantity: the command and its slope first, then
/// the external force, then the others in the order they are first read (the reference's
/// order for the reference's inputs).
#[derive(Default)]
struct Inputs {
    lengths: HashMap<String, Input<Length>>,
    velocities: HashMap<String, Input<Velocity>>,
    forces: HashMap<String, Input<Force>>,
}

impl Inputs {
    fn declare(m: &mut ModelBuilder, parts: &[PartSpec]) -> Self {
        let mut read: Vec<(String, &'static str)> = Vec::new();
        for part in parts {
            match &part.kind {
                PartKind::DriveChain {
                    command,
                    command_rate,
                    ..
                } => {
                    read.push((command.clone(), "length"));
                    read.push((command_rate.clone(), "velocity"));
                }
                PartKind::AerodynamicLoad { input, .. } => read.push((input.clone(), "force")),
                _ => {}
            }
        }
        let rank = |name: &str| {
            ["position_command", "command_rate", "external_force"]
                .iter()
                .position(|n| *n == name)
                .unwrap_or(3)
        };
        let mut order: Vec<(String, &'static str)> = Vec::new();
        for (name, quantity) in read {
            if !order.iter().any(|(n, _)| *n == name) {
                order.push((name, quantity));
            }
        }
        order.sort_by_key(|(name, _)| rank(name));
        let mut inputs = Self::default();
        for (name, quantity) in order {
            match quantity {
                "length" => {
                    inputs.lengths.insert(name.clone(), m.input(&name));
                }
                "velocity" => {
                    inputs.velocities.insert(name.clone(), m.input(&name));
                }
                _ => {
                    inputs.forces.insert(name.clone(), m.input(&name));
                }
            }
        }
        inputs
    }
}

/// Looks up a typed input; an input read as two quantities is refused.
fn typed<Q>(
    map: &HashMap<String, Input<Q>>,
    name: &str,
    quantity: &str,
) -> Result<Input<Q>, EmaError> {
    map.get(name)
        .copied()
        .ok_or_else(|| EmaError::InvalidOption {
            name: "input".into(),
            value: name.to_owned(),
            allowed: format!(
                "an input read as one quantity: `{name}` is read as {quantity} and as another"
            ),
        })
}

/// The declaration of the file's parts, in order; a chain with the parts of its scope that
/// follow it, in its scope.
pub(super) fn declare(
    m: &mut ModelBuilder,
    cx: &mut ChainContext<'_>,
    parts: &[PartSpec],
    aliases: &[(String, String)],
) -> Result<(), EmaError> {
    let inputs = Inputs::declare(m, parts);
    let mut nodes: HashMap<String, TranslationalNode> = HashMap::new();
    nodes.insert(GROUND.to_owned(), TranslationalNode::GROUND);
    let mut at = 0;
    while at < parts.len() {
        let part = &parts[at];
        let group = parts[at + 1..]
            .iter()
            .take_while(|p| !part.name.is_empty() && p.scope_and_instance().0 == part.name)
            .count();
        let members = &parts[at + 1..at + 1 + group];
        at += 1 + group;
        let PartKind::DriveChain {
            kind,
            set,
            surface,
            command,
            command_rate,
            ..
        } = &part.kind
        else {
            declare_part(m, cx, part, &mut nodes, &inputs)?;
            continue;
        };
        let connections = ChainConnections {
            position_command: typed(&inputs.lengths, command, "a length")?,
            command_rate: typed(&inputs.velocities, command_rate, "a velocity")?,
            surface: surface.as_deref().map(|s| node(&nodes, s)).transpose()?,
        };
        let mut chain = |m: &mut ModelBuilder| -> Result<(), EmaError> {
            let handle = cx.drive_chain(m, set, *kind, connections)?;
            let mut handles = vec![handle.housing, handle.nut, handle.rod];
            if surface.is_none() {
                handles.push(handle.surface);
            }
            nodes.extend(node_names(part).into_iter().zip(handles));
            for member in members {
                declare_part(m, cx, member, &mut nodes, &inputs)?;
            }
            Ok(())
        };
        if part.name.is_empty() {
            chain(m)?;
        } else {
            // The scope's closure speaks the modelling layer's error; the file's is kept.
            let mut failure = None;
            let scoped = m.scoped(&part.name, |m| {
                chain(m).map_err(|error| {
                    let refusal = ema_solver::model::ModelError::InvalidName {
                        name: part.name.clone(),
                        reason: error.to_string(),
                    };
                    failure = Some(error);
                    refusal
                })
            });
            if let Some(error) = failure {
                return Err(error);
            }
            scoped?;
        }
    }
    for (alias, target) in aliases {
        m.alias(alias, target);
    }
    Ok(())
}

/// The node `name`, declared above.
fn node(
    nodes: &HashMap<String, TranslationalNode>,
    name: &str,
) -> Result<TranslationalNode, EmaError> {
    nodes
        .get(name)
        .copied()
        .ok_or_else(|| EmaError::InvalidOption {
            name: "node".into(),
            value: name.to_owned(),
            allowed: "a node declared above".into(),
        })
}

/// Declares `part` (not a chain) in the current scope under its instance name.
fn declare_part(
    m: &mut ModelBuilder,
    cx: &ChainContext<'_>,
    part: &PartSpec,
    nodes: &mut HashMap<String, TranslationalNode>,
    inputs: &Inputs,
) -> Result<(), EmaError> {
    let (_, instance) = part.scope_and_instance();
    let resolve = |value: &Value, key: &str| -> Result<f64, EmaError> {
        let resolved = value.resolve("", |set| cx.parameters(set).map_err(EmaError::from))?;
        if resolved.is_finite() {
            Ok(resolved)
        } else {
            Err(EmaError::NonFiniteResult {
                quantity: format!("{} {key}", part.name),
                value: resolved,
            })
        }
    };
    match &part.kind {
        PartKind::Mass { mass } => {
            let kg = resolve(mass, "mass")?;
            let block = Mass::new(kg, &mass.error_key(&part.name, "mass"))?;
            let handle = m.add(instance, block, ())?;
            nodes.insert(part.name.clone(), handle);
        }
        PartKind::SpringDamper {
            from,
            to,
            stiffness,
            damping,
        } => {
            let block = SpringDamper::new(
                resolve(stiffness, "stiffness")?,
                resolve(damping, "damping")?,
                &stiffness.error_key(&part.name, "stiffness"),
            )?;
            m.add(instance, block, (node(nodes, from)?, node(nodes, to)?))?;
        }
        PartKind::AerodynamicLoad {
            node: loaded,
            stiffness,
            constant_force,
            input,
        } => {
            let value = resolve(stiffness, "stiffness")?;
            let block = if stiffness.is_own_parameter("structure.aero_stiffness") {
                AerodynamicLoad::of_parameter(value)?
            } else {
                AerodynamicLoad::new(value)?
            };
            let connections = AerodynamicConnections {
                surface: node(nodes, loaded)?,
                external_force: typed(&inputs.forces, input, "a force")?,
                constant_external_force: resolve(constant_force, "constant_force")?,
            };
            m.add(instance, block, connections)?;
        }
        // Declared by its chain.
        PartKind::Block { .. } => {}
        PartKind::DriveChain { .. } => {
            return Err(EmaError::InvalidOption {
                name: "part".into(),
                value: part.name.clone(),
                allowed: "a drive chain at the top level or in a scope of its own".into(),
            });
        }
    }
    Ok(())
}
