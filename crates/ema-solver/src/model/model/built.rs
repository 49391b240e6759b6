//! The built model: its vectors' names, its parts in causal order (as declared, with what
//! each read and wrote in the build's probe), and the names it answers to.

use super::audit_layout::Audit;
use crate::model::error::ModelError;
use crate::model::handles::{Quantity, StateInfo};
use crate::model::part::{DynPart, ModelScalar, Role};
use crate::model::probe::{self, PartAccesses, ProbedPart};
use crate::params::Unit;
use crate::scalar::Probe;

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

/// Inputs held on the stack up to this count.
pub(crate) const STACK_INPUTS: usize = 8;

/// A declared, checked model (see the module documentation). Build one with
/// [`crate::model::ModelBuilder`].
#[derive(Debug, Clone)]
pub struct Model {
    pub(super) states: Vec<StateInfo>,
    pub(super) state_names: Vec<String>,
    pub(super) signals: Vec<String>,
    pub(super) signal_units: Vec<Unit>,
    pub(super) inputs: Vec<String>,
    pub(super) input_units: Vec<Unit>,
    pub(super) parts: Vec<Declared>,
    pub(super) aliases: Vec<(String, Quantity)>,
    /// Whether a part reads a signal another part writes for observers only
    /// ([`crate::model::Part::observer_signals`]): derivatives-only evaluations then write
    /// those too.
    pub(super) observer_signals_read: bool,
    /// The energy audit's quadratures, when the model has them.
    pub(super) audit: Option<Audit>,
}

/// Whether any part reads a signal that a part writes for observers only.
pub(super) fn observer_signals_read(parts: &[Declared]) -> bool {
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
        (signals, signal_units): (Vec<String>, Vec<Unit>),
        (inputs, input_units): (Vec<String>, Vec<Unit>),
        parts: Vec<Declared>,
        aliases: Vec<(String, Quantity)>,
    ) -> Self {
        let state_names = states.iter().map(|s| s.name.clone()).collect();
        let observer_signals_read = observer_signals_read(&parts);
        Self {
            states,
            state_names,
            signals,
            signal_units,
            inputs,
            input_units,
            parts,
            aliases,
            observer_signals_read,
            audit: None,
        }
    }

    /// Evaluates every part alone in the recording scalar and checks what it did against
    /// what it declared (see [`crate::model::probe`]); records the accesses for later use.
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
            let log = crate::model::frame::recorded(|| {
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
    /// [`crate::model::Part::observer_signals`]).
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

    /// The states' names, kinds and units, in vector order.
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

    /// The signals' SI units (`N`, `A`; dimensionless for a pure number), in vector order:
    /// those of the quantities they were declared with.
    pub fn signal_units(&self) -> &[Unit] {
        &self.signal_units
    }

    /// The inputs' SI units, in vector order: those of the quantities they were declared with.
    pub fn input_units(&self) -> &[Unit] {
        &self.input_units
    }

    /// The declared parts, in evaluation order.
    pub(crate) fn declared_parts(&self) -> impl ExactSizeIterator<Item = &Declared> {
        self.parts.iter()
    }

    /// The evaluation positions of the parts declared at `declared` (declaration indices, as
    /// [`crate::model::ModelBuilder::part_count`] counts them), ascending.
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

    pub(super) fn nearest_name(&self, name: &str) -> Option<String> {
        crate::names::nearest_name(name, self.names())
    }

    /// Whether some part of the given role exists (a model of springs alone has no body).
    pub fn has_role(&self, role: Role) -> bool {
        self.parts.iter().any(|p| p.part.role() == role)
    }
}
