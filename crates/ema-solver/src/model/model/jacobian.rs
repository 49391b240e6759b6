//! The exact Jacobians: one dual-number pass per state and per input.

use super::built::{Model, STACK_INPUTS};
use crate::model::error::ModelError;
use crate::scalar::Dual64;
use faer::Mat;

/// States of the Jacobian's dual-number work vectors on the stack up to this count.
const STACK_STATES: usize = 32;

/// The exact Jacobians of a model at one operating point, dense, row-major by output.
#[derive(Debug, Clone, PartialEq)]
pub struct Jacobians {
    /// ∂f/∂x, n×n.
    pub state: Mat<f64>,
    /// ∂f/∂u, n×m.
    pub input: Mat<f64>,
    /// ∂s/∂x for every signal, k×n.
    pub signal_state: Mat<f64>,
    /// ∂s/∂u for every signal, k×m.
    pub signal_input: Mat<f64>,
}

/// Dual-number work vectors: states, inputs, derivatives.
type DualWork<'w> = (&'w mut [Dual64], &'w mut [Dual64], &'w mut [Dual64]);

/// One dual-number pass per state column of `∂f/∂x`, in the given work vectors.
fn state_columns(
    state: &[f64],
    inputs: &[f64],
    (x, u, dx): DualWork<'_>,
    out: &mut [f64],
    evaluate: impl Fn(&[Dual64], &[Dual64], &mut [Dual64]),
) {
    let n = state.len();
    for (xi, &v) in x.iter_mut().zip(state) {
        *xi = Dual64::from_re(v);
    }
    for (ui, &v) in u.iter_mut().zip(inputs) {
        *ui = Dual64::from_re(v);
    }
    for j in 0..n {
        x[j].eps = 1.0;
        evaluate(x, u, dx);
        x[j].eps = 0.0;
        for (i, d) in dx.iter().enumerate() {
            out[i * n + j] = d.eps;
        }
    }
}

impl Model {
    /// The exact Jacobians at `(state, inputs)`: one dual-number pass per state and per input.
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] for vectors of the wrong length.
    pub fn jacobians(&self, state: &[f64], inputs: &[f64]) -> Result<Jacobians, ModelError> {
        self.check_lengths(state, inputs)?;
        let (n, m, k) = (self.state_count(), self.input_count(), self.signal_count());
        let mut jacobians = Jacobians {
            state: Mat::zeros(n, n),
            input: Mat::zeros(n, m),
            signal_state: Mat::zeros(k, n),
            signal_input: Mat::zeros(k, m),
        };
        let mut x: Vec<Dual64> = state.iter().map(|&v| Dual64::from_re(v)).collect();
        let mut u: Vec<Dual64> = inputs.iter().map(|&v| Dual64::from_re(v)).collect();
        let mut dx = vec![Dual64::from_re(0.0); n];
        let mut s = vec![Dual64::from_re(0.0); k];
        for j in 0..n + m {
            let seeded = if j < n { &mut x[j] } else { &mut u[j - n] };
            seeded.eps = 1.0;
            self.evaluate(&x, &u, &mut dx, &mut s);
            let seeded = if j < n { &mut x[j] } else { &mut u[j - n] };
            seeded.eps = 0.0;
            for (i, d) in dx.iter().enumerate() {
                if j < n {
                    jacobians.state[(i, j)] = d.eps;
                } else {
                    jacobians.input[(i, j - n)] = d.eps;
                }
            }
            for (i, signal) in s.iter().enumerate() {
                if j < n {
                    jacobians.signal_state[(i, j)] = signal.eps;
                } else {
                    jacobians.signal_input[(i, j - n)] = signal.eps;
                }
            }
        }
        Ok(jacobians)
    }

    /// Writes the exact `∂f/∂x` at `(state, inputs)` row-major into `out` (`n²` entries); the
    /// stiff integrators call this through [`crate::system::OdeSystem::jacobian`]. Allocates
    /// nothing for models of up to 32 states and 8 inputs.
    pub fn state_jacobian_into(&self, state: &[f64], inputs: &[f64], out: &mut [f64]) -> bool {
        self.state_jacobian_with(state, inputs, out, |x, u, dx| {
            self.evaluate_with(x, u, dx, None, |frame| self.run_parts(frame))
        })
    }

    /// [`Self::state_jacobian_into`] through the dual-number evaluation `evaluate`.
    pub(crate) fn state_jacobian_with(
        &self,
        state: &[f64],
        inputs: &[f64],
        out: &mut [f64],
        evaluate: impl Fn(&[Dual64], &[Dual64], &mut [Dual64]),
    ) -> bool {
        let (n, m) = (self.state_count(), self.input_count());
        if state.len() != n || inputs.len() != m || out.len() != n * n {
            return false;
        }
        let zero = Dual64::from_re(0.0);
        if n <= STACK_STATES && m <= STACK_INPUTS {
            let mut x = [zero; STACK_STATES];
            let mut u = [zero; STACK_INPUTS];
            let mut dx = [zero; STACK_STATES];
            state_columns(
                state,
                inputs,
                (&mut x[..n], &mut u[..m], &mut dx[..n]),
                out,
                evaluate,
            );
        } else {
            let (mut x, mut u, mut dx) = (vec![zero; n], vec![zero; m], vec![zero; n]);
            state_columns(state, inputs, (&mut x, &mut u, &mut dx), out, evaluate);
        }
        true
    }
}
