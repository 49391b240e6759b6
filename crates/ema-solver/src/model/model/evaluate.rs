//! `f(x, u)` and the signals: one pass over the parts in order (dispatched dynamically or
//! statically), in this thread's workspace, then the energy audit's quadratures.

use super::audit_layout::Audit;
use super::built::Model;
use crate::model::error::ModelError;
use crate::model::frame::Frame;
use crate::model::handles::{Quantity, StateId, slot};
use crate::model::part::{MAX_POWER_TERMS, ModelScalar};
use crate::scalar::constant;

impl Model {
    /// Evaluates the part at evaluation position `position` on `frame`.
    #[inline(always)]
    pub(crate) fn run_part<S: ModelScalar>(&self, position: usize, frame: &mut Frame<'_, S>) {
        if let Some(declared) = self.parts.get(position) {
            S::run(declared.part.as_ref(), frame);
        }
    }

    /// The energy audit's quadratures on `frame`, after every part ran (nothing without the
    /// audit).
    #[inline(always)]
    pub(crate) fn run_audit<S: ModelScalar>(&self, frame: &mut Frame<'_, S>) {
        if let Some(audit) = &self.audit {
            self.integrate_powers(audit, frame);
        }
    }

    /// Evaluates `f(x, u)` into `derivative` and every signal into `signals`. Vectors of the
    /// wrong length give NaN derivatives and signals, never a panic.
    #[inline]
    pub fn evaluate<S: ModelScalar>(
        &self,
        state: &[S],
        inputs: &[S],
        derivative: &mut [S],
        signals: &mut [S],
    ) {
        self.evaluate_with(state, inputs, derivative, Some(signals), |frame| {
            self.run_parts(frame)
        });
    }

    /// Every part on `frame`, in order, dispatched dynamically; then the energy audit's
    /// quadratures, when the model has them.
    #[inline(always)]
    pub(super) fn run_parts<S: ModelScalar>(&self, frame: &mut Frame<'_, S>) {
        for declared in &self.parts {
            S::run(declared.part.as_ref(), frame);
        }
        if let Some(audit) = &self.audit {
            self.integrate_powers(audit, frame);
        }
    }

    /// Adds every part's power terms to the rates of their quadrature states.
    pub(super) fn integrate_powers<S: ModelScalar>(&self, audit: &Audit, frame: &mut Frame<'_, S>) {
        for term in &audit.terms {
            frame.set_derivative(StateId(slot(term.state)), constant(0.0));
        }
        let mut powers = [constant::<S>(0.0); MAX_POWER_TERMS];
        for audited in &audit.parts {
            let count = audited.states.len();
            if let Some(declared) = self.parts.get(audited.part) {
                S::powers(declared.part.as_ref(), frame, &mut powers[..count]);
            }
            for (state, power) in audited.states.iter().zip(&powers[..count]) {
                frame.add_to_derivative(*state, *power);
            }
        }
    }

    /// One evaluation in this thread's workspace: lengths checked, state and inputs copied in,
    /// `run` (the parts, in order, dispatched dynamically or statically), derivatives and (if
    /// asked) signals copied out.
    #[inline(always)]
    pub(crate) fn evaluate_with<S: ModelScalar>(
        &self,
        state: &[S],
        inputs: &[S],
        derivative: &mut [S],
        signals: Option<&mut [S]>,
        run: impl FnOnce(&mut Frame<'_, S>),
    ) {
        let n = self.states.len();
        let signals_fit = signals
            .as_ref()
            .is_none_or(|s| s.len() == self.signals.len());
        if state.len() != n
            || derivative.len() != n
            || inputs.len() != self.inputs.len()
            || !signals_fit
        {
            derivative.fill(constant(f64::NAN));
            if let Some(signals) = signals {
                signals.fill(constant(f64::NAN));
            }
            return;
        }
        let observers = signals.is_some() || self.observer_signals_read;
        S::with_workspace(|work| {
            let mut frame = work.frame(state, inputs, observers);
            run(&mut frame);
            frame.copy_derivatives(derivative);
            if let Some(signals) = signals {
                frame.copy_signals(signals);
            }
        });
    }

    /// `f(x, u)` alone in any scalar the model evaluates in: in dual numbers, with the
    /// state's tangent `v` and a seeded parameter's ([`Model::with_parameter_tangent`]), the
    /// tangents out are `∂f/∂x·v + ∂f/∂p`.
    #[inline]
    pub fn derivatives_in<S: ModelScalar>(&self, state: &[S], inputs: &[S], derivative: &mut [S]) {
        self.evaluate_with(state, inputs, derivative, None, |frame| {
            self.run_parts(frame)
        });
    }

    /// `f(x, u)` alone (the signals stay in the workspace).
    #[inline]
    pub fn derivatives(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) {
        self.evaluate_with(state, inputs, derivative, None, |frame| {
            self.run_parts(frame)
        });
    }

    /// The value of `quantity` given the state, inputs and signals of one evaluation.
    pub fn value(quantity: Quantity, state: &[f64], inputs: &[f64], signals: &[f64]) -> f64 {
        let slot = match quantity {
            Quantity::State(i) => state.get(i),
            Quantity::Signal(i) => signals.get(i),
            Quantity::Input(i) => inputs.get(i),
        };
        slot.copied().unwrap_or(f64::NAN)
    }

    pub(super) fn check_lengths(&self, state: &[f64], inputs: &[f64]) -> Result<(), ModelError> {
        if state.len() != self.state_count() {
            return Err(ModelError::DimensionMismatch {
                what: "state",
                expected: self.state_count(),
                given: state.len(),
            });
        }
        if inputs.len() != self.input_count() {
            return Err(ModelError::DimensionMismatch {
                what: "inputs",
                expected: self.input_count(),
                given: inputs.len(),
            });
        }
        Ok(())
    }
}
