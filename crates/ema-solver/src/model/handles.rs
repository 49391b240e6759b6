//! Typed handles: what a declaration gives back, and what parts hold to reach their
//! neighbours in the state and signal vectors.
//!
//! A node is a flange with inertia behind it: a translational node owns a position and a
//! velocity state, a rotational node an angle and a speed. Compliant parts connect nodes and
//! add their efforts there; the node's owner (a mass, a rotor) turns the sum into its
//! acceleration. A [`Signal`] is an algebraic quantity one part writes and others read; its
//! type parameter says what it carries, so a force cannot be wired where a voltage is read.

use core::marker::PhantomData;

/// A handle's index: one byte, so that it addresses a workspace vector of 256 slots with no
/// bounds check and no mask (see [`super::frame`]).
pub(crate) type Slot = u8;

/// Marks an index that points nowhere (the ground node's states).
const NONE: Slot = Slot::MAX;

/// `index` as a [`Slot`]; beyond the range, the last slot (a model that large is refused at
/// build, so such a handle is never evaluated).
pub(crate) fn slot(index: usize) -> Slot {
    Slot::try_from(index).unwrap_or(Slot::MAX)
}

/// A translational flange with inertia (or the ground, which never moves).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TranslationalNode {
    pub(crate) position: Slot,
    pub(crate) velocity: Slot,
}

impl TranslationalNode {
    /// The airframe: at rest at the origin; efforts applied to it go nowhere.
    pub const GROUND: Self = Self {
        position: NONE,
        velocity: NONE,
    };

    /// Whether this is the ground.
    pub fn is_ground(self) -> bool {
        self.position == NONE
    }

    /// The position state, `None` for the ground.
    pub fn position_state(self) -> Option<StateId> {
        (!self.is_ground()).then_some(StateId(self.position))
    }

    /// The velocity state, `None` for the ground.
    pub fn velocity_state(self) -> Option<StateId> {
        (!self.is_ground()).then_some(StateId(self.velocity))
    }
}

/// A rotational flange with inertia (a rotor).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RotationalNode {
    pub(crate) angle: Slot,
    pub(crate) speed: Slot,
}

impl RotationalNode {
    /// The angle state.
    pub fn angle_state(self) -> StateId {
        StateId(self.angle)
    }

    /// The speed state.
    pub fn speed_state(self) -> StateId {
        StateId(self.speed)
    }
}

/// One entry of the state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StateId(pub(crate) Slot);

impl StateId {
    /// Its index in the state vector.
    pub fn index(self) -> usize {
        usize::from(self.0)
    }
}

/// A typed index handle: copyable, comparable and hashable whatever its quantity type.
macro_rules! typed_handle {
    ($(#[$doc:meta])* $name:ident, $what:literal) => {
        $(#[$doc])*
        #[derive(Debug)]
        pub struct $name<Q> {
            pub(crate) index: Slot,
            quantity: PhantomData<fn() -> Q>,
        }

        impl<Q> Clone for $name<Q> {
            fn clone(&self) -> Self {
                *self
            }
        }

        impl<Q> Copy for $name<Q> {}

        impl<Q> PartialEq for $name<Q> {
            fn eq(&self, other: &Self) -> bool {
                self.index == other.index
            }
        }

        impl<Q> Eq for $name<Q> {}

        impl<Q> core::hash::Hash for $name<Q> {
            fn hash<H: core::hash::Hasher>(&self, state: &mut H) {
                self.index.hash(state)
            }
        }

        impl<Q> $name<Q> {
            pub(crate) fn new(index: Slot) -> Self {
                Self {
                    index,
                    quantity: PhantomData,
                }
            }

            #[doc = concat!("Its index among the model's ", $what, ".")]
            pub fn index(self) -> usize {
                usize::from(self.index)
            }
        }
    };
}

typed_handle!(
    /// An algebraic quantity of type `Q` (a port type such as `Force` or `Voltage`, or one of
    /// the markers of this module) that one part writes and others read.
    Signal,
    "signals"
);
typed_handle!(
    /// An external input of type `Q` (a command, a disturbance).
    Input,
    "inputs"
);

use crate::params::Unit;
pub use crate::quantity::{Angle, AngularSpeed, Length, Velocity};

/// What a named quantity of a model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// A state, by index.
    State(usize),
    /// A signal, by index.
    Signal(usize),
    /// An input, by index.
    Input(usize),
}

/// A value that holds handles (a part, its connections, a handle itself), and visits the
/// index of each, always in the same order.
///
/// What it is for: a part list whose handles are known when the program is compiled
/// ([`super::PinnedSlots`]) evaluates with every index a constant. The visit order is the
/// layout of such a table, and a table is only used after it has been checked against a visit
/// of the declared parts, so a field left out of a visit costs speed, never correctness.
pub trait Handles {
    /// Visits each handle's index, in a fixed order.
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V);
}

mod sealed {
    pub trait Sealed {}
}

/// What a handle's index points into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SlotKind {
    /// A state (a node's position or velocity, an angle, any state).
    State,
    /// A signal.
    Signal,
    /// An input.
    Input,
    /// Not an index: whether an optional handle is there, or a structural flag (1 or 0).
    Flag,
}

/// What visits a handle's index: only this module's visitors (one records the indices, one
/// writes them from a table), so no other code can move a handle.
pub trait SlotVisitor: sealed::Sealed {
    /// Visits one index, of the kind `kind`.
    #[doc(hidden)]
    fn visit(&mut self, slot: &mut u8, kind: SlotKind);
}

/// Records every index it visits, with its kind.
#[derive(Debug, Default)]
pub(crate) struct SlotRecorder {
    pub(crate) slots: Vec<Slot>,
    pub(crate) kinds: Vec<SlotKind>,
}

impl sealed::Sealed for SlotRecorder {}

impl SlotVisitor for SlotRecorder {
    fn visit(&mut self, slot: &mut u8, kind: SlotKind) {
        self.slots.push(*slot);
        self.kinds.push(kind);
    }
}

/// Writes the indices of a table, in visit order (past the table's end, leaves them): what
/// a [`super::PinnedSlots`] model evaluates its parts with.
#[derive(Debug)]
pub struct SlotWriter<'a> {
    pub(crate) slots: &'a [Slot],
    pub(crate) at: usize,
}

impl sealed::Sealed for SlotWriter<'_> {}

impl SlotVisitor for SlotWriter<'_> {
    #[inline(always)]
    fn visit(&mut self, slot: &mut u8, _kind: SlotKind) {
        if let Some(value) = self.slots.get(self.at) {
            *slot = *value;
        }
        self.at += 1;
    }
}

/// Writes a group's handle indices in place in the model's frame: a table of local indices
/// (constants), each made a model slot by the kind it is — a state of the group's block its
/// base plus the local index less `EXTERNAL`, a state before the block (a node outside the
/// group's block) the model slot the group found for it, a signal the signals' base plus the
/// local index, an input the model slot found for it, a flag as it is. Where the table is a
/// constant and the visit is inlined, every index is a base plus a constant.
#[derive(Debug)]
pub struct BasedSlotWriter<'a, const EXTERNAL: usize, const INPUTS: usize> {
    pub(crate) slots: &'a [Slot],
    pub(crate) at: usize,
    pub(crate) state_base: Slot,
    pub(crate) signal_base: Slot,
    pub(crate) external: [Slot; EXTERNAL],
    pub(crate) inputs: [Slot; INPUTS],
}

impl<const EXTERNAL: usize, const INPUTS: usize> sealed::Sealed
    for BasedSlotWriter<'_, EXTERNAL, INPUTS>
{
}

impl<const EXTERNAL: usize, const INPUTS: usize> BasedSlotWriter<'_, EXTERNAL, INPUTS> {
    /// The first local index of the block.
    const BLOCK_START: Slot = if EXTERNAL < 256 {
        EXTERNAL as Slot
    } else {
        NONE
    };
}

impl<const EXTERNAL: usize, const INPUTS: usize> SlotVisitor
    for BasedSlotWriter<'_, EXTERNAL, INPUTS>
{
    #[inline(always)]
    fn visit(&mut self, slot: &mut u8, kind: SlotKind) {
        let Some(&local) = self.slots.get(self.at) else {
            return;
        };
        self.at += 1;
        *slot = match kind {
            SlotKind::State if local == NONE => NONE,
            SlotKind::State => match self.external.get(usize::from(local)) {
                Some(&global) => global,
                None => self
                    .state_base
                    .wrapping_add(local.wrapping_sub(Self::BLOCK_START)),
            },
            SlotKind::Signal => self.signal_base.wrapping_add(local),
            SlotKind::Input => self.inputs.get(usize::from(local)).copied().unwrap_or(NONE),
            SlotKind::Flag => local,
        };
    }
}

impl Handles for TranslationalNode {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        visitor.visit(&mut self.position, SlotKind::State);
        visitor.visit(&mut self.velocity, SlotKind::State);
    }
}

impl Handles for RotationalNode {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        visitor.visit(&mut self.angle, SlotKind::State);
        visitor.visit(&mut self.speed, SlotKind::State);
    }
}

impl Handles for StateId {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        visitor.visit(&mut self.0, SlotKind::State);
    }
}

impl<Q> Handles for Signal<Q> {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        visitor.visit(&mut self.index, SlotKind::Signal);
    }
}

impl<Q> Handles for Input<Q> {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        visitor.visit(&mut self.index, SlotKind::Input);
    }
}

/// An optional handle visits whether it is there (1 or 0), then its indices if it is: a
/// table then fixes which handles a model has, and writing it makes an absent handle a
/// constant `None`.
impl<T: Handles> Handles for Option<T> {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        let mut present = u8::from(self.is_some());
        visitor.visit(&mut present, SlotKind::Flag);
        if present == 0 {
            *self = None;
        } else if let Some(handles) = self {
            handles.visit_handles(visitor);
        }
    }
}

/// A structural flag (whether a drive has its gear) visits as 1 or 0, like an optional
/// handle's presence: a table then fixes it, and writing it makes the flag, and every branch
/// on it, a constant.
impl Handles for bool {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        let mut flag = u8::from(*self);
        visitor.visit(&mut flag, SlotKind::Flag);
        *self = flag != 0;
    }
}

impl<T: Handles, const N: usize> Handles for [T; N] {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        for handles in self {
            handles.visit_handles(visitor);
        }
    }
}

/// Visits the named fields of a value, in the order given: `visit_fields!(self, visitor;
/// rotor, current)`.
#[macro_export]
macro_rules! visit_fields {
    ($value:expr, $visitor:expr; $($field:ident),+ $(,)?) => {
        $( $crate::model::Handles::visit_handles(&mut $value.$field, $visitor); )+
    };
}

macro_rules! handles_for_tuples {
    ($($item:ident),+) => {
        impl<$($item: Handles),+> Handles for ($($item,)+) {
            #[inline(always)]
            #[allow(non_snake_case)]
            fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
                let ($($item,)+) = self;
                $( $item.visit_handles(visitor); )+
            }
        }
    };
}

for_tuples_up_to_twelve!(handles_for_tuples);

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
    /// The energy a power term has carried since the start, J (a quadrature of the energy
    /// audit, [`super::Model::with_energy_audit`]).
    Energy,
    /// Anything else (a current, an integrator, a filter).
    Other,
}

/// A state's name, kind and unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateInfo {
    /// Full name (`left.rod_position`).
    pub name: String,
    /// What it is.
    pub kind: StateKind,
    /// Its SI unit, from the quantity it was declared with
    /// ([`crate::quantity::PhysicalQuantity::UNIT`]).
    pub unit: Unit,
}
