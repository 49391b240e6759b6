//! Declared models: parts under instance names, connected at typed nodes; the layer allocates
//! the states, names everything, sums the efforts at each node, orders the evaluation, and
//! derives exact Jacobians, energy terms, structural states and linear models.
//!
//! Contract: a model is `dx/dt = f(x, u)` with signals `s = g(x, u)`, where every part's
//! equations are written once over a generic [`crate::scalar::Scalar`]. In `f64` that is the
//! simulation; in dual numbers it is the exact Jacobian. Efforts at a node sum to the owner's
//! inertial force; a signal has one writer and is written before it is read.
//!
//! ```
//! use ema_solver::model::{Component, Frame, ModelBuilder, ModelError, Part, Role, TranslationalNode};
//! use ema_solver::model::Signal;
//! use ema_solver::ports::Force;
//! use ema_solver::scalar::Scalar;
//!
//! // A unit mass on a spring of stiffness 4 N/m to the ground: ω = 2 rad/s.
//! #[derive(Debug, Clone)]
//! struct PointMass { node: TranslationalNode, mass: f64 }
//! impl Part for PointMass {
//!     fn role(&self) -> Role { Role::Body }
//!     fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
//!         let motion = frame.motion(self.node);
//!         let force = frame.net_force(self.node);
//!         frame.set_derivative(self.node.position_state().unwrap(), motion.velocity);
//!         frame.set_derivative(self.node.velocity_state().unwrap(), force.value() / self.mass);
//!     }
//! }
//! #[derive(Debug, Clone)]
//! struct Spring { a: TranslationalNode, k: f64, force: Signal<Force> }
//! impl Part for Spring {
//!     fn role(&self) -> Role { Role::Element }
//!     fn signals_written(&self) -> Vec<usize> { vec![self.force.index()] }
//!     fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
//!         let f = Force(frame.motion(self.a).position * self.k);
//!         frame.apply_force(self.a, -f);
//!         frame.set_signal(self.force, f.value());
//!     }
//! }
//! let mut m = ModelBuilder::new();
//! let node = m.translational_node("mass");
//! m.part("mass", PointMass { node, mass: 1.0 });
//! let force = m.signal("spring", "force");
//! m.part("spring", Spring { a: node, k: 4.0, force });
//! let model = m.build()?;
//! assert_eq!(model.state_names(), ["mass_position", "mass_velocity"]);
//! let lin = model.linearise(&[0.0, 0.0], &[], &["spring_force"])?;
//! let modes = ema_solver::linear::modal_analysis(&lin.model, &model.energy_terms(&lin.model))?;
//! assert!((modes.modes[0].freq_hz - 2.0 / std::f64::consts::TAU).abs() < 1e-12);
//! # Ok::<(), ModelError>(())
//! ```

/// Invokes `$impl!` for tuples of 1 to 12 type names (the largest tuple the standard library
/// gives `Debug` and `Clone`): the part lists' and handles' impls for tuples.
macro_rules! for_tuples_up_to_twelve {
    ($impl:ident) => {
        $impl!(A);
        $impl!(A, B);
        $impl!(A, B, C);
        $impl!(A, B, C, D);
        $impl!(A, B, C, D, E);
        $impl!(A, B, C, D, E, F);
        $impl!(A, B, C, D, E, F, G);
        $impl!(A, B, C, D, E, F, G, H);
        $impl!(A, B, C, D, E, F, G, H, I);
        $impl!(A, B, C, D, E, F, G, H, I, J);
        $impl!(A, B, C, D, E, F, G, H, I, J, K);
        $impl!(A, B, C, D, E, F, G, H, I, J, K, L);
    };
}

mod compiled;
mod declare;
mod driven;
mod error;
mod frame;
mod group;
mod handles;
#[allow(clippy::module_inception)]
mod model;
mod parameter;
mod part;
mod probe;

pub use compiled::{Compiled, FixedCompiled, PartList, PinnedPartList, PinnedSlots, SlotTable};
pub use declare::{Component, ModelBuilder};
pub use driven::{Driven, InputSignal, STACK_INPUT_COUNT};
pub use error::ModelError;
pub use frame::{Frame, MAX_INPUTS, MAX_SIGNALS, MAX_STATES, Workspace};
pub use group::{GroupScalar, Grouped, PartGroup, PinnedGroup, group_slots};
pub use handles::{
    Angle, AngularSpeed, Handles, Input, Length, Quantity, RotationalNode, Signal, SlotKind,
    SlotVisitor, SlotWriter, StateId, StateInfo, StateKind, TranslationalNode, Velocity,
};
pub use model::{AuditTerm, Jacobians, Linearisation, Model, PartPowerBalance};
pub use parameter::{Parameter, ParameterVisitor};
pub use part::{
    DynPart, Energy, EnergyStore, MAX_POWER_TERMS, ModelScalar, Part, PowerKind, PowerTerm, Role,
    Simplification, Simplifications, Smoothness, SmoothnessNote, stores_energy,
};
pub use probe::PartAccesses;
