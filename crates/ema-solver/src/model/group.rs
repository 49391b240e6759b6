//! Groups of a model's parts evaluated in a frame of their own, with every handle index a
//! constant, and a model evaluated group by group: the fast path of any model built from
//! groups the library knows (a drive chain), whatever else it holds.
//!
//! Contract: a [`PinnedGroup`] holds parts of known types `L` that together own their nodes
//! and read only the model's states, its inputs and their own signals. Its table `T` gives
//! their handles in a *local* layout generated from a canonical declaration: a few nodes
//! outside the group's block, then its block of states, and its block of signals. At
//! construction the group's handles in the model are matched against the table, kind by kind:
//! the blocks must sit at one base each, the other nodes and the inputs anywhere; a group that
//! departs is refused, saying where. An evaluation writes each part's handles from the table
//! as the block's base plus the constant local index (or the slot found for a node or input)
//! and evaluates the parts in place, elements then bodies. [`Grouped`] runs a model's groups,
//! each at its first part's place, and the rest of its parts in the model's causal order; its
//! numbers are the model's, up to the order in which a node's efforts are added.

use super::error::ModelError;
use super::frame::Frame;
use super::handles::{BasedSlotWriter, Slot, SlotKind, SlotRecorder};
use super::model::{Declared, Model};
use super::part::{DynPart, ModelScalar};
use super::{PinnedPartList, SlotTable};
use crate::scalar::{Dual64, DualLanes, Scalar};
use core::fmt::Debug;
use core::marker::PhantomData;

/// The ground's slot, in the model and in a group's frame alike: a derivative written there
/// is never read.
const GROUND: Slot = Slot::MAX;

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
    /// Evaluates the group on the model's frame, in dual numbers of several tangents.
    fn evaluate_lanes(&self, frame: &mut Frame<'_, DualLanes>);
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn PartGroup>;
}

impl Clone for Box<dyn PartGroup> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// The parts of type list `L` at `positions` of `model`, evaluated in place in the model's
/// frame with the table `T` of local indices (see the module documentation): the local states
/// `0..EXTERNAL` are nodes outside the group's block, found in the model at construction; the
/// others are its block, at a base in the model; the signals are its block too; the `INPUTS`
/// inputs are found in the model.
#[derive(Debug, Clone)]
pub struct PinnedGroup<L, T, const EXTERNAL: usize, const INPUTS: usize> {
    parts: L,
    name: String,
    positions: Vec<usize>,
    state_base: Slot,
    signal_base: Slot,
    external: [Slot; EXTERNAL],
    inputs: [Slot; INPUTS],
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

    /// Maps `local` to `global`; an index beyond the map or a second, different global for
    /// one local is refused.
    fn insert(&mut self, local: Slot, global: Slot, what: &str) -> Result<(), String> {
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

    /// Every local slot's global one (the ground's where the table never names it).
    fn finish(&self) -> [Slot; N] {
        self.map.map(|m| m.unwrap_or(GROUND))
    }
}

/// A block's base, checked the same for every index of the block.
#[derive(Default)]
struct Base {
    base: Option<Slot>,
    last: usize,
}

impl Base {
    /// Records that the block's `offset` is the model's `global`.
    fn insert(&mut self, offset: Slot, global: Slot, what: &str) -> Result<(), String> {
        let base = global.checked_sub(offset).ok_or_else(|| {
            format!("{what} {offset} of the block is {global} in the model, before the block")
        })?;
        match self.base {
            Some(earlier) if earlier != base => Err(format!(
                "the {what}s are not one block: offset {offset} is {global} in the model, \
                 where the block starts at {earlier}"
            )),
            _ => {
                self.base = Some(base);
                self.last = self.last.max(usize::from(global));
                Ok(())
            }
        }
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
/// visit order: the table of a [`PinnedGroup`] whose local layout is `model`'s (a canonical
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

impl<L, T, const EXTERNAL: usize, const INPUTS: usize> PinnedGroup<L, T, EXTERNAL, INPUTS>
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
    /// (where they depart), when another part acts on a state the group owns, or when the
    /// group reads a signal it does not write.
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
        let mut external = SlotMap::<EXTERNAL>::new();
        let mut inputs = SlotMap::<INPUTS>::new();
        let (mut states, mut signals) = (Base::default(), Base::default());
        let first_block = u8::try_from(EXTERNAL).map_err(|_| refuse("a frame too large".into()))?;
        for (at, ((&global, &kind), &local)) in recorder
            .slots
            .iter()
            .zip(&recorder.kinds)
            .zip(table)
            .enumerate()
        {
            let result = match kind {
                SlotKind::State | SlotKind::Signal | SlotKind::Input
                    if local == GROUND || global == GROUND =>
                {
                    if local == global {
                        Ok(())
                    } else {
                        Err(format!("{local} of the table is {global} in the model"))
                    }
                }
                SlotKind::State if local < first_block => external.insert(local, global, "node"),
                SlotKind::State => states.insert(local - first_block, global, "state"),
                SlotKind::Signal => signals.insert(local, global, "signal"),
                SlotKind::Input => inputs.insert(local, global, "input"),
                SlotKind::Flag if local == global => Ok(()),
                SlotKind::Flag => Err(format!(
                    "flag {at} is {global} in the group and {local} in the table"
                )),
            };
            result.map_err(|reason| refuse(format!("at index {at}: {reason}")))?;
        }
        // Every index of a block stays below the ground's (base plus offset never wraps).
        if states.last >= usize::from(GROUND) || signals.last >= usize::from(GROUND) {
            return Err(refuse(
                "the group's block reaches the model's last slot".into(),
            ));
        }
        let inside = |p: usize| positions.binary_search(&p).is_ok();
        let mut owned: Vec<usize> = Vec::new();
        let mut written: Vec<usize> = Vec::new();
        for (_, declared) in all.iter().enumerate().filter(|(p, _)| inside(*p)) {
            owned.extend(declared.accesses.derivatives_written.iter().copied());
            written.extend(declared.accesses.signals_written.iter().copied());
        }
        for (p, declared) in all.iter().enumerate() {
            let a = &declared.accesses;
            if inside(p) {
                if let Some(&s) = a.signals_read.iter().find(|s| !written.contains(s)) {
                    return Err(refuse(format!(
                        "the group reads signal {s}, which another part writes"
                    )));
                }
            } else if let Some(&s) = a
                .efforts_applied
                .iter()
                .chain(&a.derivatives_written)
                .find(|s| owned.contains(s))
            {
                // The group's bodies run with the group, before later parts' efforts.
                return Err(refuse(format!(
                    "part `{}` acts on state {s}, which the group owns",
                    declared.name
                )));
            }
        }
        Ok(Self {
            parts,
            name: name.to_owned(),
            positions,
            state_base: states.base.unwrap_or(0),
            signal_base: signals.base.unwrap_or(0),
            external: external.finish(),
            inputs: inputs.finish(),
            table: PhantomData,
        })
    }

    /// The group's parts in place, every index its block's base plus a constant.
    #[inline(always)]
    fn run<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let mut table = BasedSlotWriter {
            slots: T::SLOTS,
            at: 0,
            state_base: self.state_base,
            signal_base: self.signal_base,
            external: self.external,
            inputs: self.inputs,
        };
        self.parts.evaluate_pinned(frame, &mut table);
    }
}

impl<L, T, const EXTERNAL: usize, const INPUTS: usize> PartGroup
    for PinnedGroup<L, T, EXTERNAL, INPUTS>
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
    fn evaluate_lanes(&self, frame: &mut Frame<'_, DualLanes>) {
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

    /// As [`Model::derivatives_in`].
    pub fn derivatives_in<S: ModelScalar + GroupScalar>(
        &self,
        state: &[S],
        inputs: &[S],
        derivative: &mut [S],
    ) {
        self.model
            .evaluate_with(state, inputs, derivative, None, |frame| {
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

impl GroupScalar for DualLanes {
    #[inline(always)]
    fn run_group(group: &dyn PartGroup, frame: &mut Frame<'_, Self>) {
        group.evaluate_lanes(frame)
    }
}
