//! Groups of a model's parts evaluated in a frame of their own, with every handle index a
//! constant, and a model evaluated group by group: the fast path of any model built from
//! groups the library knows (a drive chain), whatever else it holds.
//!
//! Contract: a [`PinnedGroup`] holds parts of known types `L` that together own their nodes
//! and read only the model's states, its inputs and their own signals. Its table `T` gives
//! their handles in a *local* layout (the group's states, inputs and signals numbered from 0,
//! generated from a canonical declaration); at construction the group's handles in the model
//! are matched against the table, kind by kind, which gives the map from local to model
//! slots, or a refusal that says where they depart. An evaluation gathers the group's states
//! and inputs into a workspace on the stack, evaluates the parts there with constant indices
//! (elements, then bodies), and scatters the derivatives of the states it owns, the efforts it
//! applied at the nodes it does not own, and the signals other parts read. [`Grouped`] runs
//! a model's groups and the rest of its parts in the model's causal order; its numbers are the
//! model's, up to the order in which a node's efforts are added.

use super::declare::Declared;
use super::error::ModelError;
use super::frame::{Frame, Workspace};
use super::handles::{Slot, SlotKind, SlotRecorder, SlotWriter};
use super::model::Model;
use super::part::{DynPart, ModelScalar};
use super::{PinnedPartList, SlotTable};
use crate::scalar::{Dual64, Scalar, constant};
use core::fmt::Debug;
use core::marker::PhantomData;

/// The ground's slot, in the model and in a group's frame alike: a derivative written there
/// is never read.
const GROUND: Slot = Slot::MAX;
/// The signal slot no model uses ([`super::MAX_SIGNALS`] stops before it).
const SIGNAL_SINK: Slot = Slot::MAX;

/// A group of parts as [`Grouped`] evaluates it.
pub trait PartGroup: Debug + Send + Sync {
    /// The group's name, for messages (`left`).
    fn name(&self) -> &str;
    /// The evaluation positions of its parts in the model, ascending.
    fn positions(&self) -> &[usize];
    /// Evaluates the group on the model's frame, in `f64`.
    fn evaluate_real(&self, frame: &mut Frame<'_, f64>);
    /// Evaluates the group on the model's frame, in dual numbers.
    fn evaluate_dual(&self, frame: &mut Frame<'_, Dual64>);
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn PartGroup>;
}

impl Clone for Box<dyn PartGroup> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// The parts of type list `L` at `positions` of `model`, evaluated in a frame of `STATES`
/// states, `INPUTS` inputs and `SIGNALS` signals whose handle indices are the table `T` (see
/// the module documentation).
#[derive(Debug, Clone)]
pub struct PinnedGroup<L, T, const STATES: usize, const INPUTS: usize, const SIGNALS: usize> {
    parts: L,
    name: String,
    positions: Vec<usize>,
    /// The model's slot of each local state, input and signal.
    state_map: [Slot; STATES],
    input_map: [Slot; INPUTS],
    /// Where each local derivative goes: the model's slot for a state the group owns, the
    /// ground's (a sink) for one it does not.
    derivative_targets: [Slot; STATES],
    /// The nodes the group applies efforts to but does not own: (local, model) slots of
    /// their velocities, whose sums the group's are added to.
    efforts: Vec<(Slot, Slot)>,
    /// Where each local signal goes when the observers' are written: the model's slot.
    all_signals: [Slot; SIGNALS],
    /// Where each goes when only the derivatives are: the model's slot for a signal another
    /// part reads, the sink otherwise.
    read_signals: [Slot; SIGNALS],
    /// Whether another part reads a signal of the group.
    any_read: bool,
    table: PhantomData<T>,
}

/// One kind of slot's map from local to model slots, checked consistent as it is built.
struct SlotMap<const N: usize> {
    map: [Option<Slot>; N],
}

impl<const N: usize> SlotMap<N> {
    fn new() -> Self {
        Self { map: [None; N] }
    }

    /// Maps `local` to `global`; an index beyond the frame or a second, different global
    /// for one local is refused.
    fn insert(&mut self, local: Slot, global: Slot, what: &str) -> Result<(), String> {
        if local == GROUND || global == GROUND {
            return if local == global {
                Ok(())
            } else {
                Err(format!(
                    "{what} {local} of the table is {global} in the model"
                ))
            };
        }
        let slot = self
            .map
            .get_mut(usize::from(local))
            .ok_or_else(|| format!("the table's {what} {local} is beyond the group's {N}"))?;
        match slot {
            Some(earlier) if *earlier != global => Err(format!(
                "the table's {what} {local} is both {earlier} and {global} in the model"
            )),
            _ => {
                *slot = Some(global);
                Ok(())
            }
        }
    }

    /// Every local slot's global one; an unused local slot maps to the ground (reads zero).
    fn finish(&self) -> [Slot; N] {
        self.map.map(|m| m.unwrap_or(GROUND))
    }
}

/// The parts of `model` at `positions`, taken as the list `L`.
fn take_group<L: PinnedPartList>(model: &Model, positions: &[usize]) -> Result<L, ModelError> {
    let all: Vec<&Declared> = model.declared_parts().collect();
    let chosen: Vec<&dyn DynPart> = positions
        .iter()
        .filter_map(|&p| all.get(p).map(|d| d.part.as_ref()))
        .collect();
    let mismatch = |position: usize, expected: &str| ModelError::PartListMismatch {
        position,
        part: positions
            .get(position)
            .and_then(|&p| all.get(p))
            .map_or_else(|| "(none)".to_owned(), |d| d.name.clone()),
        expected: expected.to_owned(),
        model_parts: chosen.len(),
        list_parts: L::LEN,
    };
    if chosen.len() != positions.len() || chosen.len() != L::LEN {
        return Err(mismatch(
            chosen.len().min(L::LEN),
            "a group of the list's length",
        ));
    }
    if positions.windows(2).any(|w| w[0] >= w[1]) {
        return Err(mismatch(0, "ascending positions"));
    }
    L::take(&chosen, 0).map_err(|(at, expected)| mismatch(at, expected))
}

/// The handle indices of the parts of `model` at `positions`, taken as the list `L`, in their
/// visit order: the table of a [`PinnedGroup`] whose frame is `model`'s layout (a canonical
/// declaration of the group).
///
/// # Errors
/// [`ModelError::PartListMismatch`] when the parts there are not `L`'s types.
pub fn group_slots<L: PinnedPartList>(
    model: &Model,
    positions: &[usize],
) -> Result<Vec<u8>, ModelError> {
    let mut recorder = SlotRecorder::default();
    take_group::<L>(model, positions)?.visit_handles(&mut recorder);
    Ok(recorder.slots)
}

impl<L, T, const STATES: usize, const INPUTS: usize, const SIGNALS: usize>
    PinnedGroup<L, T, STATES, INPUTS, SIGNALS>
where
    L: PinnedPartList,
    T: SlotTable,
{
    /// The parts of `model` at the evaluation `positions` (ascending) as a group named
    /// `name`.
    ///
    /// # Errors
    /// [`ModelError::PartListMismatch`] when the parts there are not `L`'s types;
    /// [`ModelError::SlotTableMismatch`] when their handles do not follow the table's layout
    /// (where they depart), when another part applies an effort at a node the group owns, or
    /// when the group reads a signal it does not write.
    pub fn new(model: &Model, positions: Vec<usize>, name: &str) -> Result<Self, ModelError> {
        let all: Vec<&Declared> = model.declared_parts().collect();
        let parts = take_group::<L>(model, &positions)?;
        let refuse = |reason: String| ModelError::SlotTableMismatch {
            table: core::any::type_name::<T>(),
            reason,
        };
        let mut recorder = SlotRecorder::default();
        parts.clone().visit_handles(&mut recorder);
        let table = T::SLOTS;
        if recorder.slots.len() != table.len() {
            return Err(refuse(format!(
                "the group's parts hold {} handle indices and the table {}",
                recorder.slots.len(),
                table.len()
            )));
        }
        let (mut states, mut inputs, mut signals) = (
            SlotMap::<STATES>::new(),
            SlotMap::<INPUTS>::new(),
            SlotMap::<SIGNALS>::new(),
        );
        for (at, ((&global, &kind), &local)) in recorder
            .slots
            .iter()
            .zip(&recorder.kinds)
            .zip(table)
            .enumerate()
        {
            let result = match kind {
                SlotKind::State => states.insert(local, global, "state"),
                SlotKind::Input => inputs.insert(local, global, "input"),
                SlotKind::Signal => signals.insert(local, global, "signal"),
                SlotKind::Flag if local == global => Ok(()),
                SlotKind::Flag => Err(format!(
                    "flag {at} is {global} in the group and {local} in the table"
                )),
            };
            result.map_err(|reason| refuse(format!("at index {at}: {reason}")))?;
        }
        let (state_map, input_map, signal_map) =
            (states.finish(), inputs.finish(), signals.finish());
        let local_of =
            |map: &[Slot], global: usize| map.iter().position(|&g| usize::from(g) == global);
        let inside = |p: usize| positions.binary_search(&p).is_ok();
        let mut owned = [false; STATES];
        let mut effort = [false; STATES];
        let mut written = Vec::new();
        for (p, declared) in all.iter().enumerate().filter(|(p, _)| inside(*p)) {
            let a = &declared.accesses;
            for &s in &a.derivatives_written {
                let local = local_of(&state_map, s).ok_or_else(|| {
                    refuse(format!(
                        "part {p} writes the derivative of state {s}, outside the group's frame"
                    ))
                })?;
                owned[local] = true;
            }
            for &s in &a.efforts_applied {
                if let Some(local) = local_of(&state_map, s) {
                    effort[local] = true;
                }
            }
            written.extend(a.signals_written.iter().copied());
        }
        for (local, own) in owned.iter().enumerate() {
            if *own {
                effort[local] = false;
            }
        }
        let mut exported = [false; SIGNALS];
        for (p, declared) in all.iter().enumerate() {
            let a = &declared.accesses;
            if inside(p) {
                if let Some(&s) = a.signals_read.iter().find(|s| !written.contains(s)) {
                    return Err(refuse(format!(
                        "the group reads signal {s}, which another part writes"
                    )));
                }
                continue;
            }
            if let Some(&s) = a
                .efforts_applied
                .iter()
                .chain(&a.derivatives_written)
                .find(|&&s| local_of(&state_map, s).is_some_and(|l| owned[l]))
            {
                return Err(refuse(format!(
                    "part `{}` acts on state {s}, which the group owns",
                    declared.name
                )));
            }
            for &s in &a.signals_read {
                if let Some(local) = local_of(&signal_map, s) {
                    exported[local] = true;
                }
            }
        }
        let derivative_targets: [Slot; STATES] =
            core::array::from_fn(|k| if owned[k] { state_map[k] } else { GROUND });
        let efforts = (0..STATES)
            .filter(|&k| effort[k])
            .filter_map(|k| Some((Slot::try_from(k).ok()?, state_map[k])))
            .collect();
        let read_signals: [Slot; SIGNALS] = core::array::from_fn(|k| {
            if exported[k] {
                signal_map[k]
            } else {
                SIGNAL_SINK
            }
        });
        let any_read = exported.iter().any(|e| *e);
        Ok(Self {
            parts,
            name: name.to_owned(),
            positions,
            state_map,
            input_map,
            derivative_targets,
            efforts,
            all_signals: signal_map,
            read_signals,
            any_read,
            table: PhantomData,
        })
    }

    /// Gathers, evaluates and scatters (see the module documentation).
    #[inline(always)]
    fn run<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let mut state = [constant::<S>(0.0); STATES];
        for (value, &global) in state.iter_mut().zip(&self.state_map) {
            *value = frame.state_slot(global);
        }
        let mut inputs = [constant::<S>(0.0); INPUTS];
        for (value, &global) in inputs.iter_mut().zip(&self.input_map) {
            *value = frame.input_slot(global);
        }
        let outputs = frame.outputs();
        let mut work = Workspace::filled(constant::<S>(0.0));
        let mut local = work.fixed_frame(&state, &inputs, outputs);
        let mut table = SlotWriter {
            slots: T::SLOTS,
            at: 0,
        };
        self.parts.evaluate_pinned(&mut local, &mut table);
        let mut derivative = [constant::<S>(0.0); STATES];
        local.copy_fixed_derivatives(&mut derivative);
        let signals: [S; SIGNALS] = local.fixed_signals();
        for (&value, &global) in derivative.iter().zip(&self.derivative_targets) {
            frame.set_derivative_slot(global, value);
        }
        for &(at, global) in &self.efforts {
            frame.add_derivative_slot(global, derivative[usize::from(at) % STATES]);
        }
        let targets = match (outputs, self.any_read) {
            (true, _) => &self.all_signals,
            (false, true) => &self.read_signals,
            (false, false) => return,
        };
        for (&value, &global) in signals.iter().zip(targets) {
            frame.set_signal_slot(global, value);
        }
    }
}

impl<L, T, const STATES: usize, const INPUTS: usize, const SIGNALS: usize> PartGroup
    for PinnedGroup<L, T, STATES, INPUTS, SIGNALS>
where
    L: PinnedPartList,
    T: SlotTable,
{
    fn name(&self) -> &str {
        &self.name
    }
    fn positions(&self) -> &[usize] {
        &self.positions
    }
    fn evaluate_real(&self, frame: &mut Frame<'_, f64>) {
        self.run(frame)
    }
    fn evaluate_dual(&self, frame: &mut Frame<'_, Dual64>) {
        self.run(frame)
    }
    fn clone_box(&self) -> Box<dyn PartGroup> {
        Box::new(self.clone())
    }
}

/// One step of a grouped evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Step {
    /// A group, at its first part's position.
    Group(usize),
    /// A part of no group, dispatched dynamically.
    Part(usize),
}

/// A model evaluated group by group (see the module documentation).
#[derive(Debug, Clone)]
pub struct Grouped {
    model: Model,
    groups: Vec<Box<dyn PartGroup>>,
    plan: Vec<Step>,
}

impl Grouped {
    /// `model` evaluated with `groups` for their parts and part by part elsewhere.
    ///
    /// # Errors
    /// [`ModelError::SlotTableMismatch`] for two groups holding one part.
    pub fn new(model: Model, groups: Vec<Box<dyn PartGroup>>) -> Result<Self, ModelError> {
        let count = model.declared_parts().count();
        let mut owner: Vec<Option<usize>> = vec![None; count];
        for (g, group) in groups.iter().enumerate() {
            for &p in group.positions() {
                match owner.get_mut(p) {
                    Some(slot @ None) => *slot = Some(g),
                    _ => {
                        return Err(ModelError::SlotTableMismatch {
                            table: "groups",
                            reason: format!(
                                "part {p} is held by the group `{}` and another, or by none of \
                                 the model's",
                                group.name()
                            ),
                        });
                    }
                }
            }
        }
        let mut plan = Vec::with_capacity(count);
        let mut started = vec![false; groups.len()];
        for (p, held) in owner.iter().enumerate() {
            match held {
                Some(g) if !started[*g] => {
                    started[*g] = true;
                    plan.push(Step::Group(*g));
                }
                Some(_) => {}
                None => plan.push(Step::Part(p)),
            }
        }
        Ok(Self {
            model,
            groups,
            plan,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The groups.
    pub fn groups(&self) -> impl Iterator<Item = &dyn PartGroup> {
        self.groups.iter().map(|g| g.as_ref())
    }

    /// Every step on `frame`.
    #[inline(always)]
    fn run<S: ModelScalar + GroupScalar>(&self, frame: &mut Frame<'_, S>) {
        for step in &self.plan {
            match *step {
                Step::Group(g) => {
                    if let Some(group) = self.groups.get(g) {
                        S::run_group(group.as_ref(), frame);
                    }
                }
                Step::Part(p) => self.model.run_part(p, frame),
            }
        }
    }

    /// As [`Model::evaluate`].
    pub fn evaluate<S: ModelScalar + GroupScalar>(
        &self,
        state: &[S],
        inputs: &[S],
        derivative: &mut [S],
        signals: &mut [S],
    ) {
        self.model
            .evaluate_with(state, inputs, derivative, Some(signals), |frame| {
                self.run(frame);
                self.model.run_audit(frame);
            });
    }

    /// As [`Model::derivatives`].
    #[inline]
    pub fn derivatives(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) {
        self.model
            .evaluate_with(state, inputs, derivative, None, |frame| {
                self.run(frame);
                self.model.run_audit(frame);
            });
    }

    /// As [`Model::state_jacobian_into`].
    pub fn state_jacobian_into(&self, state: &[f64], inputs: &[f64], out: &mut [f64]) -> bool {
        self.model
            .state_jacobian_with(state, inputs, out, |x, u, dx| {
                self.model.evaluate_with(x, u, dx, None, |frame| {
                    self.run(frame);
                    self.model.run_audit(frame);
                })
            })
    }
}

/// The scalars a group evaluates in.
pub trait GroupScalar: Scalar {
    /// Runs `group` on `frame` in this scalar.
    fn run_group(group: &dyn PartGroup, frame: &mut Frame<'_, Self>);
}

impl GroupScalar for f64 {
    #[inline(always)]
    fn run_group(group: &dyn PartGroup, frame: &mut Frame<'_, Self>) {
        group.evaluate_real(frame)
    }
}

impl GroupScalar for Dual64 {
    #[inline(always)]
    fn run_group(group: &dyn PartGroup, frame: &mut Frame<'_, Self>) {
        group.evaluate_dual(frame)
    }
}
