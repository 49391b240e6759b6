//! How a model's right-hand side is evaluated, and which way each model takes: visible, never
//! a silent fallback.
//!
//! Contract: [`Evaluator::for_declared`] picks, for any declared model, the fastest
//! evaluation that gives the declared model's numbers: the reference's parts with every handle
//! a constant ([`EvaluationPath::PinnedReference`]); each healthy library drive chain as a
//! group of statically dispatched parts with its handles its block's base plus a table's
//! constants, the other parts one by one ([`EvaluationPath::PinnedChains`]); or the model's
//! own part-by-part evaluation ([`EvaluationPath::Declared`]). Each table is checked against
//! the declaration at construction, so a mismatch costs speed, never correctness.
//! [`Evaluator::path`] says which was taken and [`Evaluator::path_reason`] why.

use crate::chain_slots::{
    DirectChainSlots, DirectOwnSurfaceChainSlots, GearedChainSlots, GearedOwnSurfaceChainSlots,
};
use crate::design::{ChainKind, DeclaredChain, DeclaredModel};
use crate::reference_slots::ReferenceSlots;
use crate::switching::ContactFlanks;
use ema_control::{CascadeLoops, PositionSensing};
use ema_motor::MotorPart;
use ema_prsm::ScrewDrivePart;
use ema_solver::model::{
    Compiled, FixedCompiled, GroupScalar, Grouped, Model, ModelError, ModelScalar, PartGroup,
    PinnedGroup, PinnedSlots,
};
use ema_structure::{AerodynamicPart, MassPart, SpringPart};

/// Index of each input of the reference model.
pub mod inputs {
    /// Rod-position command, m.
    pub const POSITION_COMMAND: usize = 0;
    /// Slope of the command, m/s (the velocity feed-forward's).
    pub const COMMAND_RATE: usize = 1;
    /// External hinge force on the surface, N (added to `load.external_force`).
    pub const EXTERNAL_FORCE: usize = 2;
    /// How many.
    pub const COUNT: usize = 3;
}

/// The parts of [`crate::actuator::reference_model`] in its evaluation order: the chain's
/// elements (anchorage, screw drive, nut–rod, transmission, sensing, loops), the aerodynamic
/// load, then the bodies (rotor, housing, nut, rod, surface).
pub type ReferenceParts = (
    (
        SpringPart,
        ScrewDrivePart,
        SpringPart,
        SpringPart,
        PositionSensing,
        CascadeLoops,
    ),
    AerodynamicPart,
    (MotorPart, MassPart, MassPart, MassPart, MassPart),
);

/// The elements of a drive chain, in its evaluation order: anchorage, screw drive, nut–rod,
/// transmission, sensing, loops.
pub type ChainElements = (
    SpringPart,
    ScrewDrivePart,
    SpringPart,
    SpringPart,
    PositionSensing,
    CascadeLoops,
);

/// A drive chain's parts on a surface it does not own: its elements, then its bodies (rotor,
/// housing, nut, rod).
pub type ChainParts = (ChainElements, (MotorPart, MassPart, MassPart, MassPart));

/// A chain's local layout: the nodes before its block (the surface of a chain on another's
/// surface; none for a chain owning its surface, whose surface is in its block), and its two
/// inputs (the command and its slope).
const SHARED_SURFACE_NODES: usize = 2;
/// See [`SHARED_SURFACE_NODES`].
const CHAIN_INPUTS: usize = 2;

/// The evaluation positions of `chain`'s parts in `model` but its surface's mass (other
/// parts load the surface, so its body runs after them): the parts of a [`ChainParts`] group.
pub(crate) fn chain_group_positions(model: &Model, chain: &DeclaredChain) -> Vec<usize> {
    let surface = chain.handle.surface.position_state().map(|s| s.index());
    let accesses: Vec<_> = model.part_accesses().map(|(_, a)| a.clone()).collect();
    model
        .evaluation_positions(chain.parts.clone())
        .into_iter()
        .filter(|&p| {
            !accesses
                .get(p)
                .is_some_and(|a| surface.is_some_and(|s| a.derivatives_written.contains(&s)))
        })
        .collect()
}

/// `chain` of `model` as a pinned group, with the table of its kind.
fn chain_group(model: &Model, chain: &DeclaredChain) -> Result<Box<dyn PartGroup>, ModelError> {
    let positions = chain_group_positions(model, chain);
    let name = chain.label();
    Ok(match (chain.kind, chain.owns_surface) {
        (ChainKind::Geared, false) => Box::new(PinnedGroup::<
            ChainParts,
            GearedChainSlots,
            SHARED_SURFACE_NODES,
            CHAIN_INPUTS,
        >::new(model, positions, name)?),
        (ChainKind::DirectDrive, false) => Box::new(PinnedGroup::<
            ChainParts,
            DirectChainSlots,
            SHARED_SURFACE_NODES,
            CHAIN_INPUTS,
        >::new(model, positions, name)?),
        (ChainKind::Geared, true) => Box::new(PinnedGroup::<
            ChainParts,
            GearedOwnSurfaceChainSlots,
            0,
            CHAIN_INPUTS,
        >::new(model, positions, name)?),
        (ChainKind::DirectDrive, true) => Box::new(PinnedGroup::<
            ChainParts,
            DirectOwnSurfaceChainSlots,
            0,
            CHAIN_INPUTS,
        >::new(model, positions, name)?),
    })
}

/// States of the reference model (the pinned evaluation's fixed size).
pub const REFERENCE_STATES: usize = 14;

/// The reference model compiled, with its state and input counts and its handle indices
/// (the table generated from the reference declaration) as constants.
pub(crate) type PinnedReference =
    PinnedSlots<ReferenceParts, ReferenceSlots, REFERENCE_STATES, { inputs::COUNT }>;

/// Which evaluation a model takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvaluationPath {
    /// The reference's part list, statically dispatched, every handle index a constant.
    PinnedReference,
    /// Each of `pinned` of the model's `chains` drive chains as a pinned group (its parts
    /// statically dispatched, every handle index its block's base plus a constant, fixed at
    /// construction); the other parts one by one.
    PinnedChains {
        /// Chains evaluated as pinned groups.
        pinned: usize,
        /// Chains in the model.
        chains: usize,
    },
    /// The model's parts one by one, dispatched dynamically.
    Declared,
}

impl std::fmt::Display for EvaluationPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::PinnedReference => {
                f.write_str("pinned reference (static dispatch, constant handles)")
            }
            Self::PinnedChains { pinned, chains } => write!(
                f,
                "pinned chains ({pinned} of {chains} chains as groups with constant handles, \
                 the other parts part by part)"
            ),
            Self::Declared => f.write_str("declared (part by part, dynamic dispatch)"),
        }
    }
}

/// The evaluation of one model (see the module documentation).
// The pinned variant is held inline, not boxed: `rhs` then reaches the parts with no pointer
// to follow.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Kind {
    Pinned(PinnedReference),
    Grouped { grouped: Grouped, chains: usize },
    Declared(Model),
}

/// A model and the evaluation it takes.
#[derive(Debug, Clone)]
pub struct Evaluator {
    kind: Kind,
    reason: String,
}

impl Evaluator {
    /// The fastest evaluation of `model` that gives its numbers.
    pub fn new(model: Model) -> Self {
        match Compiled::new(model.clone())
            .and_then(FixedCompiled::new)
            .and_then(PinnedReference::new)
        {
            Ok(pinned) => Self {
                kind: Kind::Pinned(pinned),
                reason: "its parts are the reference's, with the reference's handles".into(),
            },
            Err(why) => Self {
                kind: Kind::Declared(model),
                reason: format!("not the reference model: {why}"),
            },
        }
    }

    /// The fastest evaluation of the declared model `declared`: the pinned reference where
    /// it is the reference, else each of its drive chains as a pinned group where the chain's
    /// parts are a kind the library has a table for (a healthy chain, geared or direct, on its
    /// own surface or another's), else part by part. The reason says which chains are not
    /// pinned, and why.
    pub fn for_declared(declared: &DeclaredModel) -> Self {
        let reference = Self::new(declared.model.clone());
        if reference.path() == EvaluationPath::PinnedReference {
            return reference;
        }
        let model = &declared.model;
        let mut groups = Vec::new();
        let mut left_out = Vec::new();
        for chain in &declared.chains {
            match chain_group(model, chain) {
                Ok(group) => groups.push(group),
                Err(why) => left_out.push(format!("`{}`: {why}", chain.label())),
            }
        }
        let chains = declared.chains.len();
        if groups.is_empty() {
            return Self {
                kind: Kind::Declared(model.clone()),
                reason: if left_out.is_empty() {
                    "the model has no drive chain".into()
                } else {
                    format!("no chain can be pinned: {}", left_out.join("; "))
                },
            };
        }
        let pinned = groups.len();
        match Grouped::new(model.clone(), groups) {
            Ok(grouped) => Self {
                kind: Kind::Grouped { grouped, chains },
                reason: if left_out.is_empty() {
                    format!("every chain is a healthy chain of a kind with a table ({pinned})")
                } else {
                    format!(
                        "{pinned} of {chains} chains pinned; not pinned: {}",
                        left_out.join("; ")
                    )
                },
            },
            Err(why) => Self {
                kind: Kind::Declared(model.clone()),
                reason: format!("the chains' groups do not fit the model: {why}"),
            },
        }
    }

    /// The path taken.
    pub fn path(&self) -> EvaluationPath {
        match &self.kind {
            Kind::Pinned(_) => EvaluationPath::PinnedReference,
            Kind::Grouped { grouped, chains } => EvaluationPath::PinnedChains {
                pinned: grouped.groups().count(),
                chains: *chains,
            },
            Kind::Declared(_) => EvaluationPath::Declared,
        }
    }

    /// Why that path.
    pub fn path_reason(&self) -> &str {
        &self.reason
    }

    /// The declared model.
    pub fn model(&self) -> &Model {
        match &self.kind {
            Kind::Pinned(pinned) => pinned.model(),
            Kind::Grouped { grouped, .. } => grouped.model(),
            Kind::Declared(model) => model,
        }
    }

    /// `f(x, u)` into `derivative`: as [`Model::derivatives`].
    #[inline]
    pub fn derivatives(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) {
        match &self.kind {
            Kind::Pinned(pinned) => {
                if let (Ok(state), Ok(inputs), Ok(derivative)) = (
                    <&[f64; REFERENCE_STATES]>::try_from(state),
                    <&[f64; inputs::COUNT]>::try_from(inputs),
                    <&mut [f64; REFERENCE_STATES]>::try_from(&mut *derivative),
                ) {
                    pinned.derivatives(state, inputs, derivative);
                } else {
                    // Wrong lengths: the slice evaluation writes NaN.
                    pinned
                        .compiled()
                        .derivatives_out_of_line(state, inputs, derivative);
                }
            }
            Kind::Grouped { grouped, .. } => grouped.derivatives(state, inputs, derivative),
            Kind::Declared(model) => model.derivatives(state, inputs, derivative),
        }
    }

    /// `f(x, u)` and every signal: as [`Model::evaluate`].
    pub fn evaluate(
        &self,
        state: &[f64],
        inputs: &[f64],
        derivative: &mut [f64],
        signals: &mut [f64],
    ) {
        self.evaluate_in(state, inputs, derivative, signals);
    }

    /// `f(x, u)` in any scalar a model evaluates in: as [`Model::derivatives_in`], on the
    /// same path (a seeded model's tangents give `∂f/∂x·v + ∂f/∂p`).
    pub fn derivatives_in<S: ModelScalar + GroupScalar>(
        &self,
        state: &[S],
        inputs: &[S],
        derivative: &mut [S],
    ) {
        match &self.kind {
            Kind::Pinned(pinned) => pinned.compiled().derivatives_in(state, inputs, derivative),
            Kind::Grouped { grouped, .. } => grouped.derivatives_in(state, inputs, derivative),
            Kind::Declared(model) => model.derivatives_in(state, inputs, derivative),
        }
    }

    /// `f(x, u)` and every signal in any scalar a model evaluates in: as
    /// [`Evaluator::evaluate`].
    pub fn evaluate_in<S: ModelScalar + GroupScalar>(
        &self,
        state: &[S],
        inputs: &[S],
        derivative: &mut [S],
        signals: &mut [S],
    ) {
        match &self.kind {
            Kind::Pinned(pinned) => pinned
                .compiled()
                .evaluate(state, inputs, derivative, signals),
            Kind::Grouped { grouped, .. } => grouped.evaluate(state, inputs, derivative, signals),
            Kind::Declared(model) => model.evaluate(state, inputs, derivative, signals),
        }
    }

    /// The exact `∂f/∂x`, row-major: as [`Model::state_jacobian_into`].
    pub fn state_jacobian_into(&self, state: &[f64], inputs: &[f64], out: &mut [f64]) -> bool {
        match &self.kind {
            Kind::Pinned(pinned) => pinned.compiled().state_jacobian_into(state, inputs, out),
            Kind::Grouped { grouped, .. } => grouped.state_jacobian_into(state, inputs, out),
            Kind::Declared(model) => model.state_jacobian_into(state, inputs, out),
        }
    }
}

use ema_solver::model::STACK_INPUT_COUNT as STACK_INPUTS;

/// A model's evaluation driven by inputs that are functions of time: the ODE the integrators
/// solve, `dx/dt = f(x, u(t))`, with the exact Jacobian, on whichever path the model takes.
#[derive(Debug, Clone)]
pub struct DrivenModel<U> {
    evaluator: Evaluator,
    inputs: U,
    /// Every clearance contact's flanks, the switching functions the implicit methods stop
    /// at.
    flanks: Vec<ContactFlanks>,
}

impl<U: ema_solver::model::InputSignal> DrivenModel<U> {
    /// `evaluator`'s model driven by `inputs`, with no switching function.
    pub fn new(evaluator: Evaluator, inputs: U) -> Self {
        Self {
            evaluator,
            inputs,
            flanks: Vec::new(),
        }
    }

    /// The declared model `declared` on its fastest path ([`Evaluator::for_declared`]) driven
    /// by `inputs`, with every chain's contact flanks as switching functions.
    pub fn for_declared(declared: &DeclaredModel, inputs: U) -> Self {
        let flanks = declared
            .chains
            .iter()
            .filter_map(|chain| {
                ContactFlanks::of(
                    &declared.model,
                    &chain.name("contact_deflection"),
                    0.5 * chain.parameters.prsm.clearance,
                )
            })
            .collect();
        Self {
            evaluator: Evaluator::for_declared(declared),
            inputs,
            flanks,
        }
    }

    /// The evaluation.
    pub fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.evaluator.model()
    }

    /// The inputs.
    pub fn inputs(&self) -> &U {
        &self.inputs
    }

    /// The inputs, to change between integrations: a co-simulation host sets them at each
    /// communication point, and the evaluation (and its pinned tables) is not rebuilt.
    pub fn inputs_mut(&mut self) -> &mut U {
        &mut self.inputs
    }

    /// The same evaluation driven by `inputs`.
    pub fn with_inputs(&self, inputs: U) -> Self
    where
        U: Clone,
    {
        Self {
            evaluator: self.evaluator.clone(),
            inputs,
            flanks: self.flanks.clone(),
        }
    }

    /// Calls `with` on the inputs at `time` (on the stack for up to eight inputs).
    #[inline(always)]
    pub fn at_time<R>(&self, time: f64, with: impl FnOnce(&[f64]) -> R) -> R {
        let count = self.model().input_count();
        if count <= STACK_INPUTS {
            let mut buffer = [0.0; STACK_INPUTS];
            self.inputs.inputs_into(time, &mut buffer, count);
            with(&buffer[..count])
        } else {
            let mut buffer = vec![0.0; count];
            self.inputs.inputs_at(time, &mut buffer);
            with(&buffer)
        }
    }

    /// `f` and every signal at `(time, state)`.
    pub fn evaluate(&self, time: f64, state: &[f64], derivative: &mut [f64], signals: &mut [f64]) {
        self.at_time(time, |inputs| {
            self.evaluator.evaluate(state, inputs, derivative, signals)
        })
    }
}

impl<U: ema_solver::model::InputSignal> ema_solver::system::OdeSystem for DrivenModel<U> {
    fn dimension(&self) -> usize {
        self.model().state_count()
    }

    fn state_name(&self, index: usize) -> &str {
        self.model()
            .state_names()
            .get(index)
            .map_or("?", String::as_str)
    }

    #[inline]
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]) {
        self.at_time(time, |inputs| {
            self.evaluator.derivatives(state, inputs, derivative)
        })
    }

    fn jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        self.at_time(time, |inputs| {
            self.evaluator.state_jacobian_into(state, inputs, out)
        })
    }

    fn switching_count(&self) -> usize {
        self.flanks.len() * ContactFlanks::COUNT
    }

    /// Every contact's flanks `δ ∓ α`, chain by chain.
    fn switching(&self, _time: f64, state: &[f64], out: &mut [f64]) {
        for (flanks, out) in self.flanks.iter().zip(out.chunks_mut(ContactFlanks::COUNT)) {
            flanks.write(state, out);
        }
    }

    fn switching_gradient(&self, _time: f64, state: &[f64], index: usize, out: &mut [f64]) -> bool {
        match self.flanks.get(index / ContactFlanks::COUNT) {
            Some(flanks) if out.len() == state.len() => {
                flanks.write_gradient(out);
                true
            }
            _ => false,
        }
    }

    /// The Jacobian with every clearance closed: at rest a nut floats inside its clearance,
    /// and the contact's spring, which sets the fastest mode once the nut is loaded, is not
    /// seen.
    fn stiffest_jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        let closed = self
            .model()
            .simplified(&ema_solver::model::Simplifications::only(
                ema_prsm::CLEARANCE_CLOSED,
            ));
        closed.state_count() == self.model().state_count()
            && self.at_time(time, |inputs| {
                closed.state_jacobian_into(state, inputs, out)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::ChainConnections;
    use crate::design::{BuildOptions, Design, ParameterSets};
    use crate::parameters::EmaParameters;
    use ema_solver::model::group_slots;
    use ema_structure::Mass;

    /// The canonical declaration of a chain of `kind`, on its own surface or another's: the
    /// command's inputs first, the surface (when not the chain's) next, the chain at the top
    /// level. Its layout is a chain's frame.
    fn canonical(kind: ChainKind, owns_surface: bool) -> DeclaredModel {
        let design = Design::new(
            "canonical chain",
            ParameterSets::single(EmaParameters::default()),
            move |m, cx| {
                let position_command = m.input("position_command");
                let command_rate = m.input("command_rate");
                let surface = if owns_surface {
                    None
                } else {
                    let mass = Mass::new(1.0, "structure.surface_inertia")?;
                    Some(m.add("surface", mass, ())?)
                };
                let connections = ChainConnections {
                    position_command,
                    command_rate,
                    surface,
                };
                cx.drive_chain(m, "", kind, connections)?;
                Ok(())
            },
        );
        design.build(&BuildOptions::default()).unwrap()
    }

    fn table(kind: ChainKind, owns_surface: bool) -> Vec<u8> {
        let declared = canonical(kind, owns_surface);
        let positions = chain_group_positions(&declared.model, &declared.chains[0]);
        group_slots::<ChainParts>(&declared.model, &positions).unwrap()
    }

    /// The text of `src/chain_slots.rs`.
    fn chain_slots_source() -> String {
        let rows = |slots: &[u8]| -> String {
            slots
                .chunks(16)
                .map(|row| {
                    let row: Vec<String> = row.iter().map(u8::to_string).collect();
                    format!("        {},\n", row.join(", "))
                })
                .collect()
        };
        let mut text = String::from(
            "//! Generated by `EMA_WRITE_SLOTS=1 cargo test -p ema-system slot_table` from the \
             canonical\n//! declarations of a drive chain: the handle indices of\n//! \
             [`crate::evaluation::ChainParts`] in a chain's local\n//! layout, in their visit \
             order. A chain is evaluated with them only where its handles follow\n//! the same \
             layout.\n\nuse ema_solver::model::SlotTable;\n",
        );
        for (name, doc, kind, owns) in [
            (
                "GearedChainSlots",
                "A geared chain on a surface it does not own.",
                ChainKind::Geared,
                false,
            ),
            (
                "DirectChainSlots",
                "A direct-drive chain on a surface it does not own.",
                ChainKind::DirectDrive,
                false,
            ),
            (
                "GearedOwnSurfaceChainSlots",
                "A geared chain owning its surface.",
                ChainKind::Geared,
                true,
            ),
            (
                "DirectOwnSurfaceChainSlots",
                "A direct-drive chain owning its surface.",
                ChainKind::DirectDrive,
                true,
            ),
        ] {
            text += &format!(
                "\n/// {doc}\n#[derive(Debug, Clone, Copy)]\npub(crate) struct {name};\n\nimpl \
                 SlotTable for {name} {{\n    #[rustfmt::skip]\n    const SLOTS: &'static [u8] \
                 = &[\n{}    ];\n}}\n",
                rows(&table(kind, owns))
            );
        }
        text
    }

    /// Two chains of `kind` on one surface under an aerodynamic load, the chains' sets
    /// differing (so a mix-up of their handles would show).
    fn pair(kind: ChainKind) -> DeclaredModel {
        let p = EmaParameters::default();
        let mut right = p;
        right.prsm.clearance = 3e-5;
        right.motor.viscous_friction *= 1.5;
        let sets = ParameterSets::shared(p)
            .with_set("left", p)
            .with_set("right", right);
        let design = Design::new("pair", sets, move |m, cx| {
            let position_command = m.input("position_command");
            let command_rate = m.input("command_rate");
            let external_force = m.input("external_force");
            let surface = m.add(
                "surface",
                Mass::new(2000.0, "structure.surface_inertia")?,
                (),
            )?;
            for side in ["left", "right"] {
                let connections = ChainConnections {
                    position_command,
                    command_rate,
                    surface: Some(surface),
                };
                m.scoped(side, |m| cx.drive_chain(m, side, kind, connections))?;
            }
            let load = ema_structure::AerodynamicConnections {
                surface,
                external_force,
                constant_external_force: 0.0,
            };
            m.add("aero", ema_structure::AerodynamicLoad::new(1e6)?, load)?;
            Ok(())
        });
        design.build(&BuildOptions::default()).unwrap()
    }

    fn pseudo_random(k: usize) -> f64 {
        ((k as f64 * 0.618_033_988_749_895).fract() - 0.5) * 2.0
    }

    /// The chains evaluated as pinned groups give the declared model's derivatives, signals
    /// and Jacobian, at states with the contacts open and closed and the loops saturated.
    #[test]
    fn pinned_chains_evaluate_as_the_declaration() {
        for kind in [ChainKind::Geared, ChainKind::DirectDrive] {
            let declared = pair(kind);
            let fast = Evaluator::for_declared(&declared);
            assert_eq!(
                fast.path(),
                EvaluationPath::PinnedChains {
                    pinned: 2,
                    chains: 2
                },
                "{}",
                fast.path_reason()
            );
            let model = &declared.model;
            let n = model.state_count();
            for trial in 0..40 {
                let state: Vec<f64> = (0..n)
                    .map(|i| {
                        let scale = [20.0, 30.0, 300.0, 1e-5, 1e-2][i % 5];
                        scale * pseudo_random(trial * n + i + 1)
                    })
                    .collect();
                let inputs = [1e-3 * pseudo_random(trial), 0.01, 50.0];
                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                let (mut sa, mut sb) = (
                    vec![0.0; model.signal_count()],
                    vec![0.0; model.signal_count()],
                );
                fast.evaluate(&state, &inputs, &mut a, &mut sa);
                model.evaluate(&state, &inputs, &mut b, &mut sb);
                let close = |x: &[f64], y: &[f64]| {
                    x.iter()
                        .zip(y)
                        .all(|(x, y)| (x - y).abs() <= 1e-13 * x.abs().max(y.abs()).max(1e-300))
                };
                assert!(close(&a, &b), "{kind:?} derivatives\n{a:?}\n{b:?}");
                assert!(close(&sa, &sb), "{kind:?} signals");
                let mut d = vec![0.0; n];
                fast.derivatives(&state, &inputs, &mut d);
                assert!(close(&d, &b), "{kind:?} derivatives only");
                let (mut ja, mut jb) = (vec![0.0; n * n], vec![0.0; n * n]);
                assert!(fast.state_jacobian_into(&state, &inputs, &mut ja));
                assert!(model.state_jacobian_into(&state, &inputs, &mut jb));
                assert!(close(&ja, &jb), "{kind:?} Jacobian");
            }
        }
    }

    /// A chain with a fault, or the heating, is not a kind with a table: it is evaluated part
    /// by part, and the reason says so.
    #[test]
    fn a_chain_without_a_table_is_said_to_run_part_by_part() {
        let mut p = EmaParameters::default();
        p.thermal.enabled = true;
        let declared = Design::reference(&p)
            .build(&BuildOptions::default())
            .unwrap();
        let evaluator = Evaluator::for_declared(&declared);
        assert_eq!(evaluator.path(), EvaluationPath::Declared);
        assert!(
            evaluator.path_reason().contains("no chain can be pinned"),
            "{}",
            evaluator.path_reason()
        );
    }

    /// `src/chain_slots.rs` is the table of the canonical chains' handle indices; with
    /// `EMA_WRITE_SLOTS=1` this test writes it.
    #[test]
    fn the_chain_slot_tables_are_the_canonical_declarations() {
        let text = chain_slots_source();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/chain_slots.rs");
        if std::env::var_os("EMA_WRITE_SLOTS").is_some() {
            std::fs::write(path, &text).unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(path).unwrap(),
            text,
            "the table is stale: EMA_WRITE_SLOTS=1 cargo test -p ema-system slot_table"
        );
    }
}
