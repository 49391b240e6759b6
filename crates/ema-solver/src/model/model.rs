//! A built model: its vectors' names, its parts in causal order, and what follows from the
//! declaration — evaluation in `f64` or dual numbers, exact Jacobians, energy terms, the
//! structural states, the simplified and cut variants, and the linear model.
//!
//! `f(x, u)` is one pass over the parts: elements (in the order their signals require) apply
//! efforts to nodes and write signals, then bodies turn the summed efforts into derivatives.
//! A dual-number pass with the seed `eⱼ` on state (or input) `j` gives column `j` of the exact
//! Jacobians `∂f/∂x`, `∂f/∂u` and of every signal, `∂y/∂x`, `∂y/∂u`.

use super::declare::Declared;
use super::error::ModelError;
use super::frame::{Frame, MAX_INPUTS};
use super::handles::{Input, Quantity, Signal, slot};
use super::part::{
    DynPart, Energy, EnergyStore, ModelScalar, Part, Role, Simplifications, Smoothness,
};
use crate::linear::{EnergyTerm, StateSpace};
use crate::scalar::{Dual64, Scalar, constant};
use faer::Mat;

/// What a state is, for selecting states (the structural model keeps positions and velocities
/// of translational nodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateKind {
    /// Position of a translational node, m.
    Position,
    /// Velocity of a translational node, m/s.
    Velocity,
    /// Angle of a rotational node, rad.
    Angle,
    /// Speed of a rotational node, rad/s.
    AngularSpeed,
    /// Anything else (a current, an integrator, a filter).
    Other,
}

/// A state's name and kind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateInfo {
    /// Full name (`left.rod_position`).
    pub name: String,
    /// What it is.
    pub kind: StateKind,
}

/// States of the Jacobian's dual-number work vectors on the stack up to this count.
const STACK_STATES: usize = 32;
/// Inputs held on the stack up to this count.
pub(crate) const STACK_INPUTS: usize = 8;

/// A declared, checked model (see the module documentation). Build one with
/// [`super::ModelBuilder`].
#[derive(Debug, Clone)]
pub struct Model {
    states: Vec<StateInfo>,
    state_names: Vec<String>,
    signals: Vec<String>,
    inputs: Vec<String>,
    parts: Vec<Declared>,
    aliases: Vec<(String, Quantity)>,
    /// Whether a part reads a signal another part writes for observers only
    /// ([`super::Part::output_signals`]): derivatives-only evaluations then write those too.
    outputs_read: bool,
}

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

/// A linear model with what the layer noticed about the operating point.
#[derive(Debug, Clone)]
pub struct Linearisation {
    /// `A, B, C, D` with the model's names.
    pub model: StateSpace,
    /// Differentiable, but worth knowing (a part, and why).
    pub cautions: Vec<(String, String)>,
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

/// Whether any part reads a signal that a part writes for observers only.
fn outputs_read(parts: &[Declared]) -> bool {
    let outputs: Vec<usize> = parts.iter().flat_map(|p| p.part.output_signals()).collect();
    !outputs.is_empty()
        && parts
            .iter()
            .flat_map(|p| p.part.signals_read())
            .any(|read| outputs.contains(&read))
}

impl Model {
    pub(crate) fn assemble(
        states: Vec<StateInfo>,
        signals: Vec<String>,
        inputs: Vec<String>,
        parts: Vec<Declared>,
        aliases: Vec<(String, Quantity)>,
    ) -> Self {
        let state_names = states.iter().map(|s| s.name.clone()).collect();
        let outputs_read = outputs_read(&parts);
        Self {
            states,
            state_names,
            signals,
            inputs,
            parts,
            aliases,
            outputs_read,
        }
    }

    /// Whether derivatives-only evaluations must write the observers' signals too (see
    /// [`super::Part::output_signals`]).
    pub(crate) fn outputs_read(&self) -> bool {
        self.outputs_read
    }

    pub(crate) fn with_aliases(mut self, aliases: Vec<(String, Quantity)>) -> Self {
        self.aliases = aliases;
        self
    }

    /// Number of states.
    pub fn state_count(&self) -> usize {
        self.states.len()
    }

    /// Number of signals.
    pub fn signal_count(&self) -> usize {
        self.signals.len()
    }

    /// Number of inputs.
    pub fn input_count(&self) -> usize {
        self.inputs.len()
    }

    /// The states' names and kinds, in vector order.
    pub fn states(&self) -> &[StateInfo] {
        &self.states
    }

    /// The states' names, in vector order.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// The signals' names, in vector order.
    pub fn signal_names(&self) -> &[String] {
        &self.signals
    }

    /// The inputs' names, in vector order.
    pub fn input_names(&self) -> &[String] {
        &self.inputs
    }

    /// The parts, in evaluation order.
    pub(crate) fn parts_in_order(&self) -> impl ExactSizeIterator<Item = (&str, &dyn DynPart)> {
        self.parts
            .iter()
            .map(|p| (p.name.as_str(), p.part.as_ref()))
    }

    /// The parts' instance names, in evaluation order.
    pub fn part_names(&self) -> impl Iterator<Item = &str> {
        self.parts.iter().map(|p| p.name.as_str())
    }

    /// The quantity called `name` (a state, a signal, an input or an alias).
    ///
    /// # Errors
    /// [`ModelError::UnknownName`] with the nearest name the model has.
    pub fn quantity(&self, name: &str) -> Result<Quantity, ModelError> {
        if let Some(i) = self.state_names.iter().position(|n| n == name) {
            return Ok(Quantity::State(i));
        }
        if let Some(i) = self.signals.iter().position(|n| n == name) {
            return Ok(Quantity::Signal(i));
        }
        if let Some(i) = self.inputs.iter().position(|n| n == name) {
            return Ok(Quantity::Input(i));
        }
        if let Some((_, q)) = self.aliases.iter().find(|(a, _)| a == name) {
            return Ok(*q);
        }
        Err(ModelError::UnknownName {
            name: name.to_owned(),
            suggestion: self.nearest_name(name),
        })
    }

    /// The index of the state called `name`.
    ///
    /// # Errors
    /// [`ModelError::UnknownName`] when the model has no state of that name.
    pub fn state_index(&self, name: &str) -> Result<usize, ModelError> {
        match self.quantity(name)? {
            Quantity::State(i) => Ok(i),
            _ => Err(ModelError::UnknownName {
                name: format!("{name} (as a state)"),
                suggestion: self.nearest_name(name),
            }),
        }
    }

    /// Every name the model answers to.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.state_names
            .iter()
            .chain(&self.signals)
            .chain(&self.inputs)
            .map(String::as_str)
            .chain(self.aliases.iter().map(|(a, _)| a.as_str()))
    }

    fn nearest_name(&self, name: &str) -> Option<String> {
        self.names()
            .map(|candidate| (edit_distance(name, candidate), candidate))
            .filter(|(d, candidate)| *d <= candidate.len().max(name.len()) / 2)
            .min_by_key(|(d, _)| *d)
            .map(|(_, c)| c.to_owned())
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

    /// Every part on `frame`, in order, dispatched dynamically.
    #[inline(always)]
    fn run_parts<S: ModelScalar>(&self, frame: &mut Frame<'_, S>) {
        for declared in &self.parts {
            S::run(declared.part.as_ref(), frame);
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
        let outputs = signals.is_some() || self.outputs_read;
        S::with_workspace(|work| {
            let mut frame = work.frame(state, inputs, outputs);
            run(&mut frame);
            frame.copy_derivatives(derivative);
            if let Some(signals) = signals {
                frame.copy_signals(signals);
            }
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

    fn check_lengths(&self, state: &[f64], inputs: &[f64]) -> Result<(), ModelError> {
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

    /// The model with every part replaced by its simplified variant where it has one.
    pub fn simplified(&self, simplifications: &Simplifications) -> Model {
        let mut model = self.clone();
        for declared in &mut model.parts {
            if let Some(part) = declared.part.simplified(simplifications) {
                declared.part = part;
            }
        }
        model.outputs_read = outputs_read(&model.parts);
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
        let index = match self.quantity(signal)? {
            Quantity::Signal(i) => i,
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
        model.inputs.push(input.to_owned());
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
            },
        );
        model.outputs_read = outputs_read(&model.parts);
        Ok(model)
    }

    /// The energy stores of every part with their full names (`left.contact`): the kinetic
    /// ones first, then the strain ones, each in declaration order.
    pub fn energy_stores(&self) -> Vec<(String, EnergyStore)> {
        let mut stores: Vec<(bool, usize, String, EnergyStore)> = Vec::new();
        for declared in &self.parts {
            for Energy { name, store } in declared.part.energy() {
                let full = if name.is_empty() {
                    declared.name.clone()
                } else if declared.name.is_empty() || declared.name.ends_with('.') {
                    format!("{}{name}", declared.name)
                } else {
                    format!("{}_{name}", declared.name)
                };
                let strain = matches!(store, EnergyStore::Strain { .. });
                stores.push((strain, declared.declared_at, full, store));
            }
        }
        stores.sort_by_key(|(strain, at, _, _)| (*strain, *at));
        stores
            .into_iter()
            .map(|(_, _, name, store)| (name, store))
            .collect()
    }

    /// The energy terms of [`crate::linear::modal_analysis`] for a linear model whose states
    /// carry this model's names (possibly a subset: a store's terms on absent states are
    /// dropped, a kinetic term on an absent velocity is left out).
    pub fn energy_terms(&self, linear: &StateSpace) -> Vec<EnergyTerm> {
        let index = |state: usize| linear.state_index(&self.state_names[state]).ok();
        let mut terms = Vec::new();
        for (name, store) in self.energy_stores() {
            match store {
                EnergyStore::Kinetic { inertia, velocity } => {
                    if let Some(i) = index(velocity.index()) {
                        terms.push(EnergyTerm::kinetic(&name, inertia, i));
                    }
                }
                EnergyStore::Strain {
                    stiffness,
                    deflection,
                } => {
                    let combination: Vec<(usize, f64)> = deflection
                        .iter()
                        .filter_map(|(s, w)| index(s.index()).map(|i| (i, *w)))
                        .collect();
                    if !combination.is_empty() && stiffness > 0.0 {
                        terms.push(EnergyTerm::strain(&name, stiffness, combination));
                    }
                }
            }
        }
        terms
    }

    /// The states of the structure: positions and velocities of translational nodes (for the
    /// modes with every rotor clamped and every controller state frozen).
    pub fn structural_states(&self) -> Vec<usize> {
        self.states
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s.kind, StateKind::Position | StateKind::Velocity))
            .map(|(i, _)| i)
            .collect()
    }

    /// What every part says about its smoothness at `(state, inputs)`: `(part, note)`.
    pub fn smoothness(
        &self,
        state: &[f64],
        inputs: &[f64],
    ) -> Result<Vec<(String, super::SmoothnessNote)>, ModelError> {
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

    /// Whether some part of the given role exists (a model of springs alone has no body).
    pub fn has_role(&self, role: Role) -> bool {
        self.parts.iter().any(|p| p.part.role() == role)
    }
}

/// Levenshtein distance, for "did you mean" suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != *cb);
            current[j + 1] = substitution.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        previous = current;
    }
    previous[b.len()]
}
