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
use super::parameter::ParameterVisitor;
use crate::scalar::{Dual64, DualLanes, Probe, Scalar, constant};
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

/// Which way a power term of a part flows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PowerKind {
    /// Power the part takes in from outside the model at its inputs (the electrical power at
    /// a motor's terminals, the work of an external force), W; negative when it gives back.
    Supplied,
    /// Power the part turns into heat (copper, friction, damping), W.
    Dissipated,
}

/// One named power term of a part: the energy audit integrates it as a state
/// `{part}_{name}_energy` (J), and sums the terms of one name over the parts (`copper`,
/// `damping`, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PowerTerm {
    /// The term's name, local to the part.
    pub name: &'static str,
    /// Which way it flows.
    pub kind: PowerKind,
}

impl PowerTerm {
    /// A term of supplied power.
    pub const fn supplied(name: &'static str) -> Self {
        Self {
            name,
            kind: PowerKind::Supplied,
        }
    }

    /// A term of dissipated power.
    pub const fn dissipated(name: &'static str) -> Self {
        Self {
            name,
            kind: PowerKind::Dissipated,
        }
    }
}

/// Most power terms one part may state.
pub const MAX_POWER_TERMS: usize = 8;

/// A simplification a part may honour when a model is simplified (for linearisation, say),
/// named by the crate of the parts that honour it (`ema_prsm`'s `clearance_closed`). The
/// modelling layer gives the name no meaning: a part declares the names it honours
/// ([`Part::simplifications`]) and applies them in [`Part::simplified`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Simplification(&'static str);

impl Simplification {
    /// The simplification named `name`.
    pub const fn new(name: &'static str) -> Self {
        Self(name)
    }

    /// Its name.
    pub const fn name(self) -> &'static str {
        self.0
    }
}

impl core::fmt::Display for Simplification {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.0)
    }
}

/// The simplifications asked of a model's parts: each part applies those it honours, in
/// [`Part::simplified`].
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Simplifications {
    /// Every simplification, whatever its name.
    every: bool,
    /// The simplifications asked for by name (when not every one).
    named: Vec<Simplification>,
}

impl Simplifications {
    /// Every simplification every part honours (for an actuator, the linear model about rest
    /// of the model spec's section 5).
    pub const ALL: Self = Self {
        every: true,
        named: Vec::new(),
    };
    /// None: the model as it is.
    pub const NONE: Self = Self {
        every: false,
        named: Vec::new(),
    };

    /// `simplification` alone.
    pub fn only(simplification: Simplification) -> Self {
        Self::NONE.with(simplification)
    }

    /// These and `simplification`.
    pub fn with(mut self, simplification: Simplification) -> Self {
        if !self.named.contains(&simplification) {
            self.named.push(simplification);
        }
        self
    }

    /// Whether `simplification` is asked for.
    pub fn contains(&self, simplification: Simplification) -> bool {
        self.every || self.named.contains(&simplification)
    }
}

impl FromIterator<Simplification> for Simplifications {
    fn from_iter<I: IntoIterator<Item = Simplification>>(iter: I) -> Self {
        iter.into_iter().fold(Self::NONE, Self::with)
    }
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

    /// Of the signals it writes, those it writes with [`Frame::set_observer_signal`]: for observers, so
    /// a derivatives-only evaluation may skip them (it does not when another part of the
    /// model reads one).
    fn observer_signals(&self) -> Vec<usize> {
        Vec::new()
    }

    /// Its equations, on any scalar.
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>);

    /// The energy it stores (default: none), as the terms of the modal participation: kinetic
    /// energy on a velocity state, strain energy of a linear combination of states.
    fn energy(&self) -> Vec<Energy> {
        Vec::new()
    }

    /// The energy it holds at the operating point of `frame`, J: by default the sum of its
    /// [`Part::energy`] stores. A part whose store is not one of those (a winding's magnetic
    /// energy, a contact through a clearance) states it here. With [`Part::power_terms`] this
    /// closes the part's power balance: supplied − dissipated + the power its nodes give it =
    /// the rate of this energy.
    fn stored_energy<S: Scalar>(&self, frame: &Frame<'_, S>) -> S {
        stores_energy(&self.energy(), frame)
    }

    /// The power terms it states (at most [`MAX_POWER_TERMS`]; default: none), in the order
    /// [`Part::powers`] writes them.
    fn power_terms(&self) -> Vec<PowerTerm> {
        Vec::new()
    }

    /// Writes the value of each of its [`Part::power_terms`] at the operating point of
    /// `frame`, W, into `powers` (one slot per term). Called after every part of the model has
    /// been evaluated: every signal is written.
    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        let _ = (frame, powers);
    }

    /// The simplifications it honours in [`Part::simplified`] (default: none).
    fn simplifications(&self) -> Vec<Simplification> {
        Vec::new()
    }

    /// The part under `simplifications` (of those it honours, see [`Part::simplifications`]),
    /// or `None` when none concerns it.
    fn simplified(&self, simplifications: &Simplifications) -> Option<Self> {
        let _ = simplifications;
        None
    }

    /// Where it is not smooth at the operating point of `frame` (default: smooth everywhere).
    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote> {
        let _ = frame;
        Vec::new()
    }

    /// Shows `visit` every [`super::Parameter`] its equations read, each under its key local
    /// to the parameter set it was built from (`prsm.coulomb_torque`), always in the same
    /// order (default: none). A model seeded to differentiate by a key sets their tangents
    /// through it ([`super::Model::with_parameter_tangent`]); a number the part holds as a
    /// plain `f64` cannot be differentiated by.
    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        let _ = visit;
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
    /// As [`Part::observer_signals`].
    fn observer_signals(&self) -> Vec<usize>;
    /// [`Part::evaluate`] in `f64`.
    fn evaluate_real(&self, frame: &mut Frame<'_, f64>);
    /// [`Part::evaluate`] in dual numbers.
    fn evaluate_dual(&self, frame: &mut Frame<'_, Dual64>);
    /// [`Part::evaluate`] in the recording scalar.
    fn evaluate_probe(&self, frame: &mut Frame<'_, Probe>);
    /// [`Part::evaluate`] in dual numbers of several tangents.
    fn evaluate_lanes(&self, frame: &mut Frame<'_, DualLanes>);
    /// As [`Part::stored_energy`], in `f64`.
    fn stored_energy_real(&self, frame: &Frame<'_, f64>) -> f64;
    /// As [`Part::stored_energy`], in dual numbers.
    fn stored_energy_dual(&self, frame: &Frame<'_, Dual64>) -> Dual64;
    /// As [`Part::power_terms`].
    fn power_terms(&self) -> Vec<PowerTerm>;
    /// As [`Part::powers`], in `f64`.
    fn powers_real(&self, frame: &Frame<'_, f64>, powers: &mut [f64]);
    /// As [`Part::powers`], in dual numbers.
    fn powers_dual(&self, frame: &Frame<'_, Dual64>, powers: &mut [Dual64]);
    /// As [`Part::powers`], in the recording scalar.
    fn powers_probe(&self, frame: &Frame<'_, Probe>, powers: &mut [Probe]);
    /// As [`Part::powers`], in dual numbers of several tangents.
    fn powers_lanes(&self, frame: &Frame<'_, DualLanes>, powers: &mut [DualLanes]);
    /// As [`Part::energy`].
    fn energy(&self) -> Vec<Energy>;
    /// As [`Part::simplifications`].
    fn simplifications(&self) -> Vec<Simplification>;
    /// As [`Part::simplified`], boxed.
    fn simplified(&self, simplifications: &Simplifications) -> Option<Box<dyn DynPart>>;
    /// As [`Part::smoothness`].
    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote>;
    /// As [`Part::visit_parameters`].
    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>);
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
    fn observer_signals(&self) -> Vec<usize> {
        Part::observer_signals(self)
    }
    fn evaluate_real(&self, frame: &mut Frame<'_, f64>) {
        self.evaluate(frame)
    }
    fn evaluate_dual(&self, frame: &mut Frame<'_, Dual64>) {
        self.evaluate(frame)
    }
    fn evaluate_probe(&self, frame: &mut Frame<'_, Probe>) {
        self.evaluate(frame)
    }
    fn evaluate_lanes(&self, frame: &mut Frame<'_, DualLanes>) {
        self.evaluate(frame)
    }
    fn stored_energy_real(&self, frame: &Frame<'_, f64>) -> f64 {
        Part::stored_energy(self, frame)
    }
    fn stored_energy_dual(&self, frame: &Frame<'_, Dual64>) -> Dual64 {
        Part::stored_energy(self, frame)
    }
    fn power_terms(&self) -> Vec<PowerTerm> {
        Part::power_terms(self)
    }
    fn powers_real(&self, frame: &Frame<'_, f64>, powers: &mut [f64]) {
        Part::powers(self, frame, powers)
    }
    fn powers_dual(&self, frame: &Frame<'_, Dual64>, powers: &mut [Dual64]) {
        Part::powers(self, frame, powers)
    }
    fn powers_probe(&self, frame: &Frame<'_, Probe>, powers: &mut [Probe]) {
        Part::powers(self, frame, powers)
    }
    fn powers_lanes(&self, frame: &Frame<'_, DualLanes>, powers: &mut [DualLanes]) {
        Part::powers(self, frame, powers)
    }
    fn energy(&self) -> Vec<Energy> {
        Part::energy(self)
    }
    fn simplifications(&self) -> Vec<Simplification> {
        Part::simplifications(self)
    }
    fn simplified(&self, simplifications: &Simplifications) -> Option<Box<dyn DynPart>> {
        Part::simplified(self, simplifications).map(|p| Box::new(p) as Box<dyn DynPart>)
    }
    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote> {
        Part::smoothness(self, frame)
    }
    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        Part::visit_parameters(self, visit)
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

/// The energy of `stores` at the operating point of `frame`, J.
pub fn stores_energy<S: Scalar>(stores: &[Energy], frame: &Frame<'_, S>) -> S {
    let mut energy = constant::<S>(0.0);
    for Energy { store, .. } in stores {
        match store {
            EnergyStore::Kinetic { inertia, velocity } => {
                let v = frame.state(*velocity);
                energy += v * v * (0.5 * inertia);
            }
            EnergyStore::Strain {
                stiffness,
                deflection,
            } => {
                let mut d = constant::<S>(0.0);
                for (state, weight) in deflection {
                    d += frame.state(*state) * *weight;
                }
                energy += d * d * (0.5 * stiffness);
            }
        }
    }
    energy
}

/// The scalars a model evaluates in: `f64`, [`Dual64`] and the recording [`Probe`].
pub trait ModelScalar: Scalar {
    /// Runs `part` on `frame` in this scalar.
    fn run(part: &dyn DynPart, frame: &mut Frame<'_, Self>);
    /// Writes `part`'s power terms at `frame` into `powers`, in this scalar.
    fn powers(part: &dyn DynPart, frame: &Frame<'_, Self>, powers: &mut [Self]);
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
    static LANES_WORKSPACE: RefCell<Workspace<DualLanes>> = const {
        RefCell::new(Workspace::filled(DualLanes {
            re: 0.0,
            eps: num_dual::Derivative(None),
        }))
    };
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
    fn powers(part: &dyn DynPart, frame: &Frame<'_, Self>, powers: &mut [Self]) {
        part.powers_real(frame, powers)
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
    fn powers(part: &dyn DynPart, frame: &Frame<'_, Self>, powers: &mut [Self]) {
        part.powers_dual(frame, powers)
    }
    #[inline(always)]
    fn with_workspace(with: impl FnOnce(&mut Workspace<Self>)) {
        in_workspace(&DUAL_WORKSPACE, with)
    }
}

impl ModelScalar for DualLanes {
    #[inline(always)]
    fn run(part: &dyn DynPart, frame: &mut Frame<'_, Self>) {
        part.evaluate_lanes(frame)
    }
    #[inline(always)]
    fn powers(part: &dyn DynPart, frame: &Frame<'_, Self>, powers: &mut [Self]) {
        part.powers_lanes(frame, powers)
    }
    #[inline(always)]
    fn with_workspace(with: impl FnOnce(&mut Workspace<Self>)) {
        in_workspace(&LANES_WORKSPACE, with)
    }
}

impl ModelScalar for Probe {
    fn run(part: &dyn DynPart, frame: &mut Frame<'_, Self>) {
        part.evaluate_probe(frame)
    }
    fn powers(part: &dyn DynPart, frame: &Frame<'_, Self>, powers: &mut [Self]) {
        part.powers_probe(frame, powers)
    }
    // Probes are rare (one per part at build): a fresh workspace each time.
    fn with_workspace(with: impl FnOnce(&mut Workspace<Self>)) {
        in_fresh_workspace(with)
    }
}
