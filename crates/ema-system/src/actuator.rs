//! The reference EMA as a declaration: one [`DriveChain`](crate::chain::DriveChain) that owns its surface, the
//! aerodynamic load on that surface, and the inputs `position_command`, `command_rate` and
//! `external_force`; [`Actuator`] drives it with a [`Command`].
//!
//! Every name comes from the declaration: states `motor_current`, `motor_angle`,
//! `motor_speed`, `housing_position`, … `surface_velocity`, `speed_integrator`,
//! `current_integrator`, `filtered_force`; signals such as `contact_force`,
//! `transmission_force`, `voltage`, `measured_position`; and the alias `current` for
//! `motor_current` (the name among the linear model's outputs, `linear::OUTPUTS`).

use crate::chain::ChainHandle;
use crate::command::Command;
use crate::design::Design;
use crate::error::EmaError;
use crate::evaluation::{EvaluationPath, Evaluator};
use crate::parameters::EmaParameters;
use crate::switching::ContactFlanks;
use ema_solver::model::{Model, Simplifications};
use ema_solver::system::OdeSystem;

pub use crate::evaluation::{ReferenceParts, inputs};

/// The reference EMA's declaration ([`Design::reference`]): the model and the chain's
/// handles.
pub fn reference_model(parameters: &EmaParameters) -> Result<(Model, ChainHandle), EmaError> {
    let declared = Design::reference(parameters).build(&Default::default())?;
    let chain = declared.first_chain()?.handle;
    Ok((declared.model, chain))
}

/// The reference EMA following a command: `dx/dt = f(x, u(t))` with
/// `u = [x_cmd(t), ẋ_cmd(t), 0]`, and the model's exact Jacobian.
#[derive(Debug, Clone)]
pub struct Actuator {
    parameters: EmaParameters,
    command: Command,
    evaluator: Evaluator,
    flanks: Option<ContactFlanks>,
}

impl Actuator {
    /// Builds the actuator from validated parameters, following `command`.
    pub fn new(parameters: &EmaParameters, command: Command) -> Result<Self, EmaError> {
        let (model, _) = reference_model(parameters)?;
        let flanks = ContactFlanks::of(
            &model,
            "contact_deflection",
            0.5 * parameters.prsm.clearance,
        );
        Ok(Self {
            parameters: *parameters,
            command,
            evaluator: Evaluator::new(model),
            flanks,
        })
    }

    /// The parameters it was built from.
    pub fn parameters(&self) -> &EmaParameters {
        &self.parameters
    }

    /// The command it follows.
    pub fn command(&self) -> &Command {
        &self.command
    }

    /// The declared model.
    pub fn model(&self) -> &Model {
        self.evaluator.model()
    }

    /// The evaluation it takes.
    pub fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// Whether the evaluation goes through [`ReferenceParts`] (statically dispatched, every
    /// handle index a constant).
    pub fn is_compiled(&self) -> bool {
        self.evaluator.path() == EvaluationPath::PinnedReference
    }

    /// The initial state: everything at rest at zero.
    pub fn initial_state(&self) -> Vec<f64> {
        vec![0.0; self.model().state_count()]
    }

    /// The inputs at `time`: the command's value and slope, no extra load.
    #[inline]
    pub fn inputs_at(&self, time: f64) -> [f64; inputs::COUNT] {
        let (position_command, command_rate) = self.command.value_and_rate(time);
        [position_command, command_rate, 0.0]
    }

    /// Evaluates the system at `time`: writes `dx/dt` and every signal (in the order of
    /// [`Model::signal_names`]). Vectors of the wrong length give NaN, not a panic.
    pub fn evaluate(&self, time: f64, state: &[f64], derivative: &mut [f64], signals: &mut [f64]) {
        let inputs = self.inputs_at(time);
        self.evaluator.evaluate(state, &inputs, derivative, signals);
    }

    /// `dx/dt` at `state` with the inputs `inputs` (command, its slope, external force) in
    /// place of the command's: the evaluation [`OdeSystem::rhs`] runs, for a host that sets
    /// the inputs itself (a co-simulation master).
    #[inline]
    pub fn derivatives_with(
        &self,
        state: &[f64],
        inputs: &[f64; inputs::COUNT],
        derivative: &mut [f64],
    ) {
        self.evaluator.derivatives(state, inputs, derivative);
    }

    /// The exact Jacobian at `state` with the inputs `inputs`, written as
    /// [`OdeSystem::jacobian`] writes it.
    pub fn jacobian_with(&self, state: &[f64], inputs: &[f64], out: &mut [f64]) -> bool {
        self.evaluator.state_jacobian_into(state, inputs, out)
    }

    /// Every signal at `time` and `state` (one evaluation).
    pub fn signals(&self, time: f64, state: &[f64]) -> Vec<f64> {
        let mut derivative = vec![0.0; self.model().state_count()];
        let mut signals = vec![0.0; self.model().signal_count()];
        self.evaluate(time, state, &mut derivative, &mut signals);
        signals
    }
}

impl OdeSystem for Actuator {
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
        self.evaluator
            .derivatives(state, &self.inputs_at(time), derivative);
    }

    fn jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        self.evaluator
            .state_jacobian_into(state, &self.inputs_at(time), out)
    }

    fn switching_count(&self) -> usize {
        self.flanks.as_ref().map_or(0, |_| ContactFlanks::COUNT)
    }

    /// The contact's flanks `δ ∓ α`.
    fn switching(&self, _time: f64, state: &[f64], out: &mut [f64]) {
        if let Some(flanks) = &self.flanks {
            flanks.write(state, out);
        }
    }

    /// The Jacobian with the clearance closed: at rest the nut floats inside its clearance
    /// and the contact's spring, which sets the fastest mode once the nut is loaded, is not
    /// seen.
    fn stiffest_jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        let closed = self
            .model()
            .simplified(&Simplifications::only(ema_prsm::CLEARANCE_CLOSED));
        closed.state_count() == self.model().state_count()
            && closed.state_jacobian_into(state, &self.inputs_at(time), out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::PinnedReference;
    use ema_control::{CascadeLoops, PositionSensing};
    use ema_motor::MotorPart;
    use ema_prsm::ScrewDrivePart;
    use ema_solver::model::{Compiled, FixedCompiled};
    use ema_structure::{AerodynamicPart, MassPart, SpringPart};

    fn actuator() -> Actuator {
        Actuator::new(
            &EmaParameters::default(),
            Command::Step {
                time: 0.1,
                amplitude: 1e-3,
            },
        )
        .unwrap()
    }

    #[test]
    fn the_declaration_gives_the_reference_layout() {
        let a = actuator();
        assert_eq!(
            a.model().state_names(),
            [
                "motor_current",
                "motor_angle",
                "motor_speed",
                "housing_position",
                "housing_velocity",
                "nut_position",
                "nut_velocity",
                "rod_position",
                "rod_velocity",
                "surface_position",
                "surface_velocity",
                "speed_integrator",
                "current_integrator",
                "filtered_force",
            ]
        );
        assert_eq!(
            a.model().input_names(),
            ["position_command", "command_rate", "external_force"]
        );
        for name in ["contact_force", "transmission_force", "voltage", "current"] {
            assert!(a.model().quantity(name).is_ok(), "{name}");
        }
        let err = a.model().quantity("rod_positon").unwrap_err().to_string();
        assert!(err.contains("rod_position"), "{err}");
    }

    /// `rhs` (which keeps the signals in a scratch buffer) and `evaluate` write the same
    /// derivatives, to the bit.
    #[test]
    fn rhs_is_evaluate_without_the_signals() {
        let actuator = actuator();
        let n = actuator.dimension();
        let mut state = vec![0.0; n];
        for k in 0..50 {
            for (i, x) in state.iter_mut().enumerate() {
                let phase = (k * n + i) as f64;
                *x = (phase * 0.7).sin() * [30.0, 50.0, 300.0, 1e-4, 1e-2][i % 5];
            }
            let time = 0.004 * k as f64;
            let mut from_rhs = vec![f64::NAN; n];
            let mut from_evaluate = vec![f64::NAN; n];
            let mut signals = vec![0.0; actuator.model().signal_count()];
            actuator.rhs(time, &state, &mut from_rhs);
            actuator.evaluate(time, &state, &mut from_evaluate, &mut signals);
            for (a, b) in from_rhs.iter().zip(&from_evaluate) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
    }

    /// The compiled evaluation is the declared model's, to the bit: derivatives, signals and
    /// the exact Jacobian, at states with the clearance open and closed and the friction
    /// inside and outside its band.
    #[test]
    fn the_compiled_evaluation_is_the_declared_one() {
        let actuator = actuator();
        let (model, _) = reference_model(&EmaParameters::default()).unwrap();
        let pinned = Compiled::<ReferenceParts>::new(model)
            .and_then(FixedCompiled::new)
            .and_then(PinnedReference::new);
        assert!(
            actuator.is_compiled(),
            "the reference model is not `ReferenceParts` with `ReferenceSlots`: {:?}",
            pinned.err().map(|e| e.to_string())
        );
        let model = actuator.model().clone();
        let n = actuator.dimension();
        let mut state = vec![0.0; n];
        for k in 0..50 {
            for (i, x) in state.iter_mut().enumerate() {
                let phase = (k * n + i) as f64;
                *x = (phase * 0.37).sin() * [30.0, 50.0, 0.02, 1e-5, 1e-2][i % 5];
            }
            let time = 0.004 * k as f64;
            let inputs = actuator.inputs_at(time);
            let (mut compiled, mut declared) = (vec![0.0; n], vec![0.0; n]);
            let mut compiled_signals = vec![0.0; model.signal_count()];
            let mut declared_signals = compiled_signals.clone();
            actuator.evaluate(time, &state, &mut compiled, &mut compiled_signals);
            model.evaluate(&state, &inputs, &mut declared, &mut declared_signals);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&compiled), bits(&declared));
            assert_eq!(bits(&compiled_signals), bits(&declared_signals));
            let (mut compiled_jacobian, mut declared_jacobian) =
                (vec![0.0; n * n], vec![0.0; n * n]);
            assert!(actuator.jacobian(time, &state, &mut compiled_jacobian));
            assert!(model.state_jacobian_into(&state, &inputs, &mut declared_jacobian));
            assert_eq!(bits(&compiled_jacobian), bits(&declared_jacobian));
        }
    }

    #[test]
    fn a_list_that_does_not_name_the_parts_is_refused_with_the_part() {
        let (model, _) = reference_model(&EmaParameters::default()).unwrap();
        let error = Compiled::<(MassPart, ReferenceParts)>::new(model.clone()).unwrap_err();
        assert!(
            error.to_string().contains("13 parts and the model has 12"),
            "{error}"
        );
        type Swapped = (
            (
                SpringPart,
                SpringPart,
                ScrewDrivePart,
                SpringPart,
                PositionSensing,
                CascadeLoops,
            ),
            AerodynamicPart,
            (MotorPart, MassPart, MassPart, MassPart, MassPart),
        );
        let error = Compiled::<Swapped>::new(model).unwrap_err();
        let text = error.to_string();
        assert!(
            text.contains("position 1") && text.contains("SpringPart"),
            "{text}"
        );
    }

    /// The text of `src/reference_slots.rs` for `slots`.
    fn slot_table_source(slots: &[u8]) -> String {
        let rows: Vec<String> = slots
            .chunks(16)
            .map(|row| {
                let row: Vec<String> = row.iter().map(u8::to_string).collect();
                format!("        {},\n", row.join(", "))
            })
            .collect();
        format!(
            "//! Generated by `EMA_WRITE_SLOTS=1 cargo test -p ema-system slot_table` from\n\
             //! [`crate::actuator::reference_model`]: the handle indices of\n\
             //! [`crate::actuator::ReferenceParts`] in their visit order. The actuator checks them\n\
             //! against the declaration it builds and evaluates with them only where they agree.\n\
             \n\
             use ema_solver::model::SlotTable;\n\
             \n\
             /// The reference model's handle indices.\n\
             #[derive(Debug, Clone, Copy)]\n\
             pub(crate) struct ReferenceSlots;\n\
             \n\
             impl SlotTable for ReferenceSlots {{\n    \
                 #[rustfmt::skip]\n    \
                 const SLOTS: &'static [u8] = &[\n{}    ];\n\
             }}\n",
            rows.concat()
        )
    }

    /// `src/reference_slots.rs` is the table of the declaration's handle indices; with
    /// `EMA_WRITE_SLOTS=1` this test writes it.
    #[test]
    fn the_slot_table_is_the_declarations() {
        let (model, _) = reference_model(&EmaParameters::default()).unwrap();
        let slots = Compiled::<ReferenceParts>::new(model)
            .unwrap()
            .handle_slots();
        let text = slot_table_source(&slots);
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/reference_slots.rs");
        if std::env::var_os("EMA_WRITE_SLOTS").is_some() {
            std::fs::write(path, &text).unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(path).unwrap(),
            text,
            "the table is stale: EMA_WRITE_SLOTS=1 cargo test -p ema-system slot_table"
        );
    }

    #[test]
    fn short_slices_give_nan_not_a_panic() {
        let actuator = actuator();
        let n = actuator.dimension();
        let mut short = [0.0; 5];
        actuator.rhs(0.2, &vec![0.0; n - 1], &mut short);
        assert!(short.iter().all(|d| d.is_nan()));
        let signals = actuator.signals(0.2, &[0.0; 3]);
        assert!(signals.iter().all(|s| s.is_nan()));
    }

    #[test]
    fn a_bad_parameter_is_named() {
        let mut p = EmaParameters::default();
        p.prsm.lead = -1.0;
        let err = Actuator::new(
            &p,
            Command::Step {
                time: 0.1,
                amplitude: 1e-3,
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("prsm.lead"), "{err}");
    }
}
