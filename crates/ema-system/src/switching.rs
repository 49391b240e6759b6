//! The switching functions of a model with a clearance contact: the two flanks `δ = ±α`,
//! where the contact force has a kink and, as the damper engages, a jump of `cc·δ'`.
//!
//! The deflection `δ` is a signal of the declared model, and a linear function of the state
//! (`xh + r·θm − xn`); its coefficients are read off the model once, from evaluations at the
//! zero state and at each unit state, so any declaration whose drive writes a
//! `contact_deflection` signal (`left.contact_deflection`, …) gets its flanks without
//! restating the kinematics.

use ema_solver::model::Model;

/// Name of the reference's signal the flanks are read from.
#[cfg(test)]
const DEFLECTION: &str = "contact_deflection";

/// The contact flanks `g₀ = δ − α`, `g₁ = δ + α` of one clearance contact.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ContactFlanks {
    /// `(state index, coefficient)` of every state the deflection depends on.
    coefficients: Vec<(usize, f64)>,
    half_gap: f64,
}

impl ContactFlanks {
    /// The flanks of `model`'s contact with half gap `half_gap`; `None` when the model has no
    /// deflection signal, or when the signal is not linear in the state (checked at twice
    /// each unit state), so that no wrong event is ever located.
    pub(crate) fn of(model: &Model, deflection: &str, half_gap: f64) -> Option<Self> {
        let signal = model.signal_names().iter().position(|n| n == deflection)?;
        let n = model.state_count();
        let inputs = vec![0.0; model.input_count()];
        let mut derivative = vec![0.0; n];
        let mut signals = vec![0.0; model.signal_count()];
        let mut state = vec![0.0; n];
        let mut at = |state: &[f64]| {
            model.evaluate(state, &inputs, &mut derivative, &mut signals);
            signals[signal]
        };
        let zero = at(&state);
        let mut coefficients = Vec::new();
        for index in 0..n {
            state[index] = 1.0;
            let unit = at(&state) - zero;
            state[index] = 2.0;
            let double = at(&state) - zero;
            state[index] = 0.0;
            if !unit.is_finite() || (double - 2.0 * unit).abs() > 1e-12 * unit.abs() {
                return None;
            }
            if unit != 0.0 {
                coefficients.push((index, unit));
            }
        }
        (zero == 0.0 && !coefficients.is_empty()).then_some(Self {
            coefficients,
            half_gap,
        })
    }

    /// The number of switching functions: the two flanks.
    pub(crate) const COUNT: usize = 2;

    /// Writes `δ − α` and `δ + α` at `state` into `out` (its first two entries; nothing when
    /// it is shorter).
    #[inline]
    pub(crate) fn write(&self, state: &[f64], out: &mut [f64]) {
        let deflection: f64 = self
            .coefficients
            .iter()
            .map(|&(index, c)| c * state.get(index).copied().unwrap_or(f64::NAN))
            .sum();
        if let [upper, lower, ..] = out {
            *upper = deflection - self.half_gap;
            *lower = deflection + self.half_gap;
        }
    }

    /// Writes the gradient of either flank (the deflection's coefficients: both flanks are
    /// `δ ∓ α`) into `out`, zero elsewhere.
    pub(crate) fn write_gradient(&self, out: &mut [f64]) {
        out.fill(0.0);
        for &(index, c) in &self.coefficients {
            if let Some(slot) = out.get_mut(index) {
                *slot = c;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EmaParameters, reference_model};

    #[test]
    fn the_flanks_are_the_deflection_signal_less_and_plus_the_half_gap() {
        let mut parameters = EmaParameters::default();
        parameters.prsm.clearance = 1e-4;
        let (model, _) = reference_model(&parameters).unwrap();
        let flanks = ContactFlanks::of(&model, DEFLECTION, 0.5e-4).unwrap();
        let n = model.state_count();
        let state: Vec<f64> = (0..n).map(|i| 1e-3 * (i as f64 + 1.0).sin()).collect();
        let inputs = vec![0.0; model.input_count()];
        let (mut derivative, mut signals) = (vec![0.0; n], vec![0.0; model.signal_count()]);
        model.evaluate(&state, &inputs, &mut derivative, &mut signals);
        let index = model
            .signal_names()
            .iter()
            .position(|s| s == DEFLECTION)
            .unwrap();
        let deflection = signals[index];
        let mut out = [0.0; ContactFlanks::COUNT];
        flanks.write(&state, &mut out);
        assert!(
            (out[0] - (deflection - 0.5e-4)).abs() <= 1e-15,
            "{out:?} {deflection}"
        );
        assert!(
            (out[1] - (deflection + 0.5e-4)).abs() <= 1e-15,
            "{out:?} {deflection}"
        );
        // Three states move the deflection: the housing, the motor angle and the nut.
        assert_eq!(flanks.coefficients.len(), 3, "{:?}", flanks.coefficients);
    }
}
