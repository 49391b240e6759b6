//! How a model's right-hand side is evaluated, and which way each model takes: visible, never
//! a silent fallback.
//!
//! Contract: [`Evaluator::new`] picks, for any model, the fastest evaluation that gives the
//! declared model's numbers: the reference's parts with every handle a constant
//! ([`EvaluationPath::PinnedReference`], checked against the declaration at construction), or
//! the model's own part-by-part evaluation ([`EvaluationPath::Declared`]). [`Evaluator::path`]
//! says which was taken and [`Evaluator::path_reason`] why.

use crate::actuator::inputs;
use crate::reference_slots::ReferenceSlots;
use ema_control::{CascadeLoops, PositionSensing};
use ema_motor::MotorPart;
use ema_prsm::ScrewDrivePart;
use ema_solver::model::{Compiled, FixedCompiled, Model, PinnedSlots};
use ema_structure::{AerodynamicPart, MassPart, SpringPart};

/// The parts of [`crate::actuator::reference_model`] in its evaluation order: the chain's
/// elements (anchorage, screw drive, nut–rod, transmission, sensing, loops), the aerodynamic
/// load, then the bodies (rotor, housing, nut, rod, surface).
pub type ReferenceParts = (
    (
        SpringPart,
        ScrewDrivePart,
        SpringPart,
        SpringPart,
        PositionSensing,
        CascadeLoops,
    ),
    AerodynamicPart,
    (MotorPart, MassPart, MassPart, MassPart, MassPart),
);

/// States of the reference model (the pinned evaluation's fixed size).
pub const REFERENCE_STATES: usize = 14;

/// The reference model compiled, with its state and input counts and its handle indices
/// (the table generated from the reference declaration) as constants.
pub(crate) type PinnedReference =
    PinnedSlots<ReferenceParts, ReferenceSlots, REFERENCE_STATES, { inputs::COUNT }>;

/// Which evaluation a model takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvaluationPath {
    /// The reference's part list, statically dispatched, every handle index a constant.
    PinnedReference,
    /// The model's parts one by one, dispatched dynamically.
    Declared,
}

impl std::fmt::Display for EvaluationPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::PinnedReference => "pinned reference (static dispatch, constant handles)",
            Self::Declared => "declared (part by part, dynamic dispatch)",
        })
    }
}

/// The evaluation of one model (see the module documentation).
// The pinned variant is held inline, not boxed: `rhs` then reaches the parts with no pointer
// to follow.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Kind {
    Pinned(PinnedReference),
    Declared(Model),
}

/// A model and the evaluation it takes.
#[derive(Debug, Clone)]
pub struct Evaluator {
    kind: Kind,
    reason: String,
}

impl Evaluator {
    /// The fastest evaluation of `model` that gives its numbers.
    pub fn new(model: Model) -> Self {
        match Compiled::new(model.clone())
            .and_then(FixedCompiled::new)
            .and_then(PinnedReference::new)
        {
            Ok(pinned) => Self {
                kind: Kind::Pinned(pinned),
                reason: "its parts are the reference's, with the reference's handles".into(),
            },
            Err(why) => Self {
                kind: Kind::Declared(model),
                reason: format!("not the reference model: {why}"),
            },
        }
    }

    /// The path taken.
    pub fn path(&self) -> EvaluationPath {
        match self.kind {
            Kind::Pinned(_) => EvaluationPath::PinnedReference,
            Kind::Declared(_) => EvaluationPath::Declared,
        }
    }

    /// Why that path.
    pub fn path_reason(&self) -> &str {
        &self.reason
    }

    /// The declared model.
    pub fn model(&self) -> &Model {
        match &self.kind {
            Kind::Pinned(pinned) => pinned.model(),
            Kind::Declared(model) => model,
        }
    }

    /// `f(x, u)` into `derivative`: as [`Model::derivatives`].
    #[inline]
    pub fn derivatives(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) {
        match &self.kind {
            Kind::Pinned(pinned) => {
                if let (Ok(state), Ok(inputs), Ok(derivative)) = (
                    <&[f64; REFERENCE_STATES]>::try_from(state),
                    <&[f64; inputs::COUNT]>::try_from(inputs),
                    <&mut [f64; REFERENCE_STATES]>::try_from(&mut *derivative),
                ) {
                    pinned.derivatives(state, inputs, derivative);
                } else {
                    // Wrong lengths: the slice evaluation writes NaN.
                    pinned
                        .compiled()
                        .derivatives_out_of_line(state, inputs, derivative);
                }
            }
            Kind::Declared(model) => model.derivatives(state, inputs, derivative),
        }
    }

    /// `f(x, u)` and every signal: as [`Model::evaluate`].
    pub fn evaluate(
        &self,
        state: &[f64],
        inputs: &[f64],
        derivative: &mut [f64],
        signals: &mut [f64],
    ) {
        match &self.kind {
            Kind::Pinned(pinned) => pinned
                .compiled()
                .evaluate(state, inputs, derivative, signals),
            Kind::Declared(model) => model.evaluate(state, inputs, derivative, signals),
        }
    }

    /// The exact `∂f/∂x`, row-major: as [`Model::state_jacobian_into`].
    pub fn state_jacobian_into(&self, state: &[f64], inputs: &[f64], out: &mut [f64]) -> bool {
        match &self.kind {
            Kind::Pinned(pinned) => pinned.compiled().state_jacobian_into(state, inputs, out),
            Kind::Declared(model) => model.state_jacobian_into(state, inputs, out),
        }
    }
}

/// Inputs held on the stack up to this count.
const STACK_INPUTS: usize = 8;

/// A model's evaluation driven by inputs that are functions of time: the ODE the integrators
/// solve, `dx/dt = f(x, u(t))`, with the exact Jacobian, on whichever path the model takes.
#[derive(Debug, Clone)]
pub struct DrivenModel<U> {
    evaluator: Evaluator,
    inputs: U,
}

impl<U: ema_solver::model::InputSignal> DrivenModel<U> {
    /// `evaluator`'s model driven by `inputs`.
    pub fn new(evaluator: Evaluator, inputs: U) -> Self {
        Self { evaluator, inputs }
    }

    /// The evaluation.
    pub fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.evaluator.model()
    }

    /// The inputs.
    pub fn inputs(&self) -> &U {
        &self.inputs
    }

    /// The same evaluation driven by `inputs`.
    pub fn with_inputs(&self, inputs: U) -> Self
    where
        U: Clone,
    {
        Self {
            evaluator: self.evaluator.clone(),
            inputs,
        }
    }

    /// Calls `with` on the inputs at `time` (on the stack for up to eight inputs).
    #[inline(always)]
    pub fn at_time<R>(&self, time: f64, with: impl FnOnce(&[f64]) -> R) -> R {
        let count = self.model().input_count();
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

    /// `f` and every signal at `(time, state)`.
    pub fn evaluate(&self, time: f64, state: &[f64], derivative: &mut [f64], signals: &mut [f64]) {
        self.at_time(time, |inputs| {
            self.evaluator.evaluate(state, inputs, derivative, signals)
        })
    }
}

impl<U: ema_solver::model::InputSignal> ema_solver::system::OdeSystem for DrivenModel<U> {
    fn dimension(&self) -> usize {
        self.model().state_count()
    }

    fn state_name(&self, index: usize) -> &str {
        self.model()
            .state_names()
            .get(index)
            .map_or("?", String::as_str)
    }

    #[inline]
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]) {
        self.at_time(time, |inputs| {
            self.evaluator.derivatives(state, inputs, derivative)
        })
    }

    fn jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        self.at_time(time, |inputs| {
            self.evaluator.state_jacobian_into(state, inputs, out)
        })
    }

    /// The Jacobian with every clearance closed: at rest a nut floats inside its clearance,
    /// and the contact's spring, which sets the fastest mode once the nut is loaded, is not
    /// seen.
    fn stiffest_jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        let closed = self
            .model()
            .simplified(&ema_solver::model::Simplifications {
                clearance_closed: true,
                ..ema_solver::model::Simplifications::NONE
            });
        closed.state_count() == self.model().state_count()
            && self.at_time(time, |inputs| {
                closed.state_jacobian_into(state, inputs, out)
            })
    }
}
