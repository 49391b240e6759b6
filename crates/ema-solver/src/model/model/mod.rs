//! A built model: its vectors' names, its parts in causal order, and what follows from the
//! declaration — evaluation in `f64` or dual numbers, exact Jacobians, energy terms, the
//! structural states, the simplified and cut variants, and the linear model.
//!
//! `f(x, u)` is one pass over the parts: elements (in the order their signals require) apply
//! efforts to nodes and write signals, then bodies turn the summed efforts into derivatives.
//! A dual-number pass with the seed `eⱼ` on state (or input) `j` gives column `j` of the exact
//! Jacobians `∂f/∂x`, `∂f/∂u` and of every signal, `∂y/∂x`, `∂y/∂u`.

use super::error::ModelError;
use super::frame::{Frame, MAX_INPUTS, MAX_STATES};
use super::handles::{Input, Quantity, Signal, StateId, StateInfo, StateKind, slot};
use super::part::{
    DynPart, Energy, EnergyStore, MAX_POWER_TERMS, ModelScalar, Part, PowerKind, PowerTerm, Role,
    Simplification, Simplifications, Smoothness,
};
use super::probe::{self, PartAccesses, ProbedPart};
use crate::linear::{EnergyTerm, StateSpace};
use crate::scalar::{Dual64, Probe, Scalar, constant};
use faer::Mat;

/// A part as declared: its full instance name and the part.
#[derive(Debug, Clone)]
pub(crate) struct Declared {
    pub(crate) name: String,
    pub(crate) part: Box<dyn DynPart>,
    /// Position in the declaration (the evaluation order may differ).
    pub(crate) declared_at: usize,
    /// What it read and wrote in the build's probe.
    pub(crate) accesses: PartAccesses,
    /// The parameter set its parameters come from (`""`: the shared one).
    pub(crate) parameter_set: String,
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
    /// ([`super::Part::observer_signals`]): derivatives-only evaluations then write those too.
    observer_signals_read: bool,
    /// The energy audit's quadratures, when the model has them.
    audit: Option<Audit>,
}

/// The energy audit of a model: a quadrature state for every power term of every part.
#[derive(Debug, Clone, PartialEq)]
struct Audit {
    parts: Vec<AuditedPart>,
    terms: Vec<AuditTerm>,
}

/// A part's power terms and the quadrature state each is added to.
#[derive(Debug, Clone, PartialEq)]
struct AuditedPart {
    /// Index in evaluation order.
    part: usize,
    /// One per term, in the part's order.
    states: Vec<usize>,
}

/// One power term of a model's energy audit: the term of that name of every part that states
/// it, summed, and integrated in one state.
#[derive(Debug, Clone, PartialEq)]
pub struct AuditTerm {
    /// The term (its name and which way it flows).
    pub term: PowerTerm,
    /// Its quadrature state `energy_{name}` (J).
    pub state: usize,
    /// The parts that state it, by their full names.
    pub parts: Vec<String>,
}

/// A part's power balance at one operating point, W: `supplied + port − dissipated` equals
/// `stored_rate` for a part whose equations conserve energy as they state.
#[derive(Debug, Clone, PartialEq)]
pub struct PartPowerBalance {
    /// The part's full instance name.
    pub part: String,
    /// Sum of its supplied power terms.
    pub supplied: f64,
    /// Sum of its dissipated power terms.
    pub dissipated: f64,
    /// Power its nodes give it: `−Σ effort·velocity` over the efforts an element applies,
    /// `Σ (summed effort)·velocity` over a body's nodes.
    pub port: f64,
    /// `d/dt` of its [`super::Part::stored_energy`] along the model's own derivatives.
    pub stored_rate: f64,
}

impl PartPowerBalance {
    /// `supplied + port − dissipated − stored_rate`: zero up to round-off.
    pub fn residual(&self) -> f64 {
        self.supplied + self.port - self.dissipated - self.stored_rate
    }

    /// The largest of the balance's terms in magnitude: the scale of its round-off.
    pub fn scale(&self) -> f64 {
        [self.supplied, self.dissipated, self.port, self.stored_rate]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

/// `local` named after the part `part`: `motor` and `copper` give `motor_copper`; a part named
/// by its scope (``, `left.`) gives `copper`, `left.copper`.
pub(crate) fn part_local_name(part: &str, local: &str) -> String {
    if local.is_empty() {
        part.to_owned()
    } else if part.is_empty() || part.ends_with('.') {
        format!("{part}{local}")
    } else {
        format!("{part}_{local}")
    }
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
fn observer_signals_read(parts: &[Declared]) -> bool {
    let observed: Vec<usize> = parts
        .iter()
        .flat_map(|p| p.part.observer_signals())
        .collect();
    !observed.is_empty()
        && parts
            .iter()
            .flat_map(|p| p.part.signals_read())
            .any(|read| observed.contains(&read))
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
        let observer_signals_read = observer_signals_read(&parts);
        Self {
            states,
            state_names,
            signals,
            inputs,
            parts,
            aliases,
            observer_signals_read,
            audit: None,
        }
    }

    /// Evaluates every part alone in the recording scalar and checks what it did against
    /// what it declared (see [`super::probe`]); records the accesses for later use.
    pub(crate) fn probe(&mut self) -> Result<(), ModelError> {
        let n = self.state_count();
        let state: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + (i % 7) as f64)).collect();
        let inputs = vec![0.5; self.input_count()];
        let mut derivative = vec![0.0; n];
        let mut signals = vec![0.0; self.signal_count()];
        self.evaluate(&state, &inputs, &mut derivative, &mut signals);
        let lift = |v: &[f64]| {
            v.iter()
                .map(|&x| probe::probe_value(x))
                .collect::<Vec<Probe>>()
        };
        let (x, u, s) = (lift(&state), lift(&inputs), lift(&signals));
        for declared in &mut self.parts {
            let part = declared.part.as_ref();
            let log = super::frame::recorded(|| {
                Probe::with_workspace(|work| {
                    let mut frame = work.frame_with_signals(&x, &u, &s);
                    Probe::run(part, &mut frame);
                });
            });
            declared.accesses = PartAccesses::from_log(&log);
        }
        let probed: Vec<ProbedPart<'_>> = self
            .parts
            .iter()
            .map(|d| ProbedPart {
                name: &d.name,
                role: d.part.role(),
                declared_read: d.part.signals_read(),
                declared_written: d.part.signals_written(),
                accesses: &d.accesses,
            })
            .collect();
        probe::check(&probed, &self.states, &self.signals)
    }

    /// What each part read and wrote when the model was built, with its name, in evaluation
    /// order.
    pub fn part_accesses(&self) -> impl Iterator<Item = (&str, &PartAccesses)> {
        self.parts.iter().map(|p| (p.name.as_str(), &p.accesses))
    }

    /// Whether derivatives-only evaluations must write the observers' signals too (see
    /// [`super::Part::observer_signals`]).
    pub(crate) fn observer_signals_read(&self) -> bool {
        self.observer_signals_read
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

    /// The declared parts, in evaluation order.
    pub(crate) fn declared_parts(&self) -> impl ExactSizeIterator<Item = &Declared> {
        self.parts.iter()
    }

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

    /// The evaluation positions of the parts declared at `declared` (declaration indices, as
    /// [`super::ModelBuilder::part_count`] counts them), ascending.
    pub fn evaluation_positions(&self, declared: core::ops::Range<usize>) -> Vec<usize> {
        self.parts
            .iter()
            .enumerate()
            .filter(|(_, p)| declared.contains(&p.declared_at))
            .map(|(i, _)| i)
            .collect()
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
        crate::names::nearest_name(name, self.names())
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
    fn run_parts<S: ModelScalar>(&self, frame: &mut Frame<'_, S>) {
        for declared in &self.parts {
            S::run(declared.part.as_ref(), frame);
        }
        if let Some(audit) = &self.audit {
            self.integrate_powers(audit, frame);
        }
    }

    /// Adds every part's power terms to the rates of their quadrature states.
    fn integrate_powers<S: ModelScalar>(&self, audit: &Audit, frame: &mut Frame<'_, S>) {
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

    /// The parts whose energy exchange the audit cannot see: each applies efforts at nodes
    /// (so exchanges power with them) but states no power term ([`super::Part::power_terms`])
    /// and no energy store ([`super::Part::energy`]). What they exchange shows in the audit's
    /// residual; a part states its power to be audited.
    pub fn unaudited_parts(&self) -> impl Iterator<Item = &str> {
        self.parts
            .iter()
            .filter(|p| {
                !p.accesses.efforts_applied.is_empty()
                    && p.part.power_terms().is_empty()
                    && p.part.energy().is_empty()
            })
            .map(|p| p.name.as_str())
    }

    /// Whether the model carries the energy audit's quadratures.
    pub fn has_energy_audit(&self) -> bool {
        self.audit.is_some()
    }

    /// The model with its energy audit: for every name of a power term its parts state
    /// ([`super::Part::power_terms`]), a state `energy_{name}` (J) integrating the sum of that
    /// term over the parts. With [`Model::stored_energies`] the balance `Σ supplied =
    /// Σ dissipated + Δ stored` then holds up to the integration error, for whatever parts the
    /// model has, in as many states as there are names (a dozen for any number of chains).
    ///
    /// # Errors
    /// [`ModelError::DuplicateName`] when a quadrature's name is taken, or a name is stated
    /// both supplied and dissipated; [`ModelError::InvalidName`] for a part stating more than
    /// [`MAX_POWER_TERMS`] terms; [`ModelError::TooLarge`] beyond the workspace.
    pub fn with_energy_audit(&self) -> Result<Model, ModelError> {
        if self.audit.is_some() {
            return Ok(self.clone());
        }
        let mut model = self.clone();
        let mut terms: Vec<AuditTerm> = Vec::new();
        let mut parts = Vec::new();
        for (index, declared) in self.parts.iter().enumerate() {
            let stated = declared.part.power_terms();
            if stated.is_empty() {
                continue;
            }
            if stated.len() > MAX_POWER_TERMS {
                return Err(ModelError::InvalidName {
                    name: declared.name.clone(),
                    reason: format!(
                        "a part states at most {MAX_POWER_TERMS} power terms; it states {}",
                        stated.len()
                    ),
                });
            }
            let mut states = Vec::with_capacity(stated.len());
            for term in stated {
                let at = match terms.iter().position(|t| t.term.name == term.name) {
                    Some(at) if terms[at].term.kind != term.kind => {
                        return Err(ModelError::DuplicateName {
                            name: format!(
                                "power term `{}` (stated supplied by one part and dissipated by \
                                 another: give them distinct names)",
                                term.name
                            ),
                        });
                    }
                    Some(at) => at,
                    None => {
                        let name = format!("energy_{}", term.name);
                        if model.names().any(|n| n == name) {
                            return Err(ModelError::DuplicateName { name });
                        }
                        model.state_names.push(name.clone());
                        model.states.push(StateInfo {
                            name,
                            kind: StateKind::Energy,
                        });
                        terms.push(AuditTerm {
                            term,
                            state: model.states.len() - 1,
                            parts: Vec::new(),
                        });
                        terms.len() - 1
                    }
                };
                if !terms[at].parts.contains(&declared.name) {
                    terms[at].parts.push(declared.name.clone());
                }
                states.push(terms[at].state);
            }
            parts.push(AuditedPart {
                part: index,
                states,
            });
        }
        if model.states.len() > MAX_STATES {
            return Err(ModelError::TooLarge {
                what: "states",
                count: model.states.len(),
                capacity: MAX_STATES,
            });
        }
        model.audit = Some(Audit { parts, terms });
        // The power terms read the signals observers read too.
        model.observer_signals_read = true;
        Ok(model)
    }

    /// The energy audit's terms with their quadrature states (empty without the audit).
    pub fn audit_terms(&self) -> Vec<AuditTerm> {
        self.audit
            .as_ref()
            .map(|audit| audit.terms.clone())
            .unwrap_or_default()
    }

    /// The energy each part holds at `(state, inputs)` ([`super::Part::stored_energy`]), J,
    /// with the part's full name, in evaluation order.
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] for vectors of the wrong length.
    pub fn stored_energies(
        &self,
        state: &[f64],
        inputs: &[f64],
    ) -> Result<Vec<(String, f64)>, ModelError> {
        self.check_lengths(state, inputs)?;
        let mut energies = Vec::with_capacity(self.parts.len());
        f64::with_workspace(|work| {
            let mut frame = work.frame(state, inputs, true);
            self.run_parts(&mut frame);
            for declared in &self.parts {
                energies.push((
                    declared.name.clone(),
                    declared.part.stored_energy_real(&frame),
                ));
            }
        });
        Ok(energies)
    }

    /// Every part's power balance at `(state, inputs)` (see [`PartPowerBalance`]): the
    /// pointwise identity behind the energy audit, part by part, with the stored energy's rate
    /// exact (a dual number along the model's own derivatives).
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] for vectors of the wrong length.
    pub fn power_balance(
        &self,
        state: &[f64],
        inputs: &[f64],
    ) -> Result<Vec<PartPowerBalance>, ModelError> {
        self.check_lengths(state, inputs)?;
        let n = self.state_count();
        let mut derivative = vec![0.0; n];
        let mut signals = vec![0.0; self.signal_count()];
        self.evaluate(state, inputs, &mut derivative, &mut signals);
        // The efforts summed at every node once the elements ran.
        let mut efforts = vec![0.0; n];
        let mut powers: Vec<(f64, f64)> = Vec::with_capacity(self.parts.len());
        f64::with_workspace(|work| {
            let mut frame = work.frame(state, inputs, true);
            for declared in self.parts.iter().filter(|d| d.part.role() == Role::Element) {
                declared.part.evaluate_real(&mut frame);
            }
            for (i, e) in efforts.iter_mut().enumerate() {
                *e = frame.derivative_at(i);
            }
            for declared in self.parts.iter().filter(|d| d.part.role() == Role::Body) {
                declared.part.evaluate_real(&mut frame);
            }
            let mut buffer = [0.0; MAX_POWER_TERMS];
            for declared in &self.parts {
                let terms = declared.part.power_terms();
                let count = terms.len().min(MAX_POWER_TERMS);
                buffer[..count].fill(0.0);
                declared.part.powers_real(&frame, &mut buffer[..count]);
                let (mut supplied, mut dissipated) = (0.0, 0.0);
                for (term, value) in terms.iter().zip(&buffer[..count]) {
                    match term.kind {
                        PowerKind::Supplied => supplied += value,
                        PowerKind::Dissipated => dissipated += value,
                    }
                }
                powers.push((supplied, dissipated));
            }
        });
        let mut balances = Vec::with_capacity(self.parts.len());
        for (declared, (supplied, dissipated)) in self.parts.iter().zip(powers) {
            let accesses = &declared.accesses;
            let port = match declared.part.role() {
                Role::Body => accesses
                    .net_efforts_read
                    .iter()
                    .map(|&slot| efforts[slot] * state[slot])
                    .sum(),
                Role::Element => {
                    let mut port = 0.0;
                    f64::with_workspace(|work| {
                        let mut frame = work.frame_with_signals(state, inputs, &signals);
                        declared.part.evaluate_real(&mut frame);
                        port = -accesses
                            .efforts_applied
                            .iter()
                            .map(|&slot| frame.derivative_at(slot) * state[slot])
                            .sum::<f64>();
                    });
                    port
                }
            };
            let stored_rate = self.stored_rate(declared.part.as_ref(), state, inputs, &derivative);
            balances.push(PartPowerBalance {
                part: declared.name.clone(),
                supplied,
                dissipated,
                port,
                stored_rate,
            });
        }
        Ok(balances)
    }

    /// `dE/dt = ∇E·f` of `part`'s stored energy: one dual-number evaluation seeded with the
    /// derivatives `derivative`.
    fn stored_rate(
        &self,
        part: &dyn DynPart,
        state: &[f64],
        inputs: &[f64],
        derivative: &[f64],
    ) -> f64 {
        let x: Vec<Dual64> = state
            .iter()
            .zip(derivative)
            .map(|(&v, &d)| Dual64::new(v, d))
            .collect();
        let u: Vec<Dual64> = inputs.iter().map(|&v| Dual64::from_re(v)).collect();
        let mut rate = f64::NAN;
        Dual64::with_workspace(|work| {
            let mut frame = work.frame(&x, &u, true);
            for declared in &self.parts {
                declared.part.evaluate_dual(&mut frame);
            }
            rate = part.stored_energy_dual(&frame).eps;
        });
        rate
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

    /// The simplifications its parts honour ([`super::Part::simplifications`]), each once,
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
        if let Some(audit) = &mut model.audit {
            for audited in &mut audit.parts {
                if audited.part > writer {
                    audited.part += 1;
                }
            }
        }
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
                accesses: PartAccesses::default(),
                parameter_set: String::new(),
            },
        );
        model.observer_signals_read = observer_signals_read(&model.parts);
        Ok(model)
    }

    /// The energy stores of every part with their full names (`left.contact`): the kinetic
    /// ones first, then the strain ones, each in declaration order.
    pub fn energy_stores(&self) -> Vec<(String, EnergyStore)> {
        let mut stores: Vec<(bool, usize, String, EnergyStore)> = Vec::new();
        for declared in &self.parts {
            for Energy { name, store } in declared.part.energy() {
                let full = part_local_name(&declared.name, name);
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
    /// Every key the parts read as a [`super::Parameter`], scoped by the parameter set each
    /// part read (`right.prsm.coulomb_torque`; the shared set's unscoped), each once, in
    /// declaration order: the keys the model can be differentiated by exactly.
    pub fn parameter_keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = Vec::new();
        let mut parts: Vec<&Declared> = self.parts.iter().collect();
        parts.sort_by_key(|p| p.declared_at);
        for declared in parts {
            let mut part = declared.part.clone();
            part.visit_parameters(&mut |local, _| {
                let key = scoped_key(&declared.parameter_set, local);
                if !keys.contains(&key) {
                    keys.push(key);
                }
            });
        }
        keys
    }

    /// The parts (full instance names) that read `key` as a [`super::Parameter`].
    pub fn parameter_readers(&self, key: &str) -> Vec<String> {
        let mut readers = Vec::new();
        for declared in &self.parts {
            let mut part = declared.part.clone();
            let mut reads = false;
            part.visit_parameters(&mut |local, _| {
                reads |= scoped_key(&declared.parameter_set, local) == key;
            });
            if reads {
                readers.push(declared.name.clone());
            }
        }
        readers
    }

    /// The model with the tangent `tangent` on every [`super::Parameter`] read under `key`
    /// and zero on every other: a dual-number evaluation of it differentiates by `key` too.
    ///
    /// # Errors
    /// [`ModelError::NotAParameter`] when no part reads `key` as a parameter (listing the
    /// keys that are).
    pub fn with_parameter_tangent(&self, key: &str, tangent: f64) -> Result<Model, ModelError> {
        self.with_parameter_tangents(&[(key.to_owned(), tangent)])
    }

    /// The model with the tangent of each `(key, tangent)` of `seeds` in its own lane, the
    /// first in lane 0 (at most [`crate::scalar::TANGENT_LANES`]), zero on every other
    /// parameter: one [`crate::scalar::DualLanes`] evaluation differentiates by them all.
    ///
    /// # Errors
    /// [`ModelError::NotAParameter`] for a key no part reads as a parameter (listing the keys
    /// that are); [`ModelError::TooLarge`] for more seeds than lanes.
    pub fn with_parameter_tangents(&self, seeds: &[(String, f64)]) -> Result<Model, ModelError> {
        if seeds.len() > crate::scalar::TANGENT_LANES {
            return Err(ModelError::TooLarge {
                what: "seeded parameters",
                count: seeds.len(),
                capacity: crate::scalar::TANGENT_LANES,
            });
        }
        let mut model = self.clone();
        let mut found = vec![false; seeds.len()];
        for declared in &mut model.parts {
            let set = declared.parameter_set.clone();
            declared.part.visit_parameters(&mut |local, parameter| {
                let key = scoped_key(&set, local);
                *parameter = match seeds.iter().position(|(k, _)| *k == key) {
                    Some(lane) => {
                        found[lane] = true;
                        parameter.seeded(seeds[lane].1, lane as u8)
                    }
                    None => parameter.seeded(0.0, 0),
                };
            });
        }
        match found.iter().position(|f| !f) {
            None => Ok(model),
            Some(missing) => Err(ModelError::NotAParameter {
                key: seeds[missing].0.clone(),
                keys: self.parameter_keys(),
            }),
        }
    }
}

/// `local` in the parameter set `set` (`right.prsm.lead`; the shared set's unscoped).
fn scoped_key(set: &str, local: &str) -> String {
    if set.is_empty() {
        local.to_owned()
    } else {
        format!("{set}.{local}")
    }
}
