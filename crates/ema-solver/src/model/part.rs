//! What a part of a declared model is: its equations over any scalar, its place in the
//! causal order, the energy it stores, and how it simplifies for linearisation.
//!
//! A part is the link between a block (whose equations live in its crate) and a model: it
//! holds the block and the handles of the nodes and signals it connects, and evaluates the
//! block's equations on a [`Frame`]. Every other fact about it — the energy terms of the modal
//! participation, the simplified variant for linearisation, where it is not differentiable —
//! is stated by the part once, so the model derives them instead of restating physics.

use super::frame::{Frame, Workspace};
use super::handles::StateId;
use crate::scalar::{Dual64, Scalar};
use core::any::Any;
use core::cell::RefCell;
use core::fmt::Debug;

/// When a part runs in an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Role {
    /// A part without inertia (spring, contact, sensor, controller): runs first, in the
    /// order its signals require, and applies efforts to nodes.
    Element,
    /// A part that owns a node (mass, rotor): runs last, turning the efforts summed at its
    /// node into its derivatives.
    Body,
}

/// Energy a part stores, for modal participation.
#[derive(Debug, Clone, PartialEq)]
pub enum EnergyStore {
    /// Kinetic energy `½·inertia·v²` of a mass (kg) or a rotor (kg·m²) on a velocity state.
    Kinetic {
        /// Mass or moment of inertia.
        inertia: f64,
        /// The velocity (or angular speed) state.
        velocity: StateId,
    },
    /// Strain energy `½·stiffness·δ²` of a spring whose deflection `δ = Σ wⱼ·xⱼ` is a linear
    /// combination of states.
    Strain {
        /// Stiffness, N/m.
        stiffness: f64,
        /// The deflection's terms (state, weight).
        deflection: Vec<(StateId, f64)>,
    },
}

/// A named energy store of a part: `name` is appended to the part's instance name (`""` for
/// the instance itself).
#[derive(Debug, Clone, PartialEq)]
pub struct Energy {
    /// Local name (`""`: the part's own).
    pub name: &'static str,
    /// The store.
    pub store: EnergyStore,
}

/// The classic simplifications that make a model linear about rest: each part applies those
/// that concern it in [`Part::simplified`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Simplifications {
    /// Clearances closed: a dead-zone contact becomes a bilateral spring-damper.
    pub clearance_closed: bool,
    /// Transmissions ideal: a gear's efficiency set to 1 (the gear alone; controllers keep the
    /// constants they were designed with).
    pub ideal_gear: bool,
    /// Dry friction (Coulomb, Stribeck, load-dependent) removed.
    pub remove_friction: bool,
    /// Saturations (current and voltage limits) removed.
    pub saturations_inactive: bool,
}

impl Simplifications {
    /// All of them: the linear model about rest of the model spec's section 5.
    pub const ALL: Self = Self {
        clearance_closed: true,
        ideal_gear: true,
        remove_friction: true,
        saturations_inactive: true,
    };
    /// None: the nonlinear model as it is.
    pub const NONE: Self = Self {
        clearance_closed: false,
        ideal_gear: false,
        remove_friction: false,
        saturations_inactive: false,
    };
}

/// How badly a part's equations fail to be differentiable at an operating point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Smoothness {
    /// Differentiable, but the linear model will not mean what one expects (a contact open
    /// inside its clearance, a saturated loop, a regularised sign with an artificial slope).
    Caution,
    /// On a kink: no derivative exists (the edge of a dead zone, the corner of a saturation).
    Kink,
}

/// A finding of [`Part::smoothness`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SmoothnessNote {
    /// How bad.
    pub severity: Smoothness,
    /// Why, in words an engineer acts on.
    pub reason: String,
}

/// A part of a model (see the module documentation).
pub trait Part: Clone + Debug + Send + Sync + 'static {
    /// When it runs.
    fn role(&self) -> Role;

    /// Indices of the signals it reads (the model orders elements so that every signal is
    /// written before it is read).
    fn signals_read(&self) -> Vec<usize> {
        Vec::new()
    }

    /// Indices of the signals it writes (each signal has exactly one writer).
    fn signals_written(&self) -> Vec<usize> {
        Vec::new()
    }

    /// Of the signals it writes, those it writes with [`Frame::set_output`]: for observers, so
    /// a derivatives-only evaluation may skip them (it does not when another part of the
    /// model reads one).
    fn output_signals(&self) -> Vec<usize> {
        Vec::new()
    }

    /// Its equations, on any scalar.
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>);

    /// The energy it stores (default: none).
    fn energy(&self) -> Vec<Energy> {
        Vec::new()
    }

    /// The part under `simplifications`, or `None` when none concerns it.
    fn simplified(&self, simplifications: &Simplifications) -> Option<Self> {
        let _ = simplifications;
        None
    }

    /// Where it is not smooth at the operating point of `frame` (default: smooth everywhere).
    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote> {
        let _ = frame;
        Vec::new()
    }
}

/// The object-safe form of [`Part`], implemented for every part: the model holds its parts as
/// `Box<dyn DynPart>` and calls the `f64` or the dual-number evaluation.
pub trait DynPart: Debug + Send + Sync {
    /// As [`Part::role`].
    fn role(&self) -> Role;
    /// As [`Part::signals_read`].
    fn signals_read(&self) -> Vec<usize>;
    /// As [`Part::signals_written`].
    fn signals_written(&self) -> Vec<usize>;
    /// As [`Part::output_signals`].
    fn output_signals(&self) -> Vec<usize>;
    /// [`Part::evaluate`] in `f64`.
    fn evaluate_real(&self, frame: &mut Frame<'_, f64>);
    /// [`Part::evaluate`] in dual numbers.
    fn evaluate_dual(&self, frame: &mut Frame<'_, Dual64>);
    /// As [`Part::energy`].
    fn energy(&self) -> Vec<Energy>;
    /// As [`Part::simplified`], boxed.
    fn simplified(&self, simplifications: &Simplifications) -> Option<Box<dyn DynPart>>;
    /// As [`Part::smoothness`].
    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote>;
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn DynPart>;
    /// The part as `Any`, for [`super::Compiled`] to recover its type.
    fn as_any(&self) -> &dyn Any;
}

impl<P: Part> DynPart for P {
    fn role(&self) -> Role {
        Part::role(self)
    }
    fn signals_read(&self) -> Vec<usize> {
        Part::signals_read(self)
    }
    fn signals_written(&self) -> Vec<usize> {
        Part::signals_written(self)
    }
    fn output_signals(&self) -> Vec<usize> {
        Part::output_signals(self)
    }
    fn evaluate_real(&self, frame: &mut Frame<'_, f64>) {
        self.evaluate(frame)
    }
    fn evaluate_dual(&self, frame: &mut Frame<'_, Dual64>) {
        self.evaluate(frame)
    }
    fn energy(&self) -> Vec<Energy> {
        Part::energy(self)
    }
    fn simplified(&self, simplifications: &Simplifications) -> Option<Box<dyn DynPart>> {
        Part::simplified(self, simplifications).map(|p| Box::new(p) as Box<dyn DynPart>)
    }
    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote> {
        Part::smoothness(self, frame)
    }
    fn clone_box(&self) -> Box<dyn DynPart> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

impl Clone for Box<dyn DynPart> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// The scalars a model evaluates in: `f64` and [`Dual64`].
pub trait ModelScalar: Scalar {
    /// Runs `part` on `frame` in this scalar.
    fn run(part: &dyn DynPart, frame: &mut Frame<'_, Self>);
    /// Calls `with` on this thread's workspace for this scalar (a fresh one if that is in use
    /// or gone, as during a thread's teardown).
    fn with_workspace(with: impl FnOnce(&mut Workspace<Self>));
}

// Inline in thread-local storage, not boxed: a type without drop glue needs neither a heap
// allocation nor a destructor registration, so even a thread's first evaluation allocates
// nothing; initialised as constants, so an access needs no check for lazy initialisation.
thread_local! {
    static REAL_WORKSPACE: RefCell<Workspace<f64>> = const { RefCell::new(Workspace::filled(0.0)) };
    static DUAL_WORKSPACE: RefCell<Workspace<Dual64>> =
        const { RefCell::new(Workspace::filled(Dual64 { re: 0.0, eps: 0.0 })) };
}

/// `with` on the workspace in `cell`, or on a fresh one when that is borrowed (a nested
/// evaluation) or gone (the thread's teardown).
#[inline(always)]
fn in_workspace<S: Scalar>(
    cell: &'static std::thread::LocalKey<RefCell<Workspace<S>>>,
    with: impl FnOnce(&mut Workspace<S>),
) {
    let mut with = Some(with);
    let _ = cell.try_with(|work| {
        if let Ok(mut work) = work.try_borrow_mut()
            && let Some(with) = with.take()
        {
            with(&mut work);
        }
    });
    if let Some(with) = with.take() {
        in_fresh_workspace(with);
    }
}

/// `with` on a fresh workspace: out of line, so the hot path does not reserve its stack.
#[cold]
#[inline(never)]
fn in_fresh_workspace<S: Scalar>(with: impl FnOnce(&mut Workspace<S>)) {
    with(&mut Workspace::new());
}

impl ModelScalar for f64 {
    #[inline(always)]
    fn run(part: &dyn DynPart, frame: &mut Frame<'_, Self>) {
        part.evaluate_real(frame)
    }
    #[inline(always)]
    fn with_workspace(with: impl FnOnce(&mut Workspace<Self>)) {
        in_workspace(&REAL_WORKSPACE, with)
    }
}

impl ModelScalar for Dual64 {
    #[inline(always)]
    fn run(part: &dyn DynPart, frame: &mut Frame<'_, Self>) {
        part.evaluate_dual(frame)
    }
    #[inline(always)]
    fn with_workspace(with: impl FnOnce(&mut Workspace<Self>)) {
        in_workspace(&DUAL_WORKSPACE, with)
    }
}
