//! The linear model about an operating point, and what the parts say about their smoothness
//! there.

use super::built::Model;
use crate::linear::StateSpace;
use crate::model::error::ModelError;
use crate::model::handles::Quantity;
use crate::model::part::{ModelScalar, Smoothness};
use faer::Mat;

/// A linear model with what the layer noticed about the operating point.
#[derive(Debug, Clone)]
pub struct Linearisation {
    /// `A, B, C, D` with the model's names.
    pub model: StateSpace,
    /// Differentiable, but worth knowing (a part, and why).
    pub cautions: Vec<(String, String)>,
}

impl Model {
    /// What every part says about its smoothness at `(state, inputs)`: `(part, note)`.
    pub fn smoothness(
        &self,
        state: &[f64],
        inputs: &[f64],
    ) -> Result<Vec<(String, crate::model::SmoothnessNote)>, ModelError> {
        self.check_lengths(state, inputs)?;
        // The parts inspect the evaluated frame (its signals), and the efforts at the nodes
        // are summed again up to each part.
        let mut notes = Vec::new();
        f64::with_workspace(|work| {
            let mut frame = work.frame(state, inputs, true);
            self.run_parts(&mut frame);
            frame.clear_derivatives(state.len());
            for declared in &self.parts {
                for note in declared.part.smoothness(&frame) {
                    notes.push((declared.name.clone(), note));
                }
                declared.part.evaluate_real(&mut frame);
            }
        });
        Ok(notes)
    }

    /// The linear model `dx = A·dx + B·du`, `y = C·dx + D·du` about `(state, inputs)` with the
    /// named `outputs` (states, signals, inputs or aliases), from the exact Jacobians.
    ///
    /// # Errors
    /// [`ModelError::NotDifferentiable`] when a part sits on a kink at the operating point
    /// (the message says which and why); [`ModelError::UnknownName`] for an output the model
    /// does not have; dimension errors.
    pub fn linearise(
        &self,
        state: &[f64],
        inputs: &[f64],
        outputs: &[&str],
    ) -> Result<Linearisation, ModelError> {
        let mut cautions = Vec::new();
        for (part, note) in self.smoothness(state, inputs)? {
            match note.severity {
                Smoothness::Kink => {
                    return Err(ModelError::NotDifferentiable {
                        part,
                        reason: note.reason,
                    });
                }
                Smoothness::Caution => cautions.push((part, note.reason)),
            }
        }
        let quantities: Vec<Quantity> = outputs
            .iter()
            .map(|name| self.quantity(name))
            .collect::<Result<_, _>>()?;
        let j = self.jacobians(state, inputs)?;
        let (n, m) = (self.state_count(), self.input_count());
        let p = quantities.len();
        let mut c = Mat::zeros(p, n);
        let mut d = Mat::zeros(p, m);
        for (row, quantity) in quantities.iter().enumerate() {
            match *quantity {
                Quantity::State(i) => c[(row, i)] = 1.0,
                Quantity::Input(i) => d[(row, i)] = 1.0,
                Quantity::Signal(i) => {
                    for col in 0..n {
                        c[(row, col)] = j.signal_state[(i, col)];
                    }
                    for col in 0..m {
                        d[(row, col)] = j.signal_input[(i, col)];
                    }
                }
            }
        }
        let model = StateSpace::new(
            j.state,
            j.input,
            c,
            d,
            self.state_names.clone(),
            self.inputs.clone(),
            outputs.iter().map(|s| (*s).to_owned()).collect(),
        )?;
        Ok(Linearisation { model, cautions })
    }
}
