//! One evaluation's view of the model's vectors, as a part sees it.
//!
//! Efforts are summed where they act: a force applied to a translational node is added to the
//! derivative slot of its velocity, which the node's owner (a mass) then divides by its mass.
//! The derivative vector is zeroed before the first part runs, so the slot holds exactly the
//! sum of the efforts that parts applied.

use super::handles::{Input, RotationalNode, Signal, StateId, TranslationalNode};
use crate::ports::{Force, RotationalMotion, Torque, TranslationalMotion};
use crate::scalar::{Scalar, constant};

/// The vectors of one evaluation: states and inputs to read, derivatives and signals to write.
#[derive(Debug)]
pub struct Frame<'a, S> {
    state: &'a [S],
    inputs: &'a [S],
    derivative: &'a mut [S],
    signals: &'a mut [S],
}

impl<'a, S: Scalar> Frame<'a, S> {
    /// A frame over vectors whose lengths the model has checked.
    pub(crate) fn new(
        state: &'a [S],
        inputs: &'a [S],
        derivative: &'a mut [S],
        signals: &'a mut [S],
    ) -> Self {
        Self {
            state,
            inputs,
            derivative,
            signals,
        }
    }

    /// The kinematics of a translational node (the ground's are zero).
    #[inline(always)]
    pub fn motion(&self, node: TranslationalNode) -> TranslationalMotion<S> {
        if node.is_ground() {
            TranslationalMotion::ground()
        } else {
            TranslationalMotion {
                position: self.state[node.position as usize],
                velocity: self.state[node.velocity as usize],
            }
        }
    }

    /// The kinematics of a rotational node.
    #[inline(always)]
    pub fn rotation(&self, node: RotationalNode) -> RotationalMotion<S> {
        RotationalMotion {
            angle: self.state[node.angle as usize],
            speed: self.state[node.speed as usize],
        }
    }

    /// A state's value.
    #[inline(always)]
    pub fn state(&self, id: StateId) -> S {
        self.state[id.index()]
    }

    /// Adds `force` to the efforts acting on `node` (nothing for the ground).
    #[inline(always)]
    pub fn apply_force(&mut self, node: TranslationalNode, force: Force<S>) {
        if !node.is_ground() {
            let slot = &mut self.derivative[node.velocity as usize];
            *slot += force.value();
        }
    }

    /// Adds `torque` to the efforts acting on `node`.
    #[inline(always)]
    pub fn apply_torque(&mut self, node: RotationalNode, torque: Torque<S>) {
        let slot = &mut self.derivative[node.speed as usize];
        *slot += torque.value();
    }

    /// The sum of the forces applied to `node` so far (what its owner accelerates with).
    #[inline(always)]
    pub fn net_force(&self, node: TranslationalNode) -> Force<S> {
        if node.is_ground() {
            Force(constant(0.0))
        } else {
            Force(self.derivative[node.velocity as usize])
        }
    }

    /// The sum of the torques applied to `node` so far.
    #[inline(always)]
    pub fn net_torque(&self, node: RotationalNode) -> Torque<S> {
        Torque(self.derivative[node.speed as usize])
    }

    /// Writes the time derivative of a state the part owns.
    #[inline(always)]
    pub fn set_derivative(&mut self, id: StateId, rate: S) {
        self.derivative[id.index()] = rate;
    }

    /// A signal's value (written earlier in this evaluation, the model's order guarantees).
    #[inline(always)]
    pub fn signal<Q>(&self, signal: Signal<Q>) -> S {
        self.signals[signal.index()]
    }

    /// Writes a signal the part owns.
    #[inline(always)]
    pub fn set_signal<Q>(&mut self, signal: Signal<Q>, value: S) {
        self.signals[signal.index()] = value;
    }

    /// An input's value.
    #[inline(always)]
    pub fn input<Q>(&self, input: Input<Q>) -> S {
        self.inputs[input.index()]
    }
}
