//! A model driven by inputs that are functions of time: the ODE `dx/dt = f(x, u(t))` the
//! integrators solve, with the model's exact Jacobian.

use super::model::{Model, STACK_INPUTS};
use crate::system::OdeSystem;

/// Inputs held on the stack by an evaluation, up to this count.
pub const STACK_INPUT_COUNT: usize = 8;

/// Inputs as functions of time.
pub trait InputSignal {
    /// Writes `u(time)` into `inputs` (one entry per model input).
    fn inputs_at(&self, time: f64, inputs: &mut [f64]);

    /// Writes `u(time)` into the first `count` (at most [`STACK_INPUT_COUNT`]) entries of a
    /// stack buffer: what an evaluation calls on its hot path. By default
    /// [`InputSignal::inputs_at`]; a signal whose inputs are mostly constants may copy them in
    /// whole.
    #[inline(always)]
    fn inputs_into(&self, time: f64, buffer: &mut [f64; STACK_INPUT_COUNT], count: usize) {
        let count = count.min(STACK_INPUT_COUNT);
        self.inputs_at(time, &mut buffer[..count]);
    }
}

impl<F: Fn(f64, &mut [f64])> InputSignal for F {
    fn inputs_at(&self, time: f64, inputs: &mut [f64]) {
        self(time, inputs)
    }
}

/// `model` driven by `inputs` (see the module documentation).
#[derive(Debug, Clone)]
pub struct Driven<'m, U> {
    model: &'m Model,
    inputs: U,
}

impl<'m, U: InputSignal> Driven<'m, U> {
    /// `model` with the inputs `inputs`.
    pub fn new(model: &'m Model, inputs: U) -> Self {
        Self { model, inputs }
    }

    /// The model.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    /// The input signal.
    pub fn input_signal(&self) -> &U {
        &self.inputs
    }

    /// Calls `with` on the inputs at `time` (on the stack for up to eight inputs).
    #[inline(always)]
    fn with_inputs<R>(&self, time: f64, with: impl FnOnce(&[f64]) -> R) -> R {
        let count = self.model.input_count();
        if count <= STACK_INPUTS {
            let mut buffer = [0.0; STACK_INPUTS];
            self.inputs.inputs_at(time, &mut buffer[..count]);
            with(&buffer[..count])
        } else {
            let mut buffer = vec![0.0; count];
            self.inputs.inputs_at(time, &mut buffer);
            with(&buffer)
        }
    }

    /// Every signal at `(time, state)` into `signals` (one evaluation).
    pub fn signals(&self, time: f64, state: &[f64], signals: &mut [f64]) {
        self.with_inputs(time, |inputs| {
            let n = self.model.state_count();
            let mut derivative = vec![0.0; n];
            self.model.evaluate(state, inputs, &mut derivative, signals);
        })
    }

    /// The inputs at `time` into `inputs`.
    pub fn inputs_at(&self, time: f64, inputs: &mut [f64]) {
        self.inputs.inputs_at(time, inputs)
    }
}

impl<U: InputSignal> OdeSystem for Driven<'_, U> {
    fn dimension(&self) -> usize {
        self.model.state_count()
    }

    fn state_name(&self, index: usize) -> &str {
        self.model
            .state_names()
            .get(index)
            .map_or("?", String::as_str)
    }

    #[inline]
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]) {
        self.with_inputs(time, |inputs| {
            self.model.derivatives(state, inputs, derivative)
        })
    }

    fn jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        self.with_inputs(time, |inputs| {
            self.model.state_jacobian_into(state, inputs, out)
        })
    }
}
