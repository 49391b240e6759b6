//! One evaluation's view of the model's vectors, as a part sees it.
//!
//! Efforts are summed where they act: a force applied to a translational node is added to the
//! derivative slot of its velocity, which the node's owner (a mass) then divides by its mass.
//! The derivative vector is zeroed before the first part runs, so the slot holds exactly the
//! sum of the efforts that parts applied.
//!
//! The vectors live in a fixed-capacity [`Workspace`], one per thread and scalar type, and
//! every index is masked to the capacity: a part's access costs no bounds check, cannot
//! panic, and the ground's index lands on a reserved slot that reads zero and swallows the
//! efforts applied to it. The model copies its state and inputs in and the derivatives (and
//! signals, when asked) out.

use super::handles::{Input, RotationalNode, Signal, StateId, TranslationalNode};
use crate::ports::{Force, RotationalMotion, Torque, TranslationalMotion};
use crate::scalar::{Scalar, constant};

/// States a model can have (the last slot of the workspace's state vectors is the ground's).
pub const MAX_STATES: usize = STATE_SLOTS - 1;
/// Signals a model can have.
pub const MAX_SIGNALS: usize = SIGNAL_SLOTS;
/// Inputs a model can have.
pub const MAX_INPUTS: usize = INPUT_SLOTS;

const STATE_SLOTS: usize = 128;
const SIGNAL_SLOTS: usize = 256;
const INPUT_SLOTS: usize = 16;
/// The slot every ground index (all ones) lands on: the state there stays zero, and efforts
/// applied there are never read.
const GROUND_SLOT: usize = STATE_SLOTS - 1;

/// The vectors of evaluations on one thread (see the module documentation).
#[derive(Debug, Clone)]
pub struct Workspace<S> {
    state: [S; STATE_SLOTS],
    derivative: [S; STATE_SLOTS],
    signals: [S; SIGNAL_SLOTS],
    inputs: [S; INPUT_SLOTS],
}

impl<S: Scalar> Workspace<S> {
    /// All zero.
    pub(crate) fn new() -> Self {
        let zero = constant(0.0);
        Self {
            state: [zero; STATE_SLOTS],
            derivative: [zero; STATE_SLOTS],
            signals: [zero; SIGNAL_SLOTS],
            inputs: [zero; INPUT_SLOTS],
        }
    }

    /// A frame over `state` and `inputs` (lengths within the capacity, the model checks):
    /// copied in, derivatives zeroed. Signals keep stale values, which the causal order
    /// guarantees no part reads before it is written.
    #[inline(always)]
    pub(crate) fn frame(&mut self, state: &[S], inputs: &[S]) -> Frame<'_, S> {
        let n = state.len().min(MAX_STATES);
        let m = inputs.len().min(MAX_INPUTS);
        self.state[..n].copy_from_slice(&state[..n]);
        self.inputs[..m].copy_from_slice(&inputs[..m]);
        self.derivative[..n].fill(constant(0.0));
        self.derivative[GROUND_SLOT] = constant(0.0);
        Frame { work: self }
    }
}

/// The vectors of one evaluation: states and inputs to read, derivatives and signals to write.
#[derive(Debug)]
pub struct Frame<'a, S> {
    work: &'a mut Workspace<S>,
}

impl<S: Scalar> Frame<'_, S> {
    /// The derivatives of the first `into.len()` states, copied out.
    #[inline(always)]
    pub(crate) fn copy_derivatives(&self, into: &mut [S]) {
        let n = into.len().min(MAX_STATES);
        into[..n].copy_from_slice(&self.work.derivative[..n]);
    }

    /// The first `into.len()` signals, copied out.
    #[inline(always)]
    pub(crate) fn copy_signals(&self, into: &mut [S]) {
        let k = into.len().min(MAX_SIGNALS);
        into[..k].copy_from_slice(&self.work.signals[..k]);
    }

    /// Zeroes the first `count` derivatives (to sum the efforts again).
    pub(crate) fn clear_derivatives(&mut self, count: usize) {
        let n = count.min(MAX_STATES);
        self.work.derivative[..n].fill(constant(0.0));
    }

    /// The kinematics of a translational node (the ground's are zero).
    #[inline(always)]
    pub fn motion(&self, node: TranslationalNode) -> TranslationalMotion<S> {
        TranslationalMotion {
            position: read(&self.work.state, node.position as usize),
            velocity: read(&self.work.state, node.velocity as usize),
        }
    }

    /// The kinematics of a rotational node.
    #[inline(always)]
    pub fn rotation(&self, node: RotationalNode) -> RotationalMotion<S> {
        RotationalMotion {
            angle: read(&self.work.state, node.angle as usize),
            speed: read(&self.work.state, node.speed as usize),
        }
    }

    /// A state's value.
    #[inline(always)]
    pub fn state(&self, id: StateId) -> S {
        read(&self.work.state, id.index())
    }

    /// Adds `force` to the efforts acting on `node` (nothing for the ground).
    #[inline(always)]
    pub fn apply_force(&mut self, node: TranslationalNode, force: Force<S>) {
        self.work.derivative[state_slot(node.velocity as usize)] += force.value();
    }

    /// Adds `torque` to the efforts acting on `node`.
    #[inline(always)]
    pub fn apply_torque(&mut self, node: RotationalNode, torque: Torque<S>) {
        self.work.derivative[state_slot(node.speed as usize)] += torque.value();
    }

    /// The sum of the forces applied to `node` so far (what its owner accelerates with).
    #[inline(always)]
    pub fn net_force(&self, node: TranslationalNode) -> Force<S> {
        Force(read(&self.work.derivative, node.velocity as usize))
    }

    /// The sum of the torques applied to `node` so far.
    #[inline(always)]
    pub fn net_torque(&self, node: RotationalNode) -> Torque<S> {
        Torque(read(&self.work.derivative, node.speed as usize))
    }

    /// Writes the time derivative of a state the part owns.
    #[inline(always)]
    pub fn set_derivative(&mut self, id: StateId, rate: S) {
        self.work.derivative[state_slot(id.index())] = rate;
    }

    /// A signal's value (written earlier in this evaluation, the model's order guarantees).
    #[inline(always)]
    pub fn signal<Q>(&self, signal: Signal<Q>) -> S {
        read_signal(&self.work.signals, signal.index())
    }

    /// Writes a signal the part owns.
    #[inline(always)]
    pub fn set_signal<Q>(&mut self, signal: Signal<Q>, value: S) {
        self.work.signals[signal.index() % SIGNAL_SLOTS] = value;
    }

    /// An input's value.
    #[inline(always)]
    pub fn input<Q>(&self, input: Input<Q>) -> S {
        read_input(&self.work.inputs, input.index())
    }
}

/// A state slot: every index in the capacity maps to itself; the ground's (all ones) to the
/// ground's slot.
#[inline(always)]
const fn state_slot(index: usize) -> usize {
    index % STATE_SLOTS
}

#[inline(always)]
fn read<S: Scalar>(values: &[S; STATE_SLOTS], index: usize) -> S {
    values[state_slot(index)]
}

#[inline(always)]
fn read_signal<S: Scalar>(values: &[S; SIGNAL_SLOTS], index: usize) -> S {
    values[index % SIGNAL_SLOTS]
}

#[inline(always)]
fn read_input<S: Scalar>(values: &[S; INPUT_SLOTS], index: usize) -> S {
    values[index % INPUT_SLOTS]
}
