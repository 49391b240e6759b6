//! What each part of a model does to the model's vectors, recorded once when the model is
//! built, and the checks that compare it with what the part declared.
//!
//! Contract: every part is evaluated once in the [`Probe`] scalar, alone, on a frame whose
//! signals hold the values of a full evaluation. Each access goes through the frame, so the
//! record is complete: a signal read but missing from `signals_read`, a signal written but
//! missing from `signals_written`, a body that applies efforts or an element that reads a
//! node's sum, a state whose derivative no part or two parts write, efforts at a node no body
//! integrates — each is refused at build, naming the part and what to change.

use super::error::ModelError;
use super::frame::Access;
use super::handles::Slot;
use super::handles::{StateInfo, StateKind};
use super::part::Role;
use crate::scalar::Probe;

/// What one part did in the probe's evaluation, by kind of access (each list sorted, without
/// repeats).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PartAccesses {
    /// States read.
    pub states_read: Vec<usize>,
    /// Inputs read.
    pub inputs_read: Vec<usize>,
    /// Signals read.
    pub signals_read: Vec<usize>,
    /// Signals written.
    pub signals_written: Vec<usize>,
    /// Nodes (their velocity or speed state) the part applied efforts to.
    pub efforts_applied: Vec<usize>,
    /// Nodes (their velocity or speed state) whose summed efforts the part read.
    pub net_efforts_read: Vec<usize>,
    /// States whose derivative the part wrote.
    pub derivatives_written: Vec<usize>,
}

/// The ground's slot: reads of it and efforts applied to it are no access to the model.
const GROUND: usize = Slot::MAX as usize;

impl PartAccesses {
    pub(crate) fn from_log(log: &[Access]) -> Self {
        let mut accesses = Self::default();
        for access in log {
            let (list, slot) = match *access {
                Access::ReadState(s) => (&mut accesses.states_read, s),
                Access::ReadInput(s) => (&mut accesses.inputs_read, s),
                Access::ReadSignal(s) => (&mut accesses.signals_read, s),
                Access::WriteSignal(s) => (&mut accesses.signals_written, s),
                Access::ApplyEffort(s) => (&mut accesses.efforts_applied, s),
                Access::ReadNetEffort(s) => (&mut accesses.net_efforts_read, s),
                Access::SetDerivative(s) => (&mut accesses.derivatives_written, s),
            };
            let slot = usize::from(slot);
            let is_state = !matches!(
                access,
                Access::ReadInput(_) | Access::ReadSignal(_) | Access::WriteSignal(_)
            );
            if !(is_state && slot == GROUND) {
                list.push(slot);
            }
        }
        for list in [
            &mut accesses.states_read,
            &mut accesses.inputs_read,
            &mut accesses.signals_read,
            &mut accesses.signals_written,
            &mut accesses.efforts_applied,
            &mut accesses.net_efforts_read,
            &mut accesses.derivatives_written,
        ] {
            list.sort_unstable();
            list.dedup();
        }
        accesses
    }
}

/// What the checks need to know of one part: its name, role, declared signals and accesses.
pub(crate) struct ProbedPart<'a> {
    pub(crate) name: &'a str,
    pub(crate) role: Role,
    pub(crate) declared_read: Vec<usize>,
    pub(crate) declared_written: Vec<usize>,
    pub(crate) accesses: &'a PartAccesses,
}

/// A part's name as messages show it (`(top level)` for the empty name of the top scope).
fn shown(name: &str) -> String {
    if name.is_empty() {
        "(the top level)".to_owned()
    } else {
        name.trim_end_matches('.').to_owned()
    }
}

/// Compares what every part did with what it declared (see the module documentation).
pub(crate) fn check(
    parts: &[ProbedPart<'_>],
    states: &[StateInfo],
    signals: &[String],
) -> Result<(), ModelError> {
    let signal = |s: usize| signals.get(s).cloned().unwrap_or_else(|| format!("#{s}"));
    let state = |s: usize| {
        states
            .get(s)
            .map_or_else(|| format!("#{s}"), |info| info.name.clone())
    };
    for part in parts {
        let a = part.accesses;
        let name = shown(part.name);
        if let Some(&s) = a
            .signals_read
            .iter()
            .find(|s| !part.declared_read.contains(s) && !part.declared_written.contains(s))
        {
            return Err(ModelError::UndeclaredAccess {
                part: name,
                reason: format!(
                    "it reads the signal `{}` but does not list it in `signals_read`, so the \
                     model cannot order it after the signal's writer: add it there",
                    signal(s)
                ),
            });
        }
        if let Some(&s) = a
            .signals_written
            .iter()
            .find(|s| !part.declared_written.contains(s))
        {
            return Err(ModelError::UndeclaredAccess {
                part: name,
                reason: format!(
                    "it writes the signal `{}` but does not list it in `signals_written`: add \
                     it there (a signal has exactly one writer)",
                    signal(s)
                ),
            });
        }
        if let Some(&s) = part
            .declared_written
            .iter()
            .find(|s| !a.signals_written.contains(s))
        {
            return Err(ModelError::UndeclaredAccess {
                part: name,
                reason: format!(
                    "it lists the signal `{}` in `signals_written` but did not write it: its \
                     readers would see a stale value; write it in every evaluation",
                    signal(s)
                ),
            });
        }
        match part.role {
            Role::Body => {
                if let Some(&s) = a.efforts_applied.first() {
                    return Err(ModelError::RoleContradiction {
                        part: name,
                        role: "Role::Body",
                        reason: format!(
                            "it applies an effort at the node of `{}`, but bodies run last, \
                             after every effort at their node is summed, so the effort would be \
                             lost: make it `Role::Element`",
                            state(s)
                        ),
                    });
                }
            }
            Role::Element => {
                if let Some(&s) = a.net_efforts_read.first() {
                    return Err(ModelError::RoleContradiction {
                        part: name,
                        role: "Role::Element",
                        reason: format!(
                            "it reads the summed efforts at the node of `{}`, which are complete \
                             only after every element ran: make it `Role::Body` if it owns that \
                             node",
                            state(s)
                        ),
                    });
                }
                if let Some(&s) = a.derivatives_written.iter().find(|&&s| {
                    states.get(s).is_some_and(|info| {
                        matches!(info.kind, StateKind::Velocity | StateKind::AngularSpeed)
                    })
                }) {
                    return Err(ModelError::RoleContradiction {
                        part: name,
                        role: "Role::Element",
                        reason: format!(
                            "it writes the derivative of `{}`, a node's velocity, which holds \
                             the sum of the efforts at the node until its body turns it into an \
                             acceleration: apply a force to the node instead, or make the part \
                             the node's `Role::Body`",
                            state(s)
                        ),
                    });
                }
            }
        }
    }
    for (index, info) in states.iter().enumerate() {
        let writers: Vec<String> = parts
            .iter()
            .filter(|p| p.accesses.derivatives_written.contains(&index))
            .map(|p| shown(p.name))
            .collect();
        match writers.len() {
            1 => {}
            0 => {
                let hint = if matches!(
                    info.kind,
                    StateKind::Position
                        | StateKind::Velocity
                        | StateKind::Angle
                        | StateKind::AngularSpeed
                ) {
                    "the node needs a body that owns it (a mass or a rotor)"
                } else {
                    "the part that declared the state must write its derivative"
                };
                return Err(ModelError::StateWithoutRate {
                    state: info.name.clone(),
                    hint: hint.to_owned(),
                });
            }
            _ => {
                return Err(ModelError::StateRateTwice {
                    state: info.name.clone(),
                    parts: writers,
                });
            }
        }
    }
    for part in parts {
        if let Some(&s) = part.accesses.efforts_applied.iter().find(|&&s| {
            !parts
                .iter()
                .any(|body| body.role == Role::Body && body.accesses.net_efforts_read.contains(&s))
        }) {
            return Err(ModelError::EffortsUnread {
                part: shown(part.name),
                state: state(s),
            });
        }
    }
    Ok(())
}

/// A probe scalar of value `value`.
pub(crate) fn probe_value(value: f64) -> Probe {
    Probe::from_re(value)
}
