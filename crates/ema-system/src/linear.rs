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

use crate::actuator::{inputs, reference_model};
use crate::error::EmaError;
use crate::parameters::EmaParameters;
use ema_solver::linear::{
    BodePoint, EnergyTerm, ModalAnalysis, StabilityMargins, StateSpace, bandwidth_hz, bode,
    modal_analysis, stability_margins,
};
use ema_solver::model::{Linearisation, Model, Simplifications};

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

/// How the nonlinear model is simplified before it is linearised (the spec's section 5).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearOptions {
    /// Contact as a bilateral spring-damper with the clearance closed (default true). When
    /// false, the dead zone is kept: at rest inside the gap the motor is then decoupled from
    /// the nut (reported as a caution), and at rest with no gap the contact sits on its kink
    /// (refused).
    pub clearance_closed: bool,
    /// Current and voltage limits removed (default true).
    pub saturations_inactive: bool,
    /// Gear efficiency set to 1 in the gear (default true): the four-quadrant blend has no
    /// derivative at zero torque and speed.
    pub ideal_gear: bool,
    /// Coulomb, Stribeck and load-dependent friction removed (default true).
    pub remove_friction: bool,
    /// Drop states that are constant or influence nothing (a speed integrator with
    /// `speed_ki = 0`, the force filter without force feedback), default true: they would show
    /// as poles at 0 and −2πf that belong to no dynamics.
    pub remove_inert_states: bool,
    /// The operating point (one value per state of the model); `None` = at rest.
    pub operating_state: Option<Vec<f64>>,
    /// Inputs at the operating point `[position_command m, external_force N]`.
    pub operating_input: [f64; 2],
}

impl Default for LinearOptions {
    fn default() -> Self {
        Self {
            clearance_closed: true,
            saturations_inactive: true,
            ideal_gear: true,
            remove_friction: true,
            remove_inert_states: true,
            operating_state: None,
            operating_input: [0.0, 0.0],
        }
    }
}

impl LinearOptions {
    /// The parts' simplifications these options ask for.
    pub fn simplifications(&self) -> Simplifications {
        Simplifications {
            clearance_closed: self.clearance_closed,
            ideal_gear: self.ideal_gear,
            remove_friction: self.remove_friction,
            saturations_inactive: self.saturations_inactive,
        }
    }
}

/// Where the position loop is cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopConfiguration {
    /// Closed loop: inputs position command and external force.
    Closed,
    /// Broken at the position error: input `position_error` (m) replaces `x_cmd − xm`; the
    /// output `measured_position` closes it with unity negative feedback.
    OpenAtPositionError,
}

/// The simplified reference model in `configuration`.
pub fn simplified_model(
    parameters: &EmaParameters,
    options: &LinearOptions,
    configuration: LoopConfiguration,
) -> Result<Model, EmaError> {
    let (model, _) = reference_model(parameters)?;
    let model = model.simplified(&options.simplifications());
    Ok(match configuration {
        LoopConfiguration::Closed => model,
        LoopConfiguration::OpenAtPositionError => {
            model.with_cut("position_error", OPEN_LOOP_INPUT)?
        }
    })
}

/// The linearisation in `configuration` about the operating point of `options`, with the
/// cautions the parts raised; inert states kept.
pub fn linearisation(
    parameters: &EmaParameters,
    options: &LinearOptions,
    configuration: LoopConfiguration,
) -> Result<(Linearisation, Model), EmaError> {
    let model = simplified_model(parameters, options, configuration)?;
    let state = match &options.operating_state {
        Some(state) => state.clone(),
        None => vec![0.0; model.state_count()],
    };
    let mut input = vec![0.0; model.input_count()];
    input[inputs::POSITION_COMMAND] = options.operating_input[0];
    input[inputs::EXTERNAL_FORCE] = options.operating_input[1];
    let linear = model.linearise(&state, &input, &OUTPUTS)?;
    Ok((linear, model))
}

/// The linear model in `configuration`, about the operating point of `options`.
pub fn linear_model(
    parameters: &EmaParameters,
    options: &LinearOptions,
    configuration: LoopConfiguration,
) -> Result<StateSpace, EmaError> {
    let (linear, _) = linearisation(parameters, options, configuration)?;
    if options.remove_inert_states {
        Ok(linear.model.remove_inert_states()?.0)
    } else {
        Ok(linear.model)
    }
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

/// The article's resonance estimate `√(Keq/ms)/2π`, Hz.
pub fn series_formula_hz(parameters: &EmaParameters) -> Result<f64, EmaError> {
    let s = &parameters.structure;
    let keq = ema_structure::series_stiffness(&[
        s.anchorage_stiffness,
        s.transmission_stiffness,
        s.nut_rod_stiffness,
    ])
    .map_err(|e| EmaError::InvalidOption {
        name: "series stiffness".into(),
        value: e.to_string(),
        allowed: "positive stiffnesses".into(),
    })?;
    Ok(ema_structure::resonance_estimate_hz(keq, s.surface_mass()))
}

/// Structural and closed-loop modes with participation, and the series formula.
pub fn modes(parameters: &EmaParameters, options: &LinearOptions) -> Result<ModesReport, EmaError> {
    let (linear, model) = linearisation(parameters, options, LoopConfiguration::Closed)?;
    let structural_model = linear.model.restrict_states(&model.structural_states())?;
    let closed_model = if options.remove_inert_states {
        linear.model.remove_inert_states()?.0
    } else {
        linear.model
    };
    Ok(ModesReport {
        structural: modal_analysis(&structural_model, &model.energy_terms(&structural_model))?,
        closed_loop: modal_analysis(&closed_model, &model.energy_terms(&closed_model))?,
        series_formula_hz: series_formula_hz(parameters)?,
        cautions: linear.cautions,
    })
}

/// A frequency response of the closed-loop model.
#[derive(Debug, Clone)]
pub struct BodeReport {
    /// Input name.
    pub input: String,
    /// Output name.
    pub output: String,
    /// The response at each frequency.
    pub points: Vec<BodePoint>,
    /// −3 dB bandwidth relative to the DC gain, Hz (None when not reached in range).
    pub bandwidth_hz: Option<f64>,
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
    let model = linear_model(parameters, options, LoopConfiguration::Closed)?;
    let i = model.input_index(input)?;
    let o = model.output_index(output)?;
    Ok(BodeReport {
        input: input.to_owned(),
        output: output.to_owned(),
        points: bode(&model, i, o, frequencies_hz)?,
        bandwidth_hz: bandwidth_hz(&model, i, o, bandwidth_range.0, bandwidth_range.1)?,
    })
}

/// Gain and phase margins of the position loop, broken at the position error, searched over
/// [1e-3 Hz, 1e3 Hz].
pub fn position_loop_margins(
    parameters: &EmaParameters,
    options: &LinearOptions,
) -> Result<StabilityMargins, EmaError> {
    let model = linear_model(parameters, options, LoopConfiguration::OpenAtPositionError)?;
    let i = model.input_index(OPEN_LOOP_INPUT)?;
    let o = model.output_index("measured_position")?;
    Ok(stability_margins(&model, i, o, 1e-3, 1e3)?)
}
