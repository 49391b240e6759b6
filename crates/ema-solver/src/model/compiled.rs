//! A model whose parts' types are named, in evaluation order, so that one evaluation is one
//! monomorphised function: no dynamic dispatch, every part's equations inlined into the next.
//!
//! The declaration stays the single source of the model: [`Compiled::new`] takes the built
//! [`Model`] and recovers each part's concrete type from it (in the model's causal order), so
//! the compiled form evaluates exactly the parts the declaration holds, with the same handles,
//! in the same order, and returns the same numbers to the bit. Naming a type list that does
//! not match the declaration is a [`ModelError::PartListMismatch`], never a different model.
//!
//! The part list is a tuple `(P₁, P₂, …)` of up to 12 [`Part`] types (the largest tuple the
//! standard library gives `Debug` and `Clone`); nest tuples for more: a tuple of part lists is
//! a part list.

use super::error::ModelError;
use super::frame::Frame;
use super::frame::{MAX_INPUTS, MAX_STATES, Workspace};
use super::handles::{Handles, SlotRecorder, SlotVisitor, SlotWriter};
use super::model::Model;
use super::part::{DynPart, ModelScalar, Part};
use crate::scalar::Scalar;
use core::fmt::Debug;
use core::marker::PhantomData;

/// Parts of known types in evaluation order (see the module documentation).
pub trait PartList: Clone + Debug + Send + Sync + 'static {
    /// How many parts the list holds.
    const LEN: usize;

    /// The list's parts taken, in order, from `parts` (which must hold exactly `LEN` of them,
    /// after `offset` already taken); on a mismatch, the position and the type expected there.
    fn take(parts: &[&dyn DynPart], offset: usize) -> Result<Self, (usize, &'static str)>;

    /// Every part's equations, in order.
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>);
}

impl<P: Part> PartList for P {
    const LEN: usize = 1;

    fn take(parts: &[&dyn DynPart], offset: usize) -> Result<Self, (usize, &'static str)> {
        parts
            .get(offset)
            .and_then(|part| part.as_any().downcast_ref::<P>())
            .cloned()
            .ok_or((offset, core::any::type_name::<P>()))
    }

    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        Part::evaluate(self, frame);
    }
}

macro_rules! part_list_for_tuples {
    ($($list:ident),+) => {
        impl<$($list: PartList),+> PartList for ($($list,)+) {
            const LEN: usize = 0 $(+ $list::LEN)+;

            #[allow(non_snake_case, unused_assignments)]
            fn take(
                parts: &[&dyn DynPart],
                offset: usize,
            ) -> Result<Self, (usize, &'static str)> {
                let mut at = offset;
                $(
                    let $list = $list::take(parts, at)?;
                    at += $list::LEN;
                )+
                Ok(($($list,)+))
            }

            #[inline(always)]
            #[allow(non_snake_case)]
            fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
                let ($($list,)+) = self;
                $( $list.evaluate(frame); )+
            }
        }
    };
}

for_tuples_up_to_twelve!(part_list_for_tuples);

/// A [`Model`] evaluated through the part list `L` (see the module documentation).
#[derive(Debug, Clone)]
pub struct Compiled<L> {
    model: Model,
    parts: L,
}

impl<L: PartList> Compiled<L> {
    /// `model` with its parts recovered as `L`.
    ///
    /// # Errors
    /// [`ModelError::PartListMismatch`] when the model's parts, in evaluation order, are not
    /// of the types `L` names (which part, and what was expected there).
    pub fn new(model: Model) -> Result<Self, ModelError> {
        if model.has_energy_audit() {
            return Err(ModelError::NotCompilable {
                reason: "its energy audit's quadratures are evaluated with the parts' powers, \
                         which a part list does not hold"
                    .into(),
            });
        }
        let parts: Vec<(&str, &dyn DynPart)> = model.parts_in_order().collect();
        let dyn_parts: Vec<&dyn DynPart> = parts.iter().map(|(_, p)| *p).collect();
        let mismatch = |position: usize, expected: &'static str| ModelError::PartListMismatch {
            position,
            part: parts
                .get(position)
                .map_or_else(|| "(none)".to_owned(), |(name, _)| (*name).to_owned()),
            expected: expected.to_owned(),
            model_parts: parts.len(),
            list_parts: L::LEN,
        };
        if parts.len() != L::LEN {
            return Err(mismatch(
                parts.len().min(L::LEN),
                "a list of the model's length",
            ));
        }
        let list = L::take(&dyn_parts, 0).map_err(|(at, expected)| mismatch(at, expected))?;
        Ok(Self { model, parts: list })
    }

    /// The declared model (names, linearisation, energy terms).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// As [`Model::evaluate`], dispatched statically.
    #[inline]
    pub fn evaluate<S: ModelScalar>(
        &self,
        state: &[S],
        inputs: &[S],
        derivative: &mut [S],
        signals: &mut [S],
    ) {
        self.model
            .evaluate_with(state, inputs, derivative, Some(signals), |frame| {
                self.parts.evaluate(frame)
            });
    }

    /// As [`Model::derivatives`], dispatched statically.
    #[inline]
    pub fn derivatives(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) {
        self.model
            .evaluate_with(state, inputs, derivative, None, |frame| {
                self.parts.evaluate(frame)
            });
    }

    /// As [`Model::derivatives_in`], dispatched statically.
    #[inline]
    pub fn derivatives_in<S: ModelScalar>(&self, state: &[S], inputs: &[S], derivative: &mut [S]) {
        self.model
            .evaluate_with(state, inputs, derivative, None, |frame| {
                self.parts.evaluate(frame)
            });
    }

    /// As [`Self::derivatives`], never inlined: the rare paths of a fixed-size evaluation,
    /// kept out of its code so the hot path stays small.
    #[cold]
    #[inline(never)]
    pub fn derivatives_out_of_line(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) {
        self.derivatives(state, inputs, derivative);
    }

    /// As [`Model::state_jacobian_into`], dispatched statically.
    pub fn state_jacobian_into(&self, state: &[f64], inputs: &[f64], out: &mut [f64]) -> bool {
        self.model
            .state_jacobian_with(state, inputs, out, |x, u, dx| {
                self.model
                    .evaluate_with(x, u, dx, None, |frame| self.parts.evaluate(frame))
            })
    }
}

/// A [`Compiled`] model whose state and input counts are the constants `STATES` and `INPUTS`,
/// checked once at construction: an evaluation then needs no length check, and the workspace's
/// copies in and out are a few vector moves instead of calls to `memcpy` and `memset`.
#[derive(Debug, Clone)]
pub struct FixedCompiled<L, const STATES: usize, const INPUTS: usize> {
    compiled: Compiled<L>,
}

impl<L: PartList, const STATES: usize, const INPUTS: usize> FixedCompiled<L, STATES, INPUTS> {
    /// `compiled` with its counts checked against the constants.
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] when the model has not `STATES` states (`what:
    /// "states"`) or not `INPUTS` inputs (`"inputs"`).
    pub fn new(compiled: Compiled<L>) -> Result<Self, ModelError> {
        let model = compiled.model();
        for (what, expected, given, capacity) in [
            ("states", model.state_count(), STATES, MAX_STATES),
            ("inputs", model.input_count(), INPUTS, MAX_INPUTS),
        ] {
            // A model never exceeds the capacity, so a matching count is within it too.
            if given != expected || given > capacity {
                return Err(ModelError::DimensionMismatch {
                    what,
                    expected,
                    given,
                });
            }
        }
        Ok(Self { compiled })
    }

    /// The compiled model (evaluations over slices, the Jacobian).
    pub fn compiled(&self) -> &Compiled<L> {
        &self.compiled
    }

    /// The declared model.
    pub fn model(&self) -> &Model {
        self.compiled.model()
    }

    /// As [`Compiled::derivatives`], on arrays.
    #[inline]
    pub fn derivatives(
        &self,
        state: &[f64; STATES],
        inputs: &[f64; INPUTS],
        derivative: &mut [f64; STATES],
    ) {
        if self.compiled.model.observer_signals_read() {
            // A part reads an observer's signal: every signal is written, as over slices.
            self.compiled
                .derivatives_out_of_line(state, inputs, derivative);
            return;
        }
        <f64 as ModelScalar>::with_workspace(|work| {
            let mut frame = work.fixed_frame(state, inputs, false);
            self.compiled.parts.evaluate(&mut frame);
            frame.copy_fixed_derivatives(derivative);
        });
    }
}

/// A [`PartList`] evaluated part by part with its handle indices written from a table, each
/// part copied just before its equations run, so that the copy's indices are constants the
/// compiler folds into the part's code. (A copy of the whole list made up front is not
/// folded: it stays in memory, and costs more than it saves; docs/performance.md.)
pub trait PinnedPartList: PartList + Handles {
    /// Every part's equations, in order, each on a copy with the table's indices.
    fn evaluate_pinned<S: Scalar, V: SlotVisitor>(&self, frame: &mut Frame<'_, S>, table: &mut V);
}

impl<P: Part + Handles> PinnedPartList for P {
    #[inline(always)]
    fn evaluate_pinned<S: Scalar, V: SlotVisitor>(&self, frame: &mut Frame<'_, S>, table: &mut V) {
        let mut part = self.clone();
        part.visit_handles(table);
        Part::evaluate(&part, frame);
    }
}

macro_rules! pinned_part_list_for_tuples {
    ($($list:ident),+) => {
        impl<$($list: PinnedPartList),+> PinnedPartList for ($($list,)+) {
            #[inline(always)]
            #[allow(non_snake_case)]
            fn evaluate_pinned<S: Scalar, V: SlotVisitor>(
                &self,
                frame: &mut Frame<'_, S>,
                table: &mut V,
            ) {
                let ($($list,)+) = self;
                $( $list.evaluate_pinned(frame, table); )+
            }
        }
    };
}

for_tuples_up_to_twelve!(pinned_part_list_for_tuples);

/// The handle indices of a part list, fixed when the program is compiled: the list's
/// [`Handles`] visit order, generated from the declaration (see [`PinnedSlots`]).
pub trait SlotTable: Clone + Copy + Debug + Send + Sync + 'static {
    /// Every index, in visit order.
    const SLOTS: &'static [u8];
}

impl<L: PartList + Handles> Compiled<L> {
    /// Every handle index of the parts, in their visit order: the table a [`SlotTable`]
    /// holds for this model.
    pub fn handle_slots(&self) -> Vec<u8> {
        let mut recorder = SlotRecorder::default();
        self.parts.clone().visit_handles(&mut recorder);
        recorder.slots
    }
}

/// A [`FixedCompiled`] model whose handle indices are the table `T`, checked once at
/// construction: each part is evaluated on a copy with the table's indices written in, so
/// every index is a constant where the evaluation is compiled. The evaluation runs in a
/// workspace on the stack: with constant indices the compiler keeps the slots used in
/// registers and drops the rest, so the state is loaded once and each derivative stored once.
///
/// The numbers are those of [`FixedCompiled`] to the bit (the indices written are the ones
/// the parts hold); only the code differs.
#[derive(Debug, Clone)]
pub struct PinnedSlots<L, T, const STATES: usize, const INPUTS: usize> {
    fixed: FixedCompiled<L, STATES, INPUTS>,
    table: PhantomData<T>,
}

impl<L, T, const STATES: usize, const INPUTS: usize> PinnedSlots<L, T, STATES, INPUTS>
where
    L: PinnedPartList,
    T: SlotTable,
{
    /// `fixed` with its handles checked against the table.
    ///
    /// # Errors
    /// [`ModelError::SlotTableMismatch`] when the parts' handles are not the table's (the
    /// first index that differs, or the two lengths); [`ModelError::ObserverSignalsRead`] when a part
    /// reads an observer's signal.
    pub fn new(fixed: FixedCompiled<L, STATES, INPUTS>) -> Result<Self, ModelError> {
        // Checked here so that the evaluation has no branch for it.
        if fixed.model().observer_signals_read() {
            return Err(ModelError::ObserverSignalsRead);
        }
        let slots = fixed.compiled().handle_slots();
        let table = T::SLOTS;
        let mismatch = |reason: String| ModelError::SlotTableMismatch {
            table: core::any::type_name::<T>(),
            reason,
        };
        if slots.len() != table.len() {
            return Err(mismatch(format!(
                "the parts hold {} handle indices and the table {}",
                slots.len(),
                table.len()
            )));
        }
        if let Some((at, (held, listed))) = slots
            .iter()
            .zip(table)
            .enumerate()
            .find(|(_, (held, listed))| held != listed)
        {
            return Err(mismatch(format!(
                "index {at} is {held} in the parts and {listed} in the table"
            )));
        }
        Ok(Self {
            fixed,
            table: PhantomData,
        })
    }

    /// The model with its counts as constants.
    pub fn fixed(&self) -> &FixedCompiled<L, STATES, INPUTS> {
        &self.fixed
    }

    /// The compiled model (evaluations over slices, with signals; the Jacobian).
    pub fn compiled(&self) -> &Compiled<L> {
        self.fixed.compiled()
    }

    /// The declared model.
    pub fn model(&self) -> &Model {
        self.fixed.model()
    }

    /// As [`FixedCompiled::derivatives`], every index a constant.
    #[inline]
    pub fn derivatives(
        &self,
        state: &[f64; STATES],
        inputs: &[f64; INPUTS],
        derivative: &mut [f64; STATES],
    ) {
        let compiled = &self.fixed.compiled;
        let mut work = Workspace::filled(0.0);
        let mut frame = work.fixed_frame(state, inputs, false);
        let mut table = SlotWriter {
            slots: T::SLOTS,
            at: 0,
        };
        compiled.parts.evaluate_pinned(&mut frame, &mut table);
        frame.copy_fixed_derivatives(derivative);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelBuilder, Role, Signal, TranslationalNode};
    use crate::ports::Force;

    #[derive(Debug, Clone)]
    struct PointMass {
        node: TranslationalNode,
        mass: f64,
    }
    impl Part for PointMass {
        fn role(&self) -> Role {
            Role::Body
        }
        fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
            let motion = frame.motion(self.node);
            let force = frame.net_force(self.node);
            if let (Some(x), Some(v)) = (self.node.position_state(), self.node.velocity_state()) {
                frame.set_derivative(x, motion.velocity);
                frame.set_derivative(v, force.value() / self.mass);
            }
        }
    }

    /// A spring-damper between two nodes, either of which may be the ground.
    #[derive(Debug, Clone)]
    struct Spring {
        a: TranslationalNode,
        b: TranslationalNode,
        stiffness: f64,
        force: Signal<Force>,
    }
    impl Part for Spring {
        fn role(&self) -> Role {
            Role::Element
        }
        fn signals_written(&self) -> Vec<usize> {
            vec![self.force.index()]
        }
        fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
            let stretch = frame.motion(self.a).position - frame.motion(self.b).position;
            let f = Force(stretch * self.stiffness + frame.motion(self.a).velocity * 0.1);
            frame.apply_force(self.a, -f);
            frame.apply_force(self.b, f);
            frame.set_signal(self.force, f.value());
        }
    }

    impl Handles for PointMass {
        fn visit_handles<V: crate::model::SlotVisitor>(&mut self, visitor: &mut V) {
            crate::visit_fields!(self, visitor; node);
        }
    }

    impl Handles for Spring {
        fn visit_handles<V: crate::model::SlotVisitor>(&mut self, visitor: &mut V) {
            crate::visit_fields!(self, visitor; a, b, force);
        }
    }

    /// Ground — spring — mass — spring — mass.
    fn two_masses() -> Model {
        let mut m = ModelBuilder::new();
        let first = m.translational_node("first");
        let second = m.translational_node("second");
        m.part(
            "first",
            PointMass {
                node: first,
                mass: 2.0,
            },
        );
        m.part(
            "second",
            PointMass {
                node: second,
                mass: 0.5,
            },
        );
        for (name, a, b, stiffness) in [
            ("ground_spring", first, TranslationalNode::GROUND, 3.0),
            ("coupling", second, first, 7.0),
        ] {
            let force = m.signal(name, "force");
            m.part(
                name,
                Spring {
                    a,
                    b,
                    stiffness,
                    force,
                },
            );
        }
        m.build().unwrap()
    }

    type TwoMasses = ((Spring, Spring), (PointMass, PointMass));

    #[test]
    fn compiled_and_declared_agree_to_the_bit_and_the_ground_takes_nothing() {
        let model = two_masses();
        let compiled = Compiled::<TwoMasses>::new(model.clone()).unwrap();
        let state = [0.3, -1.2, -0.7, 2.5];
        let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
        let (mut sa, mut sb) = ([0.0; 2], [0.0; 2]);
        compiled.evaluate(&state, &[], &mut a, &mut sa);
        model.evaluate(&state, &[], &mut b, &mut sb);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        assert_eq!(sa.map(f64::to_bits), sb.map(f64::to_bits));
        // The hand-written equations: the ground spring's force reaches the first mass only.
        let ground_force = 3.0 * 0.3 + 0.1 * -1.2;
        let coupling = 7.0 * (-0.7 - 0.3) + 0.1 * 2.5;
        assert_eq!(sa, [ground_force, coupling]);
        assert!((a[1] - (-ground_force + coupling) / 2.0).abs() < 1e-15);
        assert!((a[3] - -coupling / 0.5).abs() < 1e-15);
        // Evaluated again, nothing accumulates in the ground's slot or the derivatives.
        compiled.evaluate(&state, &[], &mut a, &mut sa);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        let (mut ja, mut jb) = ([0.0; 16], [0.0; 16]);
        assert!(compiled.state_jacobian_into(&state, &[], &mut ja));
        assert!(model.state_jacobian_into(&state, &[], &mut jb));
        assert_eq!(ja.map(f64::to_bits), jb.map(f64::to_bits));
        assert_eq!(ja[4 + 2], 7.0 / 2.0);
    }

    #[test]
    fn fixed_sizes_evaluate_as_slices_and_other_sizes_are_refused() {
        let compiled = Compiled::<TwoMasses>::new(two_masses()).unwrap();
        let fixed = FixedCompiled::<TwoMasses, 4, 0>::new(compiled.clone()).unwrap();
        let state = [0.3, -1.2, -0.7, 2.5];
        let (mut a, mut b) = ([f64::NAN; 4], [0.0; 4]);
        fixed.derivatives(&state, &[], &mut a);
        compiled.derivatives(&state, &[], &mut b);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        // The second mass accelerates under the coupling spring alone.
        let coupling = 7.0 * (-0.7 - 0.3) + 0.1 * 2.5;
        assert!((a[3] - -coupling / 0.5).abs() < 1e-15);
        let error = FixedCompiled::<TwoMasses, 5, 0>::new(compiled.clone()).unwrap_err();
        assert!(matches!(
            error,
            ModelError::DimensionMismatch {
                what: "states",
                expected: 4,
                given: 5
            }
        ));
        let error = FixedCompiled::<TwoMasses, 4, 1>::new(compiled).unwrap_err();
        assert!(matches!(
            error,
            ModelError::DimensionMismatch {
                what: "inputs",
                expected: 0,
                given: 1
            }
        ));
    }

    /// A spring from a node to the ground whose force signal is for observers only.
    #[derive(Debug, Clone)]
    struct ObservedSpring {
        node: TranslationalNode,
        stiffness: f64,
        force: Signal<Force>,
    }
    impl Part for ObservedSpring {
        fn role(&self) -> Role {
            Role::Element
        }
        fn signals_written(&self) -> Vec<usize> {
            vec![self.force.index()]
        }
        fn observer_signals(&self) -> Vec<usize> {
            vec![self.force.index()]
        }
        fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
            let f = Force(frame.motion(self.node).position * self.stiffness);
            frame.apply_force(self.node, -f);
            frame.set_observer_signal(self.force, f.value());
        }
    }

    /// Reads the spring's force anyway and pushes the node back with half of it.
    #[derive(Debug, Clone)]
    struct Follower {
        node: TranslationalNode,
        force: Signal<Force>,
    }
    impl Part for Follower {
        fn role(&self) -> Role {
            Role::Element
        }
        fn signals_read(&self) -> Vec<usize> {
            vec![self.force.index()]
        }
        fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
            let half = Force(frame.signal(self.force) * 0.5);
            frame.apply_force(self.node, half);
        }
    }

    impl Handles for ObservedSpring {
        fn visit_handles<V: crate::model::SlotVisitor>(&mut self, visitor: &mut V) {
            crate::visit_fields!(self, visitor; node, force);
        }
    }

    impl Handles for Follower {
        fn visit_handles<V: crate::model::SlotVisitor>(&mut self, visitor: &mut V) {
            crate::visit_fields!(self, visitor; node, force);
        }
    }

    /// The observed models' handles (spring, follower, mass), as recorded.
    #[derive(Debug, Clone, Copy)]
    struct ObservedSlots;
    impl SlotTable for ObservedSlots {
        const SLOTS: &'static [u8] = &[0, 1, 0, 0, 1, 0, 0, 1];
    }

    /// A 2 kg mass on a 3 N/m spring to the ground, with or without the follower.
    fn observed(follower: bool) -> Model {
        let mut m = ModelBuilder::new();
        let node = m.translational_node("mass");
        m.part("mass", PointMass { node, mass: 2.0 });
        let force = m.signal("spring", "force");
        m.part(
            "spring",
            ObservedSpring {
                node,
                stiffness: 3.0,
                force,
            },
        );
        if follower {
            m.part("follower", Follower { node, force });
        }
        m.build().unwrap()
    }

    #[test]
    fn observers_signals_are_skipped_only_where_no_part_reads_them() {
        let state = [0.4, 0.0];
        for (follower, net_force) in [(false, -3.0 * 0.4), (true, -3.0 * 0.4 * 0.5)] {
            let model = observed(follower);
            assert_eq!(model.observer_signals_read(), follower);
            let expected = net_force / 2.0;
            let (mut with_signals, mut signals) = ([f64::NAN; 2], [f64::NAN; 1]);
            model.evaluate(&state, &[], &mut with_signals, &mut signals);
            assert_eq!(signals, [3.0 * 0.4], "the observers see the force");
            let mut declared = [f64::NAN; 2];
            model.derivatives(&state, &[], &mut declared);
            let mut fixed = [f64::NAN; 2];
            if follower {
                type List = (ObservedSpring, Follower, PointMass);
                let compiled = Compiled::<List>::new(model).unwrap();
                assert_eq!(compiled.handle_slots(), ObservedSlots::SLOTS);
                let fixed_list = FixedCompiled::<List, 2, 0>::new(compiled).unwrap();
                // The table matches, but the pinned evaluation writes no signal the
                // follower could read: refused, so the actuator evaluates as declared.
                let pinned = PinnedSlots::<List, ObservedSlots, 2, 0>::new(fixed_list.clone());
                assert!(
                    matches!(pinned, Err(ModelError::ObserverSignalsRead)),
                    "{pinned:?}"
                );
                fixed_list.derivatives(&state, &[], &mut fixed);
            } else {
                type List = (ObservedSpring, PointMass);
                let compiled = Compiled::<List>::new(model).unwrap();
                FixedCompiled::<List, 2, 0>::new(compiled)
                    .unwrap()
                    .derivatives(&state, &[], &mut fixed);
            }
            for derivative in [with_signals, declared, fixed] {
                assert!((derivative[1] - expected).abs() < 1e-15, "{derivative:?}");
                assert_eq!(derivative.map(f64::to_bits), with_signals.map(f64::to_bits));
            }
        }
    }

    #[test]
    fn a_list_of_other_types_or_length_is_refused() {
        let model = two_masses();
        let error = Compiled::<(Spring, PointMass, Spring, PointMass)>::new(model.clone());
        assert!(matches!(
            error,
            Err(ModelError::PartListMismatch { position: 1, .. })
        ));
        let error = Compiled::<(Spring, Spring, PointMass)>::new(model).unwrap_err();
        assert!(
            error
                .to_string()
                .contains("names 3 parts and the model has 4")
        );
    }

    #[test]
    fn a_model_beyond_the_workspace_is_refused_at_build() {
        let mut m = ModelBuilder::new();
        for i in 0..=crate::model::MAX_STATES / 2 {
            let node = m.translational_node(&format!("mass{i}"));
            m.part(&format!("mass{i}"), PointMass { node, mass: 1.0 });
        }
        let error = m.build().unwrap_err();
        assert!(
            matches!(
                error,
                ModelError::TooLarge {
                    what: "states",
                    capacity: crate::model::MAX_STATES,
                    ..
                }
            ),
            "{error}"
        );
    }

    /// The two masses' handles as the declaration lays them out: the first mass's node owns
    /// states 0 and 1, the second's 2 and 3, the ground is 255, and the springs' forces are
    /// signals 0 and 1; in evaluation order (springs, then masses).
    #[derive(Debug, Clone, Copy)]
    struct TwoMassSlots;
    impl SlotTable for TwoMassSlots {
        const SLOTS: &'static [u8] = &[0, 1, 255, 255, 0, 2, 3, 0, 1, 1, 0, 1, 2, 3];
    }

    /// [`TwoMassSlots`] with the coupling spring's second node moved to the second mass.
    #[derive(Debug, Clone, Copy)]
    struct MovedSlots;
    impl SlotTable for MovedSlots {
        const SLOTS: &'static [u8] = &[0, 1, 255, 255, 0, 2, 3, 2, 3, 1, 0, 1, 2, 3];
    }

    /// [`TwoMassSlots`] without the second mass.
    #[derive(Debug, Clone, Copy)]
    struct ShortSlots;
    impl SlotTable for ShortSlots {
        const SLOTS: &'static [u8] = &[0, 1, 255, 255, 0, 2, 3, 0, 1, 1, 0, 1];
    }

    #[test]
    fn pinned_slots_evaluate_as_the_declaration_and_other_tables_are_refused() {
        let compiled = Compiled::<TwoMasses>::new(two_masses()).unwrap();
        assert_eq!(compiled.handle_slots(), TwoMassSlots::SLOTS);
        let fixed = FixedCompiled::<TwoMasses, 4, 0>::new(compiled.clone()).unwrap();
        let pinned = PinnedSlots::<TwoMasses, TwoMassSlots, 4, 0>::new(fixed.clone()).unwrap();
        for k in 0..20 {
            let phase = f64::from(k);
            let state = [
                (phase * 0.3).sin(),
                (phase * 0.7).cos(),
                (phase * 1.1).sin() * 2.0,
                -(phase * 0.5).cos(),
            ];
            let (mut a, mut b) = ([f64::NAN; 4], [f64::NAN; 4]);
            pinned.derivatives(&state, &[], &mut a);
            fixed.derivatives(&state, &[], &mut b);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
            let ground_force = 3.0 * state[0] + 0.1 * state[1];
            let coupling = 7.0 * (state[2] - state[0]) + 0.1 * state[3];
            assert!((a[1] - (-ground_force + coupling) / 2.0).abs() < 1e-14);
            assert!((a[3] - -coupling / 0.5).abs() < 1e-14);
        }
        let moved = PinnedSlots::<TwoMasses, MovedSlots, 4, 0>::new(fixed.clone()).unwrap_err();
        let text = moved.to_string();
        assert!(
            matches!(moved, ModelError::SlotTableMismatch { .. })
                && text.contains("index 7 is 0 in the parts and 2 in the table"),
            "{text}"
        );
        let short = PinnedSlots::<TwoMasses, ShortSlots, 4, 0>::new(fixed).unwrap_err();
        assert!(
            short
                .to_string()
                .contains("the parts hold 14 handle indices and the table 12"),
            "{short}"
        );
    }

    #[test]
    fn an_optional_handle_visits_its_presence_and_a_table_can_remove_it() {
        let signal = Signal::<Force>::new(9);
        for (handle, slots) in [(Some(signal), vec![1, 9]), (None, vec![0])] {
            let mut recorder = SlotRecorder::default();
            handle.clone().visit_handles(&mut recorder);
            assert_eq!(recorder.slots, slots);
        }
        let mut present = Some(signal);
        present.visit_handles(&mut SlotWriter {
            slots: &[1, 4],
            at: 0,
        });
        assert_eq!(present, Some(Signal::new(4)));
        present.visit_handles(&mut SlotWriter { slots: &[0], at: 0 });
        assert_eq!(present, None);
    }

    #[test]
    fn a_structural_flag_visits_as_one_or_zero_and_a_table_sets_it() {
        for (flag, slot) in [(true, 1), (false, 0)] {
            let (mut recorder, mut visited) = (SlotRecorder::default(), flag);
            visited.visit_handles(&mut recorder);
            assert_eq!(recorder.slots, [slot]);
            for (written, expected) in [(1, true), (0, false)] {
                let mut pinned = flag;
                pinned.visit_handles(&mut SlotWriter {
                    slots: &[written],
                    at: 0,
                });
                assert_eq!(pinned, expected);
            }
        }
    }

    /// Pushes a node with the force an input gives.
    #[derive(Debug, Clone)]
    struct Push {
        node: TranslationalNode,
        force: crate::model::Input<Force>,
    }
    impl Part for Push {
        fn role(&self) -> Role {
            Role::Element
        }
        fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
            let force = Force(frame.input(self.force));
            frame.apply_force(self.node, force);
        }
    }

    #[test]
    fn a_node_sums_exactly_the_efforts_applied_even_a_negative_zero() {
        let mut m = ModelBuilder::new();
        let node = m.translational_node("mass");
        m.part("mass", PointMass { node, mass: 2.0 });
        let force = m.input("force");
        m.part("push", Push { node, force });
        let model = m.build().unwrap();
        type List = (Push, PointMass);
        let fixed =
            FixedCompiled::<List, 2, 1>::new(Compiled::new(model.clone()).unwrap()).unwrap();
        for applied in [-0.0, 0.0, 3.0, -5e-324] {
            let (mut declared, mut compiled) = ([f64::NAN; 2], [f64::NAN; 2]);
            model.derivatives(&[0.1, 0.0], &[applied], &mut declared);
            fixed.derivatives(&[0.1, 0.0], &[applied], &mut compiled);
            // One effort: its sum is the effort itself, sign of zero included.
            for derivative in [declared, compiled] {
                assert_eq!(
                    derivative[1].to_bits(),
                    (applied / 2.0).to_bits(),
                    "{applied}"
                );
            }
        }
    }
}
