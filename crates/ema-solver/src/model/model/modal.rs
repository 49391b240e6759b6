//! What modal analysis needs of a model: its energy stores as energy terms, and its
//! structural states.

use super::built::Model;
use crate::linear::{EnergyTerm, StateSpace};
use crate::model::handles::StateKind;
use crate::model::part::{Energy, EnergyStore};

/// `local` named after the part `part`: `motor` and `copper` give `motor_copper`; a part named
/// by its scope (``, `left.`) gives `copper`, `left.copper`.
pub(crate) fn part_local_name(part: &str, local: &str) -> String {
    if local.is_empty() {
        part.to_owned()
    } else if part.is_empty() || part.ends_with('.') {
        format!("{part}{local}")
    } else {
        format!("{part}_{local}")
    }
}

impl Model {
    /// The energy stores of every part with their full names (`left.contact`): the kinetic
    /// ones first, then the strain ones, each in declaration order.
    pub fn energy_stores(&self) -> Vec<(String, EnergyStore)> {
        let mut stores: Vec<(bool, usize, String, EnergyStore)> = Vec::new();
        for declared in &self.parts {
            for Energy { name, store } in declared.part.energy() {
                let full = part_local_name(&declared.name, name);
                let strain = matches!(store, EnergyStore::Strain { .. });
                stores.push((strain, declared.declared_at, full, store));
            }
        }
        stores.sort_by_key(|(strain, at, _, _)| (*strain, *at));
        stores
            .into_iter()
            .map(|(_, _, name, store)| (name, store))
            .collect()
    }

    /// The energy terms of [`crate::linear::modal_analysis`] for a linear model whose states
    /// carry this model's names (possibly a subset: a store's terms on absent states are
    /// dropped, a kinetic term on an absent velocity is left out).
    pub fn energy_terms(&self, linear: &StateSpace) -> Vec<EnergyTerm> {
        let index = |state: usize| linear.state_index(&self.state_names[state]).ok();
        let mut terms = Vec::new();
        for (name, store) in self.energy_stores() {
            match store {
                EnergyStore::Kinetic { inertia, velocity } => {
                    if let Some(i) = index(velocity.index()) {
                        terms.push(EnergyTerm::kinetic(&name, inertia, i));
                    }
                }
                EnergyStore::Strain {
                    stiffness,
                    deflection,
                } => {
                    let combination: Vec<(usize, f64)> = deflection
                        .iter()
                        .filter_map(|(s, w)| index(s.index()).map(|i| (i, *w)))
                        .collect();
                    if !combination.is_empty() && stiffness > 0.0 {
                        terms.push(EnergyTerm::strain(&name, stiffness, combination));
                    }
                }
            }
        }
        terms
    }

    /// The states of the structure: positions and velocities of translational nodes (for the
    /// modes with every rotor clamped and every controller state frozen).
    pub fn structural_states(&self) -> Vec<usize> {
        self.states
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s.kind, StateKind::Position | StateKind::Velocity))
            .map(|(i, _)| i)
            .collect()
    }
}
