//! The reference EMA's linear model: linearisation about rest, the structural and closed-loop
//! eigen-analyses with energy participation, frequency responses and the position loop's
//! stability margins.
//!
//! Everything is derived from the declaration ([`crate::actuator::reference_model`]): the
//! spec's simplifications (section 5) are the parts' own simplified variants, chosen by
//! [`LinearOptions`] (all on by default): the clearance closed (the contact as a bilateral
//! spring-damper), saturations inactive, the gear ideal (η = 1 in the gear alone: the
//! controller keeps the force-feedback gain r/(η·Kt) it was designed with), and the regularised
//! Coulomb, Stribeck and load-dependent friction removed (their slope at zero speed is
//! `(Tc + Ts)/ε` = 8 N·m·s/rad, an artefact of the regularisation). The Jacobians are exact
//! (dual numbers through the blocks' own equations); the energy terms come from the parts'
//! energy stores; the structural states are the translational nodes'; the open loop is the
//! model cut at its `position_error` signal. An operating point on a kink (the edge of the
//! clearance, a limit) is refused with the reason; one that is differentiable but misleading
//! (the contact open inside the clearance, a saturated loop) is reported in
//! [`ModesReport::cautions`].

use crate::actuator::reference_model;
use crate::analysis::{self, LoopPoint};
use crate::error::EmaError;
use crate::parameters::EmaParameters;
use ema_solver::linear::{EnergyTerm, ModalAnalysis, StabilityMargins, StateSpace};
use ema_solver::model::{Linearisation, Model};

pub use crate::analysis::{BodeReport, LinearOptions};
pub use crate::series_formula::series_formula_hz;

/// Inputs of the closed-loop model that the analyses drive.
pub const CLOSED_LOOP_INPUTS: [&str; 2] = ["position_command", "external_force"];
/// Outputs of every model, in this order.
pub const OUTPUTS: [&str; 9] = [
    "rod_position",
    "surface_position",
    "motor_position",
    "housing_position",
    "nut_position",
    "measured_position",
    "transmission_force",
    "contact_force",
    "current",
];
/// Input of the open-loop model (loop broken at the position error): the signal it replaces.
pub const OPEN_LOOP_INPUT: &str = "position_error";

/// Where the position loop is cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopConfiguration {
    /// Closed loop: inputs position command and external force.
    Closed,
    /// Broken at the position error: input `position_error` (m) replaces `x_cmd − xm`; the
    /// output `measured_position` closes it with unity negative feedback.
    OpenAtPositionError,
}

impl LoopConfiguration {
    fn cut(self) -> Option<LoopPoint> {
        match self {
            Self::Closed => None,
            Self::OpenAtPositionError => Some(LoopPoint::position_loop("")),
        }
    }
}

/// The simplified reference model in `configuration`.
pub fn simplified_model(
    parameters: &EmaParameters,
    options: &LinearOptions,
    configuration: LoopConfiguration,
) -> Result<Model, EmaError> {
    let (model, _) = reference_model(parameters)?;
    analysis::simplified(&model, options, configuration.cut().as_ref())
}

/// The linearisation in `configuration` about the operating point of `options`, with the
/// cautions the parts raised; inert states kept.
pub fn linearisation(
    parameters: &EmaParameters,
    options: &LinearOptions,
    configuration: LoopConfiguration,
) -> Result<(Linearisation, Model), EmaError> {
    let (model, _) = reference_model(parameters)?;
    analysis::linearise(&model, options, configuration.cut().as_ref(), &OUTPUTS)
}

/// The linear model in `configuration`, about the operating point of `options`.
pub fn linear_model(
    parameters: &EmaParameters,
    options: &LinearOptions,
    configuration: LoopConfiguration,
) -> Result<StateSpace, EmaError> {
    let (model, _) = reference_model(parameters)?;
    analysis::state_space(&model, options, configuration.cut().as_ref(), &OUTPUTS)
}

/// The structural model: the translational nodes' states (the four masses) with every rotor
/// clamped, the contact closed, the aerodynamic stiffness and all structural damping included.
pub fn structural_model(
    parameters: &EmaParameters,
    options: &LinearOptions,
) -> Result<StateSpace, EmaError> {
    let (linear, model) = linearisation(parameters, options, LoopConfiguration::Closed)?;
    Ok(linear.model.restrict_states(&model.structural_states())?)
}

/// Energy terms naming where a mode lives, from the reference model's energy stores: kinetic
/// energy of the rotor (`motor`) and of each mass (`housing`, `nut`, `rod`, `surface`); strain
/// energy of each spring (`anchorage`, `contact`, `nut_rod`, `transmission`, `aero`). Terms
/// whose states are not in `linear` (the clamped rotor) are left out; a deflection keeps its
/// remaining states.
pub fn energy_terms(
    parameters: &EmaParameters,
    linear: &StateSpace,
) -> Result<Vec<EnergyTerm>, EmaError> {
    let (model, _) = reference_model(parameters)?;
    Ok(model.energy_terms(linear))
}

/// Both eigen-analyses and the article's series-formula estimate.
#[derive(Debug, Clone)]
pub struct ModesReport {
    /// The four masses with the motor shaft clamped.
    pub structural: ModalAnalysis,
    /// The whole linearised actuator with its controller.
    pub closed_loop: ModalAnalysis,
    /// `√(Keq/ms)/2π` with `1/Keq = 1/K_Z1 + 1/K_Z2 + 1/K_Z3` (anchorage, transmission,
    /// nut–rod) and `ms` the surface mass, Hz.
    pub series_formula_hz: f64,
    /// What the parts noted about the operating point (differentiable, but worth knowing):
    /// `(part, reason)`.
    pub cautions: Vec<(String, String)>,
}

/// Structural and closed-loop modes with participation, and the series formula.
pub fn modes(parameters: &EmaParameters, options: &LinearOptions) -> Result<ModesReport, EmaError> {
    let (model, _) = reference_model(parameters)?;
    let modes = analysis::modes(&model, options)?;
    Ok(ModesReport {
        structural: modes.structural,
        closed_loop: modes.closed_loop,
        series_formula_hz: series_formula_hz(parameters)?,
        cautions: modes.cautions,
    })
}

/// The closed-loop frequency response from `input` to `output` at `frequencies_hz`; the
/// bandwidth is searched over [`f_min`, `f_max`].
pub fn frequency_response(
    parameters: &EmaParameters,
    options: &LinearOptions,
    input: &str,
    output: &str,
    frequencies_hz: &[f64],
    bandwidth_range: (f64, f64),
) -> Result<BodeReport, EmaError> {
    let (model, _) = reference_model(parameters)?;
    analysis::frequency_response(
        &model,
        options,
        input,
        output,
        frequencies_hz,
        bandwidth_range,
    )
}

/// Gain and phase margins of the position loop, broken at the position error, searched over
/// [1e-3 Hz, 1e3 Hz]; an unstable closed loop is refused.
pub fn position_loop_margins(
    parameters: &EmaParameters,
    options: &LinearOptions,
) -> Result<StabilityMargins, EmaError> {
    let (model, _) = reference_model(parameters)?;
    analysis::loop_margins(&model, options, &LoopPoint::position_loop(""))
}
