//! One evaluation's view of the model's vectors, as a part sees it.
//!
//! Efforts are summed where they act: a force applied to a translational node is added to the
//! derivative slot of its velocity, which the node's owner (a mass) then divides by its mass.
//! The derivative vector is cleared before the first part runs (to −0, `NO_EFFORT`), so
//! the slot holds exactly the sum of the efforts that parts applied.
//!
//! The vectors live in a fixed-capacity [`Workspace`], one per thread and scalar type, of 256
//! slots each, and every handle's index is one byte: a part's access costs no bounds check
//! and no mask, and cannot panic. The ground's index (255) lands on a reserved slot that reads
//! zero and swallows the efforts applied to it. The model copies its state and inputs in and
//! the derivatives (and signals, when asked) out. A model whose indices are constants
//! ([`super::PinnedSlots`]) evaluates in a workspace on its stack instead, which the compiler
//! reduces to the slots used, held in registers: the copies become the loads of the state and
//! the stores of the derivatives.

use super::handles::{Input, RotationalNode, Signal, Slot, StateId, TranslationalNode};
use crate::ports::{Force, RotationalMotion, Torque, TranslationalMotion};
use crate::scalar::{Scalar, constant};
use core::cell::RefCell;

// The record of a part's accesses lives with the frame that makes them; the probe
// (`probe.rs`) compares it with what the part declared.

/// One access of a part to the model's vectors (slots of the workspace).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Access {
    /// A state read (kinematics of a node, or any state).
    ReadState(Slot),
    /// An input read.
    ReadInput(Slot),
    /// A signal read.
    ReadSignal(Slot),
    /// A signal written.
    WriteSignal(Slot),
    /// An effort added at a node (the slot of its velocity or speed state).
    ApplyEffort(Slot),
    /// The sum of the efforts at a node read (the slot of its velocity or speed state).
    ReadNetEffort(Slot),
    /// A state's derivative written.
    SetDerivative(Slot),
}

thread_local! {
    /// The accesses of the part the probe is evaluating on this thread.
    static LOG: RefCell<Vec<Access>> = const { RefCell::new(Vec::new()) };
}

/// Records `access` (only frames over the [`crate::scalar::Probe`] scalar call this).
#[cold]
fn record(access: Access) {
    let _ = LOG.try_with(|log| {
        if let Ok(mut log) = log.try_borrow_mut() {
            log.push(access);
        }
    });
}

/// Runs `evaluate` with a fresh log and returns what it recorded.
pub(crate) fn recorded(evaluate: impl FnOnce()) -> Vec<Access> {
    let _ = LOG.try_with(|log| {
        if let Ok(mut log) = log.try_borrow_mut() {
            log.clear();
        }
    });
    evaluate();
    LOG.try_with(|log| {
        log.try_borrow_mut()
            .map(|mut log| core::mem::take(&mut *log))
            .unwrap_or_default()
    })
    .unwrap_or_default()
}

/// Records `access` when the frame's scalar is the probe's: for every other scalar the
/// condition is the constant `false`, and the call compiles away.
#[inline(always)]
fn note<S: Scalar>(access: impl FnOnce() -> Access) {
    if S::RECORDS {
        record(access());
    }
}

/// Slots of each workspace vector: every value of a one-byte index.
const SLOTS: usize = Slot::MAX as usize + 1;
/// The slot every ground index lands on: the state there stays zero, and efforts applied
/// there are never read.
const GROUND_SLOT: usize = SLOTS - 1;

/// What a derivative slot holds before any effort is added: −0, the exact identity of IEEE
/// addition (`−0 + x = x` for every `x`, where `+0 + −0 = +0`), so the compiler may drop the
/// first addition and a node's sum is exactly the efforts' sum, as a hand-written sum is.
const NO_EFFORT: f64 = -0.0;

/// States a model can have (the last slot of the workspace's state vectors is the ground's).
pub const MAX_STATES: usize = SLOTS - 1;
/// Signals a model can have (the last slot of the workspace's signal vector is a sink that a
/// group's signals no other part reads are written to).
pub const MAX_SIGNALS: usize = SLOTS - 1;
/// Inputs a model can have.
pub const MAX_INPUTS: usize = SLOTS;

/// The vectors of evaluations on one thread (see the module documentation).
#[derive(Debug, Clone)]
pub struct Workspace<S> {
    state: [S; SLOTS],
    derivative: [S; SLOTS],
    signals: [S; SLOTS],
    inputs: [S; SLOTS],
}

impl<S: Copy> Workspace<S> {
    /// Every slot `zero` (a `const fn`, so a thread-local workspace needs no lazy
    /// initialisation).
    pub(crate) const fn filled(zero: S) -> Self {
        Self {
            state: [zero; SLOTS],
            derivative: [zero; SLOTS],
            signals: [zero; SLOTS],
            inputs: [zero; SLOTS],
        }
    }
}

impl<S: Scalar> Workspace<S> {
    /// All zero.
    pub(crate) fn new() -> Self {
        Self::filled(constant(0.0))
    }

    /// A frame over `state` and `inputs` (lengths within the capacity, the model checks):
    /// copied in, derivatives cleared. Signals keep stale values, which the causal order
    /// guarantees no part reads before it is written. `observers`: whether the parts write the
    /// signals only observers read (see [`Frame::set_observer_signal`]).
    #[inline(always)]
    pub(crate) fn frame(&mut self, state: &[S], inputs: &[S], observers: bool) -> Frame<'_, S> {
        let n = state.len().min(MAX_STATES);
        let m = inputs.len().min(MAX_INPUTS);
        self.state[..n].copy_from_slice(&state[..n]);
        self.inputs[..m].copy_from_slice(&inputs[..m]);
        self.derivative[..n].fill(constant(NO_EFFORT));
        self.derivative[GROUND_SLOT] = constant(NO_EFFORT);
        Frame {
            work: self,
            observers,
        }
    }

    /// As [`Self::frame`], with the signals set to `signals` (a part evaluated alone then
    /// reads what a full evaluation wrote).
    pub(crate) fn frame_with_signals(
        &mut self,
        state: &[S],
        inputs: &[S],
        signals: &[S],
    ) -> Frame<'_, S> {
        let k = signals.len().min(MAX_SIGNALS);
        self.signals[..k].copy_from_slice(&signals[..k]);
        self.frame(state, inputs, true)
    }

    /// As [`Self::frame`] for vectors whose lengths are constants (at most the capacity, the
    /// caller checks): the copies become a few vector moves instead of calls to `memcpy`.
    #[inline(always)]
    pub(crate) fn fixed_frame<const STATES: usize, const INPUTS: usize>(
        &mut self,
        state: &[S; STATES],
        inputs: &[S; INPUTS],
        observers: bool,
    ) -> Frame<'_, S> {
        if let Some(slots) = self.state.first_chunk_mut::<STATES>() {
            *slots = *state;
        }
        if let Some(slots) = self.inputs.first_chunk_mut::<INPUTS>() {
            *slots = *inputs;
        }
        if let Some(slots) = self.derivative.first_chunk_mut::<STATES>() {
            *slots = [constant(NO_EFFORT); STATES];
        }
        self.derivative[GROUND_SLOT] = constant(NO_EFFORT);
        Frame {
            work: self,
            observers,
        }
    }
}

/// The vectors of one evaluation: states and inputs to read, derivatives and signals to write.
#[derive(Debug)]
pub struct Frame<'a, S> {
    work: &'a mut Workspace<S>,
    /// Whether [`Frame::set_observer_signal`] writes: a constant where the evaluation is
    /// inlined, so a derivatives-only evaluation compiles the observers' signals away.
    observers: bool,
}

impl<S: Scalar> Frame<'_, S> {
    /// The derivatives of the first `into.len()` states, copied out.
    #[inline(always)]
    pub(crate) fn copy_derivatives(&self, into: &mut [S]) {
        let n = into.len().min(MAX_STATES);
        into[..n].copy_from_slice(&self.work.derivative[..n]);
    }

    /// The derivatives of the first `STATES` states, copied out (see [`Workspace::fixed_frame`]).
    #[inline(always)]
    pub(crate) fn copy_fixed_derivatives<const STATES: usize>(&self, into: &mut [S; STATES]) {
        if let Some(slots) = self.work.derivative.first_chunk::<STATES>() {
            *into = *slots;
        }
    }

    /// The first `into.len()` signals, copied out.
    #[inline(always)]
    pub(crate) fn copy_signals(&self, into: &mut [S]) {
        let k = into.len().min(MAX_SIGNALS);
        into[..k].copy_from_slice(&self.work.signals[..k]);
    }

    /// The derivative slot `index`: the efforts summed at a node before its body runs, a
    /// derivative after (NaN beyond the workspace).
    pub(crate) fn derivative_at(&self, index: usize) -> S {
        self.work
            .derivative
            .get(index)
            .copied()
            .unwrap_or(constant(f64::NAN))
    }

    /// Clears the first `count` derivatives (to sum the efforts again).
    pub(crate) fn clear_derivatives(&mut self, count: usize) {
        let n = count.min(MAX_STATES);
        self.work.derivative[..n].fill(constant(NO_EFFORT));
    }

    /// The kinematics of a translational node (the ground's are zero).
    #[inline(always)]
    pub fn motion(&self, node: TranslationalNode) -> TranslationalMotion<S> {
        note::<S>(|| Access::ReadState(node.position));
        note::<S>(|| Access::ReadState(node.velocity));
        TranslationalMotion {
            position: self.work.state[usize::from(node.position)],
            velocity: self.work.state[usize::from(node.velocity)],
        }
    }

    /// The kinematics of a rotational node.
    #[inline(always)]
    pub fn rotation(&self, node: RotationalNode) -> RotationalMotion<S> {
        note::<S>(|| Access::ReadState(node.angle));
        note::<S>(|| Access::ReadState(node.speed));
        RotationalMotion {
            angle: self.work.state[usize::from(node.angle)],
            speed: self.work.state[usize::from(node.speed)],
        }
    }

    /// A state's value.
    #[inline(always)]
    pub fn state(&self, id: StateId) -> S {
        note::<S>(|| Access::ReadState(id.0));
        self.work.state[usize::from(id.0)]
    }

    /// Adds `force` to the efforts acting on `node` (nothing for the ground).
    #[inline(always)]
    pub fn apply_force(&mut self, node: TranslationalNode, force: Force<S>) {
        note::<S>(|| Access::ApplyEffort(node.velocity));
        self.work.derivative[usize::from(node.velocity)] += force.value();
    }

    /// Adds `torque` to the efforts acting on `node`.
    #[inline(always)]
    pub fn apply_torque(&mut self, node: RotationalNode, torque: Torque<S>) {
        note::<S>(|| Access::ApplyEffort(node.speed));
        self.work.derivative[usize::from(node.speed)] += torque.value();
    }

    /// The sum of the forces applied to `node` so far (what its owner accelerates with).
    #[inline(always)]
    pub fn net_force(&self, node: TranslationalNode) -> Force<S> {
        note::<S>(|| Access::ReadNetEffort(node.velocity));
        Force(self.work.derivative[usize::from(node.velocity)])
    }

    /// The sum of the torques applied to `node` so far.
    #[inline(always)]
    pub fn net_torque(&self, node: RotationalNode) -> Torque<S> {
        note::<S>(|| Access::ReadNetEffort(node.speed));
        Torque(self.work.derivative[usize::from(node.speed)])
    }

    /// Writes the time derivative of a state the part owns.
    #[inline(always)]
    pub fn set_derivative(&mut self, id: StateId, rate: S) {
        note::<S>(|| Access::SetDerivative(id.0));
        self.work.derivative[usize::from(id.0)] = rate;
    }

    /// Adds `rate` to the derivative of state `index` (the audit's sums over parts).
    #[inline(always)]
    pub(crate) fn add_to_derivative(&mut self, index: usize, rate: S) {
        if let Some(slot) = self.work.derivative.get_mut(index) {
            *slot += rate;
        }
    }

    /// Writes the rates of the two states of a translational node its owner (a mass)
    /// integrates: `dx/dt = velocity`, `dv/dt = acceleration`. Through the node's own slots,
    /// so a body reads no other handle.
    #[inline(always)]
    pub fn set_translational_rates(
        &mut self,
        node: TranslationalNode,
        velocity: S,
        acceleration: S,
    ) {
        note::<S>(|| Access::SetDerivative(node.position));
        note::<S>(|| Access::SetDerivative(node.velocity));
        self.work.derivative[usize::from(node.position)] = velocity;
        self.work.derivative[usize::from(node.velocity)] = acceleration;
    }

    /// A signal's value (written earlier in this evaluation, the model's order guarantees).
    #[inline(always)]
    pub fn signal<Q>(&self, signal: Signal<Q>) -> S {
        note::<S>(|| Access::ReadSignal(signal.index));
        self.work.signals[usize::from(signal.index)]
    }

    /// Writes a signal the part owns.
    #[inline(always)]
    pub fn set_signal<Q>(&mut self, signal: Signal<Q>, value: S) {
        note::<S>(|| Access::WriteSignal(signal.index));
        self.work.signals[usize::from(signal.index)] = value;
    }

    /// Writes a signal the part owns that only observers read (listed in
    /// [`super::Part::observer_signals`]): skipped when the evaluation asks for derivatives
    /// alone and no part of the model reads it.
    #[inline(always)]
    pub fn set_observer_signal<Q>(&mut self, signal: Signal<Q>, value: S) {
        if self.observers {
            self.set_signal(signal, value);
        }
    }

    /// An input's value.
    #[inline(always)]
    pub fn input<Q>(&self, input: Input<Q>) -> S {
        note::<S>(|| Access::ReadInput(input.index));
        self.work.inputs[usize::from(input.index)]
    }
}
