//! The parameters the parts read: their keys scoped by parameter set, their readers, and the
//! model with tangents seeded on them.

use super::built::{Declared, Model};
use crate::model::error::ModelError;

impl Model {
    /// Every key the parts read as a [`crate::model::Parameter`], scoped by the parameter set each
    /// part read (`right.prsm.coulomb_torque`; the shared set's unscoped), each once, in
    /// declaration order: the keys the model can be differentiated by exactly.
    pub fn parameter_keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = Vec::new();
        let mut parts: Vec<&Declared> = self.parts.iter().collect();
        parts.sort_by_key(|p| p.declared_at);
        for declared in parts {
            let mut part = declared.part.clone();
            part.visit_parameters(&mut |local, _| {
                let key = scoped_key(&declared.parameter_set, local);
                if !keys.contains(&key) {
                    keys.push(key);
                }
            });
        }
        keys
    }

    /// The parts (full instance names) that read `key` as a [`crate::model::Parameter`].
    pub fn parameter_readers(&self, key: &str) -> Vec<String> {
        let mut readers = Vec::new();
        for declared in &self.parts {
            let mut part = declared.part.clone();
            let mut reads = false;
            part.visit_parameters(&mut |local, _| {
                reads |= scoped_key(&declared.parameter_set, local) == key;
            });
            if reads {
                readers.push(declared.name.clone());
            }
        }
        readers
    }

    /// The model with the tangent `tangent` on every [`crate::model::Parameter`] read under `key`
    /// and zero on every other: a dual-number evaluation of it differentiates by `key` too.
    ///
    /// # Errors
    /// [`ModelError::NotAParameter`] when no part reads `key` as a parameter (listing the
    /// keys that are).
    pub fn with_parameter_tangent(&self, key: &str, tangent: f64) -> Result<Model, ModelError> {
        self.with_parameter_tangents(&[(key.to_owned(), tangent)])
    }

    /// The model with the tangent of each `(key, tangent)` of `seeds` in its own lane, the
    /// first in lane 0 (at most [`crate::scalar::TANGENT_LANES`]), zero on every other
    /// parameter: one [`crate::scalar::DualLanes`] evaluation differentiates by them all.
    ///
    /// # Errors
    /// [`ModelError::NotAParameter`] for a key no part reads as a parameter (listing the keys
    /// that are); [`ModelError::TooLarge`] for more seeds than lanes.
    pub fn with_parameter_tangents(&self, seeds: &[(String, f64)]) -> Result<Model, ModelError> {
        if seeds.len() > crate::scalar::TANGENT_LANES {
            return Err(ModelError::TooLarge {
                what: "seeded parameters",
                count: seeds.len(),
                capacity: crate::scalar::TANGENT_LANES,
            });
        }
        let mut model = self.clone();
        let mut found = vec![false; seeds.len()];
        for declared in &mut model.parts {
            let set = declared.parameter_set.clone();
            declared.part.visit_parameters(&mut |local, parameter| {
                let key = scoped_key(&set, local);
                *parameter = match seeds.iter().position(|(k, _)| *k == key) {
                    Some(lane) => {
                        found[lane] = true;
                        parameter.seeded(seeds[lane].1, lane as u8)
                    }
                    None => parameter.seeded(0.0, 0),
                };
            });
        }
        match found.iter().position(|f| !f) {
            None => Ok(model),
            Some(missing) => Err(ModelError::NotAParameter {
                key: seeds[missing].0.clone(),
                keys: self.parameter_keys(),
            }),
        }
    }
}

/// `local` in the parameter set `set` (`right.prsm.lead`; the shared set's unscoped).
fn scoped_key(set: &str, local: &str) -> String {
    if set.is_empty() {
        local.to_owned()
    } else {
        format!("{set}.{local}")
    }
}
