//! Before a fit: is the dual-number derivative by each key the model's whole derivative?
//!
//! A part reads a key as a [`ema_solver::model::Parameter`] and the tangent carries through
//! its equations; but a number derived from the key when the model is built (the controller's
//! plant scaling from the gear and the motor constant, a surface's mass from its inertia and
//! arm) is a plain `f64`, and no tangent reaches it. So at a few states of the first run,
//! the derivative of `f` and of every signal by each key from one seeded dual pass is compared
//! with the central difference of the model rebuilt at the key's value `p·(1 ± h)`: where
//! they differ, the key is refused, naming where it acts beyond its parameters. Never a
//! silent finite-difference fallback.

use super::inputs::TraceInputs;
use super::request::CheckedKey;
use crate::design::{BuildOptions, DeclaredModel, Design};
use crate::error::{EmaError, format_number};
use crate::evaluation::{DrivenModel, Evaluator};
use ema_solver::model::ModelError;
use ema_solver::scalar::Dual64;

/// The relative step of the differences.
const STEP: f64 = 1e-6;
/// Agreement asked: relative to the derivative, plus the differences' round-off, which is
/// `ε·|f|/h` of the value differenced.
const RELATIVE: f64 = 1e-5;
const ROUND_OFF: f64 = 1e-8;

/// Checks every key of `keys` (see the module documentation) at the states `points`
/// (time, state) of `declared`, driven by `inputs`.
///
/// # Errors
/// [`EmaError::Model`] with [`ModelError::NotAParameter`] for a key no part reads as a
/// parameter; [`EmaError::InvalidOption`] for one whose dual derivative is not the model's,
/// naming the quantity and the two numbers.
pub(crate) fn check_exact_derivatives(
    design: &Design,
    declared: &DeclaredModel,
    keys: &[CheckedKey],
    inputs: &TraceInputs,
    points: &[(f64, Vec<f64>)],
) -> Result<(), EmaError> {
    let model = &declared.model;
    let readable = model.parameter_keys();
    for checked in keys {
        if !readable.contains(&checked.key) {
            return Err(EmaError::Model(ModelError::NotAParameter {
                key: checked.key.clone(),
                keys: readable.clone(),
            }));
        }
    }
    let (n, k) = (model.state_count(), model.signal_count());
    let plain = |sets| -> Result<DrivenModel<TraceInputs>, EmaError> {
        let declared = design
            .with_parameters(sets)
            .build(&BuildOptions::default())?;
        Ok(DrivenModel::for_declared(&declared, inputs.clone()))
    };
    for checked in keys {
        let scale = checked.scale();
        let seeded_model = model.with_parameter_tangent(&checked.key, scale)?;
        let seeded = Evaluator::for_declared(&DeclaredModel {
            model: seeded_model,
            ..declared.clone()
        });
        let delta = STEP * scale;
        let mut shifted = Vec::new();
        for sign in [1.0, -1.0] {
            let mut sets = design.parameters().clone();
            let value = checked.start + sign * delta;
            shifted.push(match sets.set_number(&checked.key, value) {
                Ok(()) => Some(plain(sets)?),
                // A bound of the parameter's range: the one-sided difference.
                Err(_) => None,
            });
        }
        let centre = DrivenModel::for_declared(declared, inputs.clone());
        for (time, state) in points {
            let dual_state: Vec<Dual64> = state.iter().map(|&x| Dual64::from_re(x)).collect();
            let mut dual_derivative = vec![Dual64::from_re(0.0); n];
            let mut dual_signals = vec![Dual64::from_re(0.0); k];
            centre.at_time(*time, |u| {
                let dual_inputs: Vec<Dual64> = u.iter().map(|&v| Dual64::from_re(v)).collect();
                seeded.evaluate_in(
                    &dual_state,
                    &dual_inputs,
                    &mut dual_derivative,
                    &mut dual_signals,
                );
            });
            let evaluate = |driven: &DrivenModel<TraceInputs>| {
                let mut derivative = vec![0.0; n];
                let mut signals = vec![0.0; k];
                driven.evaluate(*time, state, &mut derivative, &mut signals);
                derivative.extend(signals);
                derivative
            };
            let middle = evaluate(&centre);
            let (up, down, span) = match (&shifted[0], &shifted[1]) {
                (Some(up), Some(down)) => (evaluate(up), evaluate(down), 2.0 * delta),
                (Some(up), None) => (evaluate(up), middle.clone(), delta),
                (None, Some(down)) => (middle.clone(), evaluate(down), delta),
                (None, None) => continue,
            };
            let exact: Vec<f64> = dual_derivative
                .iter()
                .chain(&dual_signals)
                .map(|d| d.eps)
                .collect();
            for (i, &dual) in exact.iter().enumerate() {
                let difference = (up[i] - down[i]) / span * scale;
                let magnitude = up[i].abs().max(down[i].abs());
                let allowed = RELATIVE * dual.abs().max(difference.abs())
                    + ROUND_OFF * magnitude
                    + f64::MIN_POSITIVE;
                if (dual - difference).abs() > allowed || !dual.is_finite() {
                    let quantity = if i < n {
                        format!("d{}/dt", model.state_names()[i])
                    } else {
                        model.signal_names()[i - n].clone()
                    };
                    return Err(EmaError::InvalidOption {
                        name: "fit".into(),
                        value: checked.key.clone(),
                        allowed: format!(
                            "a key the model can be differentiated by exactly: the dual \
                             derivative of `{quantity}` by it at t = {} s is {}, the \
                             difference of rebuilt models {}; the key also acts through a \
                             number derived from it when the model is built, which no \
                             tangent reaches (the keys read as parameters: {})",
                            format_number(*time),
                            format_number(dual / scale),
                            format_number(difference / scale),
                            readable.join(", ")
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}
