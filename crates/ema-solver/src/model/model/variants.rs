//! The simplified and cut variants of a model: each part replaced by its simplified variant,
//! or a signal replaced by an input right after its writer (an analysis point).

use super::built::{Declared, Model, observer_signals_read};
use crate::model::error::ModelError;
use crate::model::frame::{Frame, MAX_INPUTS};
use crate::model::handles::{Input, Quantity, Signal, slot};
use crate::model::part::{Part, Role, Simplification, Simplifications};
use crate::model::probe::PartAccesses;
use crate::scalar::Scalar;

/// A part that replaces a signal by an input right after its writer: the loop it closes is
/// cut there (an analysis point).
#[derive(Debug, Clone)]
struct Cut {
    signal: Signal<()>,
    input: Input<()>,
}

impl Part for Cut {
    fn role(&self) -> Role {
        Role::Element
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let value = frame.input(self.input);
        frame.set_signal(self.signal, value);
    }
}

impl Model {
    /// The simplifications its parts honour ([`crate::model::Part::simplifications`]), each once,
    /// sorted by name.
    pub fn simplifications(&self) -> Vec<Simplification> {
        let mut honoured: Vec<Simplification> = self
            .parts
            .iter()
            .flat_map(|declared| declared.part.simplifications())
            .collect();
        honoured.sort();
        honoured.dedup();
        honoured
    }

    /// The model with every part replaced by its simplified variant where it has one (a
    /// simplification no part honours changes nothing).
    pub fn simplified(&self, simplifications: &Simplifications) -> Model {
        let mut model = self.clone();
        for declared in &mut model.parts {
            if let Some(part) = declared.part.simplified(simplifications) {
                declared.part = part;
            }
        }
        model.observer_signals_read = observer_signals_read(&model.parts);
        model
    }

    /// The model with the signal `signal` cut right after its writer and replaced by a new
    /// input `input` (which may carry the signal's own name): the loop through it is open
    /// there (as an analysis point).
    ///
    /// # Errors
    /// [`ModelError::UnknownName`] if `signal` is not a signal; [`ModelError::DuplicateName`]
    /// if `input` is another name the model has; [`ModelError::TooLarge`] if the model
    /// already has as many inputs as a model holds.
    pub fn with_cut(&self, signal: &str, input: &str) -> Result<Model, ModelError> {
        let (index, unit) = match self.quantity(signal)? {
            Quantity::Signal(i) if i < self.signal_units.len() => (i, self.signal_units[i]),
            _ => {
                return Err(ModelError::UnknownName {
                    name: format!("{signal} (as a signal)"),
                    suggestion: None,
                });
            }
        };
        if input != signal && self.names().any(|n| n == input) {
            return Err(ModelError::DuplicateName {
                name: input.to_owned(),
            });
        }
        let writer = self
            .parts
            .iter()
            .position(|p| p.part.signals_written().contains(&index))
            .unwrap_or(0);
        if self.inputs.len() >= MAX_INPUTS {
            return Err(ModelError::TooLarge {
                what: "inputs",
                count: self.inputs.len() + 1,
                capacity: MAX_INPUTS,
            });
        }
        let mut model = self.clone();
        if let Some(audit) = &mut model.audit {
            for audited in &mut audit.parts {
                if audited.part > writer {
                    audited.part += 1;
                }
            }
        }
        model.inputs.push(input.to_owned());
        // The input stands for the signal it replaces, so it carries that signal's unit.
        model.input_units.push(unit);
        let cut = Cut {
            signal: Signal::new(slot(index)),
            input: Input::new(slot(model.inputs.len() - 1)),
        };
        model.parts.insert(
            writer + 1,
            Declared {
                name: format!("cut of {signal}"),
                part: Box::new(cut),
                declared_at: usize::MAX,
                accesses: PartAccesses::default(),
                parameter_set: String::new(),
            },
        );
        model.observer_signals_read = observer_signals_read(&model.parts);
        Ok(model)
    }
}
