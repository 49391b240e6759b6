//! The reference EMA's linear model: linearisation about rest, the structural and closed-loop
//! eigen-analyses with energy participation, frequency responses and the position loop's
//! stability margins.
//!
//! The spec's simplifications (section 5) are options of [`LinearOptions`], all on by default:
//! the clearance closed (the contact as a bilateral spring-damper — the dead zone's one-sided
//! clamp has no derivative at the closed rest point and a central difference there would see
//! half the contact or none), saturations inactive, an ideal gear (η = 1), and the regularised
//! Coulomb, Stribeck and load-dependent friction removed (their slope at zero speed is
//! `(Tc + Ts)/ε` = 8 N·m·s/rad, an artefact of the regularisation, not a physical damping).
//!
//! The model is exact: [`EmaLinearSystem`] implements [`Jacobians`] with the hand-derived
//! partial derivatives of every block, and a test checks them against central differences of
//! the nonlinear right-hand side.

use crate::actuator::{Actuator, ContactModel, Inputs};
use crate::command::Command;
use crate::error::EmaError;
use crate::parameters::EmaParameters;
use crate::state::{STATE_COUNT, STATE_NAMES, StateIndex};
use ema_control::PositionSensor;
use ema_solver::linear::{
    BodePoint, EnergyTerm, Jacobians, LinearizationOptions, ModalAnalysis, StabilityMargins,
    StateSpace, bandwidth_hz, bode, linearize_exact_or_numeric, modal_analysis, stability_margins,
};
use ema_solver::system::InputOutputSystem;
use faer::Mat;

/// Inputs of the closed-loop model.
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
/// Input of the open-loop model (loop broken at the position error).
pub const OPEN_LOOP_INPUT: &str = "position_error";

/// States of the structural analysis: the four masses, motor shaft clamped.
pub const STRUCTURAL_STATES: [StateIndex; 8] = [
    StateIndex::HousingPosition,
    StateIndex::HousingVelocity,
    StateIndex::NutPosition,
    StateIndex::NutVelocity,
    StateIndex::RodPosition,
    StateIndex::RodVelocity,
    StateIndex::SurfacePosition,
    StateIndex::SurfaceVelocity,
];

/// How the nonlinear model is simplified before it is linearised (the spec's section 5).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearOptions {
    /// Contact as a bilateral spring-damper with the clearance closed (default true). When
    /// false, the dead zone is kept: at rest inside the gap the motor is then decoupled from
    /// the nut, which the eigen-analysis will show as a split system.
    pub clearance_closed: bool,
    /// Current and voltage limits removed (default true).
    pub saturations_inactive: bool,
    /// Gear efficiency set to 1 (default true): the four-quadrant blend has no derivative at
    /// zero torque and speed.
    pub ideal_gear: bool,
    /// Coulomb, Stribeck and load-dependent friction removed (default true).
    pub remove_friction: bool,
    /// Drop states that are constant or influence nothing (a speed integrator with
    /// `speed_ki = 0`, the force filter without force feedback), default true: they would show
    /// as poles at 0 and −2πf that belong to no dynamics.
    pub remove_inert_states: bool,
    /// The operating point; `None` = at rest (all states zero).
    pub operating_state: Option<[f64; STATE_COUNT]>,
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

/// Where the position loop is cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopConfiguration {
    /// Closed loop: inputs position command and external force.
    Closed,
    /// Broken at the position error: input `position_error` (m) replaces `x_cmd − xm`; the
    /// output `measured_position` closes it with unity negative feedback.
    OpenAtPositionError,
}

/// The actuator seen as `dx/dt = f(x, u)`, `y = g(x, u)` for linearisation.
#[derive(Debug, Clone)]
pub struct EmaLinearSystem {
    actuator: Actuator,
    configuration: LoopConfiguration,
}

impl EmaLinearSystem {
    /// The simplified actuator of `options` in the given loop configuration.
    pub fn new(
        parameters: &EmaParameters,
        options: &LinearOptions,
        configuration: LoopConfiguration,
    ) -> Result<Self, EmaError> {
        let simplified = simplified_parameters(parameters, options);
        let contact = if options.clearance_closed {
            ContactModel::Bilateral
        } else {
            ContactModel::Clearance
        };
        let actuator = Actuator::new(
            &simplified,
            Command::Step {
                time: 0.0,
                amplitude: 0.0,
            },
        )?
        .with_contact_model(contact);
        Ok(Self {
            actuator,
            configuration,
        })
    }

    /// The parameters after the simplifications.
    pub fn parameters(&self) -> &EmaParameters {
        self.actuator.parameters()
    }

    fn inputs(&self, input: &[f64]) -> Inputs {
        match self.configuration {
            LoopConfiguration::Closed => Inputs {
                position_command: input[0],
                command_rate: 0.0,
                external_force: input[1],
                position_error_override: None,
            },
            LoopConfiguration::OpenAtPositionError => Inputs {
                position_error_override: Some(input[0]),
                ..Inputs::default()
            },
        }
    }
}

/// The parameters with the simplifications of `options` applied.
fn simplified_parameters(parameters: &EmaParameters, options: &LinearOptions) -> EmaParameters {
    let mut p = *parameters;
    if options.clearance_closed {
        p.prsm.clearance = 0.0;
    }
    if options.saturations_inactive {
        // Finite (validation requires it) but out of reach of any linear perturbation.
        p.controller.current_limit = f64::MAX;
        p.controller.voltage_limit = f64::MAX;
    }
    if options.ideal_gear {
        p.gear.efficiency = 1.0;
    }
    if options.remove_friction {
        p.prsm.coulomb_torque = 0.0;
        p.prsm.stribeck_torque = 0.0;
        p.prsm.load_friction_c = 0.0;
        p.prsm.load_friction_d = 0.0;
    }
    p
}

impl InputOutputSystem for EmaLinearSystem {
    fn state_count(&self) -> usize {
        STATE_COUNT
    }

    fn input_count(&self) -> usize {
        match self.configuration {
            LoopConfiguration::Closed => CLOSED_LOOP_INPUTS.len(),
            LoopConfiguration::OpenAtPositionError => 1,
        }
    }

    fn output_count(&self) -> usize {
        OUTPUTS.len()
    }

    fn state_labels(&self) -> Vec<String> {
        STATE_NAMES.iter().map(|s| (*s).to_owned()).collect()
    }

    fn input_labels(&self) -> Vec<String> {
        match self.configuration {
            LoopConfiguration::Closed => {
                CLOSED_LOOP_INPUTS.iter().map(|s| (*s).to_owned()).collect()
            }
            LoopConfiguration::OpenAtPositionError => vec![OPEN_LOOP_INPUT.to_owned()],
        }
    }

    fn output_labels(&self) -> Vec<String> {
        OUTPUTS.iter().map(|s| (*s).to_owned()).collect()
    }

    fn dynamics(&self, state: &[f64], input: &[f64], derivative: &mut [f64]) {
        self.actuator
            .evaluate_with(state, &self.inputs(input), derivative);
    }

    fn outputs(&self, state: &[f64], input: &[f64], output: &mut [f64]) {
        let mut scratch = [0.0; STATE_COUNT];
        let signals = self
            .actuator
            .evaluate_with(state, &self.inputs(input), &mut scratch);
        let r = self.actuator.parameters().travel_per_motor_radian();
        let values = [
            state[StateIndex::RodPosition.index()],
            state[StateIndex::SurfacePosition.index()],
            r * state[StateIndex::MotorAngle.index()],
            state[StateIndex::HousingPosition.index()],
            state[StateIndex::NutPosition.index()],
            signals.measured_position,
            signals.transmission_force,
            signals.contact_force,
            state[StateIndex::Current.index()],
        ];
        output.copy_from_slice(&values);
    }
}

/// A row of partial derivatives over `[x (14), u (n_inputs)]`.
#[derive(Clone, Copy)]
struct Row([f64; STATE_COUNT + 2]);

impl Row {
    const ZERO: Row = Row([0.0; STATE_COUNT + 2]);

    fn of(terms: &[(usize, f64)]) -> Row {
        let mut row = Row::ZERO;
        for &(j, w) in terms {
            row.0[j] += w;
        }
        row
    }

    fn plus(self, other: Row, weight: f64) -> Row {
        let mut row = self;
        for (a, b) in row.0.iter_mut().zip(other.0) {
            *a += weight * b;
        }
        row
    }

    fn scaled(self, weight: f64) -> Row {
        Row::ZERO.plus(self, weight)
    }
}

impl Jacobians for EmaLinearSystem {
    /// The exact partial derivatives of the simplified actuator at rest: every block is linear
    /// there (bilateral contact, η = 1, no friction, no saturation), so these are its
    /// equations' coefficients. Returns `None` (falling back to central differences) when a
    /// simplification is switched off.
    fn jacobians(&self, _state: &[f64], _input: &[f64]) -> Option<StateSpace> {
        let p = self.actuator.parameters();
        let linear = p.gear.efficiency == 1.0
            && p.prsm.coulomb_torque == 0.0
            && p.prsm.stribeck_torque == 0.0
            && p.prsm.load_friction_c == 0.0
            && p.prsm.load_friction_d == 0.0
            && p.prsm.clearance == 0.0
            && p.controller.current_limit == f64::MAX
            && p.controller.voltage_limit == f64::MAX;
        if !linear {
            return None;
        }
        use StateIndex as S;
        let (m, c, s) = (&p.motor, &p.controller, &p.structure);
        let r = p.travel_per_motor_radian();
        let x = |state: S| state.index();
        let u0 = STATE_COUNT; // first input column
        let n_inputs = self.input_count();

        // Algebraic signals as rows over [x, u].
        let contact = Row::of(&[
            (x(S::HousingPosition), p.prsm.contact_stiffness),
            (x(S::MotorAngle), p.prsm.contact_stiffness * r),
            (x(S::NutPosition), -p.prsm.contact_stiffness),
            (x(S::HousingVelocity), p.prsm.contact_damping),
            (x(S::MotorSpeed), p.prsm.contact_damping * r),
            (x(S::NutVelocity), -p.prsm.contact_damping),
        ]);
        let nut_rod = Row::of(&[
            (x(S::NutPosition), s.nut_rod_stiffness),
            (x(S::RodPosition), -s.nut_rod_stiffness),
            (x(S::NutVelocity), s.nut_rod_damping),
            (x(S::RodVelocity), -s.nut_rod_damping),
        ]);
        let transmission = Row::of(&[
            (x(S::RodPosition), s.transmission_stiffness),
            (x(S::SurfacePosition), -s.transmission_stiffness),
            (x(S::RodVelocity), s.transmission_damping),
            (x(S::SurfaceVelocity), -s.transmission_damping),
        ]);
        let anchorage = Row::of(&[
            (x(S::HousingPosition), s.anchorage_stiffness),
            (x(S::HousingVelocity), s.anchorage_damping),
        ]);
        let mut aerodynamic = Row::of(&[(x(S::SurfacePosition), s.aero_stiffness)]);
        let measured = match c.position_sensor {
            PositionSensor::Motor => Row::of(&[(x(S::MotorAngle), r)]),
            PositionSensor::Lvdt => {
                Row::of(&[(x(S::RodPosition), 1.0), (x(S::HousingPosition), -1.0)])
            }
        };
        let speed_demand = match self.configuration {
            LoopConfiguration::Closed => {
                aerodynamic = aerodynamic.plus(Row::of(&[(u0 + 1, 1.0)]), 1.0);
                Row::of(&[(u0, c.position_gain)]).plus(measured, -c.position_gain)
            }
            LoopConfiguration::OpenAtPositionError => Row::of(&[(u0, c.position_gain)]),
        };
        let speed_error = speed_demand.plus(Row::of(&[(x(S::MotorSpeed), 1.0)]), -1.0);
        let force_to_current = r / (p.gear.efficiency * m.torque_constant);
        let mut current_demand = speed_error
            .scaled(c.speed_kp)
            .plus(Row::of(&[(x(S::SpeedIntegrator), 1.0)]), 1.0);
        if c.force_feedback {
            current_demand =
                current_demand.plus(Row::of(&[(x(S::FilteredForce), force_to_current)]), 1.0);
        }
        let current_error = current_demand.plus(Row::of(&[(x(S::Current), 1.0)]), -1.0);
        let voltage = current_error
            .scaled(c.current_kp)
            .plus(Row::of(&[(x(S::CurrentIntegrator), 1.0)]), 1.0);
        // η = 1: the motor sees Tin = TL/N = r·Fc.
        let load_torque = contact.scaled(r);

        let mut rows = [Row::ZERO; STATE_COUNT];
        rows[x(S::Current)] = voltage
            .plus(
                Row::of(&[
                    (x(S::Current), m.resistance),
                    (x(S::MotorSpeed), m.back_emf_constant),
                ]),
                -1.0,
            )
            .scaled(1.0 / m.inductance);
        rows[x(S::MotorAngle)] = Row::of(&[(x(S::MotorSpeed), 1.0)]);
        rows[x(S::MotorSpeed)] = Row::of(&[
            (x(S::Current), m.torque_constant),
            (x(S::MotorSpeed), -m.viscous_friction),
        ])
        .plus(load_torque, -1.0)
        .scaled(1.0 / m.rotor_inertia);
        rows[x(S::HousingPosition)] = Row::of(&[(x(S::HousingVelocity), 1.0)]);
        rows[x(S::HousingVelocity)] = anchorage.plus(contact, 1.0).scaled(-1.0 / s.housing_mass);
        rows[x(S::NutPosition)] = Row::of(&[(x(S::NutVelocity), 1.0)]);
        rows[x(S::NutVelocity)] = contact.plus(nut_rod, -1.0).scaled(1.0 / s.nut_mass);
        rows[x(S::RodPosition)] = Row::of(&[(x(S::RodVelocity), 1.0)]);
        rows[x(S::RodVelocity)] = nut_rod.plus(transmission, -1.0).scaled(1.0 / s.rod_mass);
        rows[x(S::SurfacePosition)] = Row::of(&[(x(S::SurfaceVelocity), 1.0)]);
        rows[x(S::SurfaceVelocity)] = transmission
            .plus(aerodynamic, -1.0)
            .scaled(1.0 / s.surface_mass());
        rows[x(S::SpeedIntegrator)] = speed_error.scaled(c.speed_ki);
        rows[x(S::CurrentIntegrator)] = current_error.scaled(c.current_ki);
        if c.force_feedback {
            rows[x(S::FilteredForce)] = transmission
                .plus(Row::of(&[(x(S::FilteredForce), 1.0)]), -1.0)
                .scaled(c.force_filter_angular_frequency());
        }
        let outputs = [
            Row::of(&[(x(S::RodPosition), 1.0)]),
            Row::of(&[(x(S::SurfacePosition), 1.0)]),
            Row::of(&[(x(S::MotorAngle), r)]),
            Row::of(&[(x(S::HousingPosition), 1.0)]),
            Row::of(&[(x(S::NutPosition), 1.0)]),
            measured,
            transmission,
            contact,
            Row::of(&[(x(S::Current), 1.0)]),
        ];
        let a = Mat::from_fn(STATE_COUNT, STATE_COUNT, |i, j| rows[i].0[j]);
        let b = Mat::from_fn(STATE_COUNT, n_inputs, |i, j| rows[i].0[u0 + j]);
        let c_matrix = Mat::from_fn(OUTPUTS.len(), STATE_COUNT, |i, j| outputs[i].0[j]);
        let d = Mat::from_fn(OUTPUTS.len(), n_inputs, |i, j| outputs[i].0[u0 + j]);
        StateSpace::new(
            a,
            b,
            c_matrix,
            d,
            self.state_labels(),
            self.input_labels(),
            self.output_labels(),
        )
        .ok()
    }
}

/// Per-state scales for central differences (SI): what a "small" change of each state is.
fn state_scales() -> Vec<f64> {
    use StateIndex as S;
    S::ALL
        .iter()
        .map(|s| match s {
            S::Current | S::SpeedIntegrator => 1.0,
            S::MotorAngle | S::MotorSpeed => 1.0,
            S::CurrentIntegrator => 1.0,
            S::FilteredForce => 100.0,
            S::HousingPosition | S::NutPosition | S::RodPosition | S::SurfacePosition => 1e-6,
            S::HousingVelocity | S::NutVelocity | S::RodVelocity | S::SurfaceVelocity => 1e-3,
        })
        .collect()
}

/// Central-difference options suited to the EMA's states.
pub fn finite_difference_options(configuration: LoopConfiguration) -> LinearizationOptions {
    LinearizationOptions {
        state_scales: Some(state_scales()),
        input_scales: Some(match configuration {
            LoopConfiguration::Closed => vec![1e-6, 100.0],
            LoopConfiguration::OpenAtPositionError => vec![1e-6],
        }),
        ..LinearizationOptions::default()
    }
}

/// The linear model in `configuration`, about the operating point of `options`.
pub fn linear_model(
    parameters: &EmaParameters,
    options: &LinearOptions,
    configuration: LoopConfiguration,
) -> Result<StateSpace, EmaError> {
    let system = EmaLinearSystem::new(parameters, options, configuration)?;
    let state = options.operating_state.unwrap_or([0.0; STATE_COUNT]);
    let input: Vec<f64> = match configuration {
        LoopConfiguration::Closed => options.operating_input.to_vec(),
        LoopConfiguration::OpenAtPositionError => vec![0.0],
    };
    let model = linearize_exact_or_numeric(
        &system,
        &state,
        &input,
        &finite_difference_options(configuration),
    )?;
    if options.remove_inert_states {
        Ok(model.remove_inert_states()?.0)
    } else {
        Ok(model)
    }
}

/// The structural model: the four masses with the motor shaft clamped (θm held), the contact
/// closed, the aerodynamic stiffness and all structural damping included.
pub fn structural_model(
    parameters: &EmaParameters,
    options: &LinearOptions,
) -> Result<StateSpace, EmaError> {
    let full = linear_model(
        parameters,
        &LinearOptions {
            remove_inert_states: false,
            ..options.clone()
        },
        LoopConfiguration::Closed,
    )?;
    let keep: Vec<usize> = STRUCTURAL_STATES.iter().map(|s| s.index()).collect();
    Ok(full.restrict_states(&keep)?)
}

/// A named spring: its stiffness and its deflection as a combination of states.
type Spring = (&'static str, f64, Vec<(StateIndex, f64)>);

/// Energy terms naming where a mode lives: kinetic energy of the rotor (`motor`) and of
/// each mass (`housing`, `nut`, `rod`, `surface`); strain energy of each spring
/// (`anchorage`, `contact`, `nut_rod`, `transmission`, `aero`). Terms whose states are not in
/// `model` (e.g. the clamped rotor) are left out; a deflection keeps its remaining states.
pub fn energy_terms(parameters: &EmaParameters, model: &StateSpace) -> Vec<EnergyTerm> {
    use StateIndex as S;
    let s = &parameters.structure;
    let r = parameters.travel_per_motor_radian();
    let index = |state: S| model.state_index(state.name()).ok();
    let mut terms = Vec::new();
    // The rotor's kinetic energy ½ Jm ω², i.e. a mass Jm on the velocity ω.
    for (part, mass, velocity) in [
        ("motor", parameters.motor.rotor_inertia, S::MotorSpeed),
        ("housing", s.housing_mass, S::HousingVelocity),
        ("nut", s.nut_mass, S::NutVelocity),
        ("rod", s.rod_mass, S::RodVelocity),
        ("surface", s.surface_mass(), S::SurfaceVelocity),
    ] {
        if let Some(i) = index(velocity) {
            terms.push(EnergyTerm::kinetic(part, mass, i));
        }
    }
    let springs: [Spring; 5] = [
        (
            "anchorage",
            s.anchorage_stiffness,
            vec![(S::HousingPosition, 1.0)],
        ),
        (
            "contact",
            parameters.prsm.contact_stiffness,
            vec![
                (S::HousingPosition, 1.0),
                (S::MotorAngle, r),
                (S::NutPosition, -1.0),
            ],
        ),
        (
            "nut_rod",
            s.nut_rod_stiffness,
            vec![(S::NutPosition, 1.0), (S::RodPosition, -1.0)],
        ),
        (
            "transmission",
            s.transmission_stiffness,
            vec![(S::RodPosition, 1.0), (S::SurfacePosition, -1.0)],
        ),
        ("aero", s.aero_stiffness, vec![(S::SurfacePosition, 1.0)]),
    ];
    for (part, stiffness, deflection) in springs {
        let combination: Vec<(usize, f64)> = deflection
            .iter()
            .filter_map(|(state, w)| index(*state).map(|i| (i, *w)))
            .collect();
        if !combination.is_empty() && stiffness > 0.0 {
            terms.push(EnergyTerm::strain(part, stiffness, combination));
        }
    }
    terms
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
    let structural_model = structural_model(parameters, options)?;
    let closed_model = linear_model(parameters, options, LoopConfiguration::Closed)?;
    Ok(ModesReport {
        structural: modal_analysis(
            &structural_model,
            &energy_terms(parameters, &structural_model),
        )?,
        closed_loop: modal_analysis(&closed_model, &energy_terms(parameters, &closed_model))?,
        series_formula_hz: series_formula_hz(parameters)?,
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
