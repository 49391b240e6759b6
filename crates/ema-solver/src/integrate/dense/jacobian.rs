//! The Jacobian of a step: exact from the system, or by forward differences scaled per state.

use crate::integrate::{NonFinite, ensure_finite};
use crate::system::OdeSystem;

/// The Jacobian `∂f/∂x` of the current step and the scratch to compute it.
#[derive(Debug, Clone)]
pub(crate) struct JacobianWork {
    /// ∂fᵢ/∂xⱼ at `j·n + i` (column-major).
    pub(crate) matrix: Vec<f64>,
    /// A supplied Jacobian, row-major, as [`OdeSystem::jacobian`] writes it.
    supplied: Vec<f64>,
    /// Finite-difference scales: column `j` is taken with a step `√ε·max(|xⱼ|, scaleⱼ)`.
    scales: Vec<f64>,
    probe_state: Vec<f64>,
    probe_slope: Vec<f64>,
}

impl JacobianWork {
    pub(crate) fn new(n: usize, scales: Option<&[f64]>) -> Self {
        Self {
            matrix: vec![0.0; n * n],
            supplied: vec![0.0; n * n],
            scales: scales.map_or_else(|| vec![1.0; n], <[f64]>::to_vec),
            probe_state: vec![0.0; n],
            probe_slope: vec![0.0; n],
        }
    }

    /// The Jacobian at `(time, x)`: from the system when it supplies one, or else by forward
    /// differences (`n` evaluations, counted in `evaluations`) from `f0`, the derivative at
    /// `(time, x)` if known exactly, else evaluated here (one more). Returns whether it was
    /// supplied.
    ///
    /// `f0` must be `f(time, x)` to the last bit: a difference quotient divides its error by
    /// the perturbation (about 1e-8), so a slope that only satisfies a stage equation (the
    /// derived slope of an implicit method) would wreck the Jacobian.
    pub(crate) fn evaluate<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        x: &[f64],
        f0: Option<&[f64]>,
        evaluations: &mut usize,
    ) -> Result<bool, NonFinite> {
        // `max(1)`: a zero-sized system has no columns, and chunks may not be empty.
        let n = x.len().max(1);
        if system.jacobian(time, x, &mut self.supplied) {
            for (i, row) in self.supplied.chunks_exact(n).enumerate() {
                ensure_finite(row, time).map_err(|_| NonFinite { index: i, time })?;
                for (j, &value) in row.iter().enumerate() {
                    self.matrix[j * n + i] = value;
                }
            }
            return Ok(true);
        }
        let Self {
            matrix,
            supplied,
            scales,
            probe_state,
            probe_slope,
        } = self;
        // The unsupplied Jacobian's row-major buffer holds the reference derivative instead.
        let f0 = match f0 {
            Some(f0) => f0,
            None => {
                let reference = &mut supplied[..x.len()];
                system.rhs(time, x, reference);
                *evaluations += 1;
                ensure_finite(reference, time)?;
                &*reference
            }
        };
        probe_state.copy_from_slice(x);
        let root_epsilon = f64::EPSILON.sqrt();
        for (j, column) in matrix.chunks_exact_mut(n).enumerate() {
            let original = x[j];
            let perturbed = original + root_epsilon * original.abs().max(scales[j]);
            probe_state[j] = perturbed;
            // The step actually represented in floating point.
            let delta = perturbed - original;
            system.rhs(time, probe_state, probe_slope);
            *evaluations += 1;
            ensure_finite(probe_slope, time)?;
            probe_state[j] = original;
            let inverse = 1.0 / delta;
            for ((entry, &perturbed_slope), &slope0) in column.iter_mut().zip(&*probe_slope).zip(f0)
            {
                *entry = (perturbed_slope - slope0) * inverse;
            }
        }
        Ok(false)
    }
}
