//! The FMU's variables, named and numbered from the model and its parameter sets, and the
//! `modelDescription.xml` that lists them.
//!
//! Value references ([`Layout`]): 0 is `time`; 1.. the model's inputs; 100.. the states;
//! 200.. their derivatives; 300.. the signals; 1000.. every key of the parameter sets
//! ([`ParameterSets::keys`]: the reference's unscoped keys in file order, a model's set by
//! set, `left.prsm.clearance`); 2000.. the Co-Simulation integrator's settings. A model too
//! large for those blocks takes blocks ten times as large.

use crate::error::FmuError;
use crate::model::{FmuModel, InputKind};
use ema_solver::model::{StateInfo, StateKind};
use ema_solver::params::{Declaration, Unit};
use ema_system::design::{ChainKind, ParameterSets};
use ema_system::{DriveChain, EmaParameters, SimulationOptions};

/// The model identifier: the shared library is `binaries/x86_64-linux/ema.so`.
pub const MODEL_IDENTIFIER: &str = "ema";

/// The instantiation token of the reference's FMU (a model's is made from its model file,
/// [`FmuModel::instantiation_token`]).
pub const INSTANTIATION_TOKEN: &str = crate::model::REFERENCE_TOKEN;

/// First value reference of each group, as the reference's FMU numbers them.
pub mod reference {
    /// `time`.
    pub const TIME: u32 = 0;
    /// The model's inputs.
    pub const INPUTS: u32 = 1;
    /// The states.
    pub const STATES: u32 = 100;
    /// The state derivatives.
    pub const DERIVATIVES: u32 = 200;
    /// The signals.
    pub const SIGNALS: u32 = 300;
    /// The parameters of `ema params`.
    pub const PARAMETERS: u32 = 1000;
    /// The Co-Simulation integrator's settings.
    pub const SOLVER: u32 = 2000;
}

/// First value reference of each group of a model's variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// The model's inputs (`time` is 0).
    pub inputs: u32,
    /// The states.
    pub states: u32,
    /// The state derivatives.
    pub derivatives: u32,
    /// The signals.
    pub signals: u32,
    /// The parameters.
    pub parameters: u32,
    /// The Co-Simulation integrator's settings.
    pub solver: u32,
}

impl Layout {
    /// The reference's numbering ([`mod@reference`]).
    pub const REFERENCE: Layout = Layout {
        inputs: reference::INPUTS,
        states: reference::STATES,
        derivatives: reference::DERIVATIVES,
        signals: reference::SIGNALS,
        parameters: reference::PARAMETERS,
        solver: reference::SOLVER,
    };

    /// The blocks for a model of these counts: the reference's (blocks of 100, parameters
    /// from 1000) where the counts fit, else blocks of 1000 and parameters from 10 000 (the
    /// model's workspace holds at most 256 of each); the solver's settings at the next
    /// thousand after the parameters.
    pub fn for_counts(inputs: usize, states: usize, signals: usize, parameters: usize) -> Self {
        let fits = inputs < 100 && states <= 100 && signals <= 700;
        let block: u32 = if fits { 100 } else { 1000 };
        let parameters_at = 10 * block;
        let thousands = u32::try_from(parameters / 1000 + 1).unwrap_or(u32::MAX);
        Layout {
            inputs: 1,
            states: block,
            derivatives: 2 * block,
            signals: 3 * block,
            parameters: parameters_at,
            solver: parameters_at.saturating_add(thousands.saturating_mul(1000)),
        }
    }
}

/// The FMI type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueType {
    /// `Float64`.
    Float64,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
}

impl ValueType {
    /// The element name in the model description.
    pub fn name(self) -> &'static str {
        match self {
            ValueType::Float64 => "Float64",
            ValueType::Boolean => "Boolean",
            ValueType::String => "String",
        }
    }
}

/// The settings of the Co-Simulation integrator, exposed as fixed parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverSetting {
    /// Relative tolerance of TR-BDF2 inside `fmi3DoStep` and `fmi2DoStep`.
    RelativeTolerance,
    /// Absolute tolerance of TR-BDF2 inside `fmi3DoStep` and `fmi2DoStep` (states are SI).
    AbsoluteTolerance,
}

/// What a variable stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The independent variable.
    Time,
    /// Model input `i`.
    Input(usize),
    /// State `i`.
    State(usize),
    /// Derivative of state `i`.
    Derivative(usize),
    /// Signal `i`.
    Signal(usize),
    /// Parameter `i` of [`ParameterSets::keys`].
    Parameter(usize),
    /// An integrator setting.
    Solver(SolverSetting),
}

/// FMI variability of a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Set before initialisation only.
    Fixed,
    /// May also change in Event Mode (ME) or Step Mode (CS).
    Tunable,
    /// Changes continuously in time.
    Continuous,
}

impl Variability {
    /// The attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Continuous => "continuous",
        }
    }
}

/// One variable of the model description.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name (`rod_position`, `prsm.clearance`).
    pub name: String,
    /// Its value reference.
    pub value_reference: u32,
    /// What it stands for.
    pub role: Role,
    /// Its FMI type.
    pub value_type: ValueType,
    /// `independent`, `input`, `output`, `local` or `parameter`.
    pub causality: &'static str,
    /// Its variability.
    pub variability: Variability,
    /// Its unit (`m`, `N/m`), if it has one: one of [`crate::units::UNITS`].
    pub unit: Option<String>,
    /// What it is.
    pub description: String,
    /// The start value as written in the model description.
    pub start: Option<String>,
    /// Smallest allowed value (inclusive), where the parameter's declared range has one.
    pub min: Option<f64>,
    /// Largest allowed value (inclusive), where the parameter's declared range has one.
    pub max: Option<f64>,
    /// A typical magnitude (states: the solver's scale).
    pub nominal: Option<f64>,
}

/// A parameter's key: scoped (`left.prsm.clearance`), and as its set knows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParameterKey {
    /// The key (`left.prsm.clearance`; the reference's and a shared set's unscoped).
    pub key: String,
    /// The scope of its set (`left`; empty for the shared set).
    pub scope: String,
    /// The key within the set (`prsm.clearance`).
    pub local: String,
}

/// Every variable, in value-reference order within each group.
#[derive(Debug, Clone)]
pub struct Catalogue {
    variables: Vec<Variable>,
    keys: Vec<String>,
    parameter_keys: Vec<ParameterKey>,
    inputs: Vec<InputKind>,
    state_count: usize,
    nominals: Vec<f64>,
    layout: Layout,
    model_name: String,
    description: String,
    token: String,
}

/// The controller's gains and switches and the external force may change during a run; the
/// hardware (motor, gear, screw, structure) and the sensor choice are fixed.
fn is_tunable(key: &str) -> bool {
    (key.starts_with("controller.") && key != "controller.position_sensor")
        || key == "load.external_force"
}

/// A state's typical magnitude for the 1 mm class of motion the actuator makes: the host's
/// solver scales its absolute tolerance by it (FMPy: `atol = rtol · nominal`). A rotor's
/// angle and speed are the same 1 mm through their chain's travel per motor radian
/// `travel_per_radian` (none: a rotor of no chain, FMI's default 1); other states by their
/// unit: a current of 10 A, a force of 1 kN (the scale of this actuator's loads).
fn state_nominal(state: &StateInfo, travel_per_radian: Option<f64>) -> f64 {
    let travel = 1e-3;
    match (state.kind, travel_per_radian) {
        (StateKind::Position, _) => travel,
        (StateKind::Velocity, _) => travel * 10.0,
        (StateKind::Angle, Some(r)) => travel / r,
        (StateKind::AngularSpeed, Some(r)) => 10.0 * travel / r,
        (StateKind::Angle | StateKind::AngularSpeed, None) => 1.0,
        _ => match state.unit.name {
            "A" => 10.0,
            "N" => 1e3,
            _ => 1.0,
        },
    }
}

/// A variable's unit in the model description: the model's SI unit, none for a pure number
/// (FMI's default, dimensionless).
fn described_unit(unit: Unit) -> Option<String> {
    (!unit.is_dimensionless()).then(|| unit.name.to_owned())
}

/// The unit of the time derivative of a quantity of unit `unit`: the table's unit of its
/// dimensions less one in seconds (`m/s` of `m`, `W` of `J`), else `unit/s`, which the
/// catalogue then refuses as a unit the FMU does not define.
fn rate_unit(unit: Unit) -> String {
    let mut rate = unit.dimension;
    rate.s -= 1;
    ema_solver::params::unit::UNITS
        .iter()
        .find(|candidate| candidate.dimension == rate)
        .map_or_else(|| format!("{}/s", unit.name), |found| found.name.to_owned())
}

/// Formats an `f64` so that it reads back to the same bits (XML `xs:double`).
pub fn format_f64(value: f64) -> String {
    if value.is_nan() {
        "NaN".into()
    } else if value.is_infinite() {
        if value > 0.0 {
            "INF".into()
        } else {
            "-INF".into()
        }
    } else {
        format!("{value:?}")
    }
}

/// The value of every parameter key, typed as the parameter file types it, with its
/// declaration (unit, range and meaning).
pub(crate) fn parameter_values(
    parameters: &EmaParameters,
) -> Result<Vec<(String, toml::Value, &'static Declaration)>, FmuError> {
    let table = toml::Table::try_from(parameters).map_err(|e| {
        FmuError::Model(ema_system::EmaError::Toml {
            message: e.to_string(),
        })
    })?;
    EmaParameters::keys()
        .into_iter()
        .map(|key| {
            let missing = |what: &str| {
                FmuError::Model(ema_system::EmaError::Toml {
                    message: format!("parameter `{key}` has no {what}"),
                })
            };
            let value = key
                .split_once('.')
                .and_then(|(s, f)| table.get(s)?.get(f))
                .cloned()
                .ok_or_else(|| missing("value in the parameter file"))?;
            let declaration =
                EmaParameters::declaration(&key).ok_or_else(|| missing("declaration"))?;
            Ok((key, value, declaration))
        })
        .collect()
}

/// The value of every key of every set, scoped as [`ParameterSets::keys`] scopes it and in
/// its order, typed as the parameter file types it, with its declaration.
fn set_values(
    sets: &ParameterSets,
) -> Result<Vec<(ParameterKey, toml::Value, &'static Declaration)>, FmuError> {
    let mut values = Vec::new();
    for scope in sets.scopes() {
        for (local, value, declaration) in parameter_values(sets.get(scope)?)? {
            let key = if scope.is_empty() {
                local.clone()
            } else {
                format!("{scope}.{local}")
            };
            let key = ParameterKey {
                key,
                scope: scope.to_owned(),
                local,
            };
            values.push((key, value, declaration));
        }
    }
    Ok(values)
}

impl Catalogue {
    /// The variables of the reference EMA with `parameters` as the start values.
    ///
    /// # Errors
    /// [`FmuError::Model`] if the parameters are refused.
    pub fn new(parameters: &EmaParameters) -> Result<Self, FmuError> {
        Self::of(&FmuModel::reference(parameters))
    }

    /// The variables of `source`'s model with its parameter sets as the start values.
    ///
    /// # Errors
    /// [`FmuError::Model`] if the parameters are refused or the design does not build;
    /// [`FmuError::OutOfRange`] for an input the FMU cannot give a unit and a range.
    pub fn of(source: &FmuModel) -> Result<Self, FmuError> {
        let declared = source.design().build(&Default::default())?;
        let model = &declared.model;
        let sets = source.parameters();
        let values = set_values(sets)?;
        let layout = Layout::for_counts(
            model.input_count(),
            model.state_count(),
            model.signal_count(),
            values.len(),
        );
        let mut variables = vec![Variable {
            name: "time".into(),
            value_reference: reference::TIME,
            role: Role::Time,
            value_type: ValueType::Float64,
            causality: "independent",
            variability: Variability::Continuous,
            unit: Some("s".into()),
            description: "Simulation time".into(),
            start: None,
            min: None,
            max: None,
            nominal: None,
        }];
        let inputs = source.inputs(model)?;
        for (i, (name, input)) in model.input_names().iter().zip(&inputs).enumerate() {
            variables.push(Variable {
                name: name.clone(),
                value_reference: layout.inputs + i as u32,
                role: Role::Input(i),
                value_type: ValueType::Float64,
                causality: "input",
                variability: Variability::Continuous,
                unit: Some(input.kind.unit().to_owned()),
                description: input.description.clone(),
                start: Some("0.0".into()),
                min: None,
                max: None,
                nominal: None,
            });
        }
        // Each rotor's travel per radian, from its chain's set and kind.
        let mut travel_per_radian = vec![None; model.state_count()];
        for chain in &declared.chains {
            let mut drive = DriveChain::new(&chain.parameters);
            if chain.kind == ChainKind::DirectDrive {
                drive = drive.direct_drive();
            }
            let rotor = chain.handle.motor.rotor;
            for state in [rotor.angle_state(), rotor.speed_state()] {
                if let Some(slot) = travel_per_radian.get_mut(state.index()) {
                    *slot = Some(drive.travel_per_motor_radian());
                }
            }
        }
        let mut nominals = Vec::new();
        for (i, state) in model.states().iter().enumerate() {
            let r = travel_per_radian.get(i).copied().flatten();
            let nominal = state_nominal(state, r);
            nominals.push(nominal);
            let unit = described_unit(state.unit);
            variables.push(Variable {
                name: state.name.clone(),
                value_reference: layout.states + i as u32,
                role: Role::State(i),
                value_type: ValueType::Float64,
                causality: "output",
                variability: Variability::Continuous,
                unit: unit.clone(),
                description: format!("State {}: {} (at rest at 0)", i + 1, state.name),
                start: Some("0.0".into()),
                min: None,
                max: None,
                nominal: Some(nominal),
            });
        }
        for (i, state) in model.states().iter().enumerate() {
            let unit = Some(rate_unit(state.unit));
            variables.push(Variable {
                name: format!("der({})", state.name),
                value_reference: layout.derivatives + i as u32,
                role: Role::Derivative(i),
                value_type: ValueType::Float64,
                causality: "local",
                variability: Variability::Continuous,
                unit,
                description: format!("Time derivative of {}", state.name),
                start: None,
                min: None,
                max: None,
                nominal: None,
            });
        }
        for (i, (name, unit)) in model
            .signal_names()
            .iter()
            .zip(model.signal_units())
            .enumerate()
        {
            variables.push(Variable {
                name: name.clone(),
                value_reference: layout.signals + i as u32,
                role: Role::Signal(i),
                value_type: ValueType::Float64,
                causality: "output",
                variability: Variability::Continuous,
                unit: described_unit(*unit),
                description: format!("Model signal {name}"),
                start: None,
                min: None,
                max: None,
                nominal: None,
            });
        }
        let mut keys = Vec::with_capacity(values.len());
        let mut parameter_keys = Vec::with_capacity(values.len());
        for (i, (key, value, declaration)) in values.into_iter().enumerate() {
            let (value_type, start) = match &value {
                toml::Value::Boolean(b) => (ValueType::Boolean, b.to_string()),
                toml::Value::String(s) => (ValueType::String, s.clone()),
                toml::Value::Integer(n) => (ValueType::Float64, format_f64(*n as f64)),
                toml::Value::Float(x) => (ValueType::Float64, format_f64(*x)),
                other => (ValueType::String, other.to_string()),
            };
            let variability = if is_tunable(&key.local) {
                Variability::Tunable
            } else {
                Variability::Fixed
            };
            let range = declaration.range();
            variables.push(Variable {
                unit: declaration
                    .unit()
                    .filter(|unit| !unit.is_dimensionless())
                    .map(|unit| unit.name.to_owned()),
                name: key.key.clone(),
                value_reference: layout.parameters + i as u32,
                role: Role::Parameter(i),
                value_type,
                causality: "parameter",
                variability,
                description: declaration.description(),
                start: Some(start),
                min: range.and_then(|range| range.min()),
                max: range.and_then(|range| range.max()),
                nominal: None,
            });
            keys.push(key.key.clone());
            parameter_keys.push(key);
        }
        let defaults = SimulationOptions::default();
        for (offset, (name, setting, value, description)) in [
            (
                "solver.relative_tolerance",
                SolverSetting::RelativeTolerance,
                defaults.relative_tolerance,
                "Relative tolerance of ema's TR-BDF2 inside the FMU's DoStep \
                 (Co-Simulation); a tolerance the host gives (fmi3EnterInitializationMode, \
                 fmi2SetupExperiment) replaces it",
            ),
            (
                "solver.absolute_tolerance",
                SolverSetting::AbsoluteTolerance,
                defaults.absolute_tolerance,
                "Absolute tolerance of ema's TR-BDF2 inside the FMU's DoStep \
                 (Co-Simulation; states are SI); a tolerance the host gives \
                 (fmi3EnterInitializationMode, fmi2SetupExperiment) sets it \
                 to that tolerance times solver.absolute_tolerance / solver.relative_tolerance",
            ),
        ]
        .into_iter()
        .enumerate()
        {
            variables.push(Variable {
                name: name.into(),
                value_reference: layout.solver + offset as u32,
                role: Role::Solver(setting),
                value_type: ValueType::Float64,
                causality: "parameter",
                variability: Variability::Fixed,
                unit: None,
                description: description.into(),
                start: Some(format_f64(value)),
                min: None,
                max: None,
                nominal: None,
            });
        }
        for variable in &variables {
            if let Some(unit) = &variable.unit
                && crate::units::find(unit).is_none()
            {
                return Err(FmuError::UndefinedUnit {
                    variable: variable.name.clone(),
                    unit: unit.clone(),
                });
            }
        }
        Ok(Self {
            variables,
            keys,
            parameter_keys,
            inputs: inputs.iter().map(|i| i.kind).collect(),
            state_count: model.state_count(),
            nominals,
            layout,
            model_name: source.model_name().to_owned(),
            description: source.description(model),
            token: source.instantiation_token(),
        })
    }

    /// Every variable.
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// The variable with this value reference.
    pub fn find(&self, value_reference: u32) -> Result<&Variable, FmuError> {
        self.variables
            .iter()
            .find(|v| v.value_reference == value_reference)
            .ok_or(FmuError::UnknownReference { value_reference })
    }

    /// The variable called `name`.
    pub fn by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The parameter keys, in value-reference order.
    pub fn keys(&self) -> &[String] {
        &self.keys
    }

    /// The parameter keys with their sets, in value-reference order.
    pub fn parameter_keys(&self) -> &[ParameterKey] {
        &self.parameter_keys
    }

    /// The quantity of input `index`.
    pub fn input_kind(&self, index: usize) -> Option<InputKind> {
        self.inputs.get(index).copied()
    }

    /// The value references' blocks.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The instantiation token of the model description.
    pub fn instantiation_token(&self) -> &str {
        &self.token
    }

    /// How many continuous states.
    pub fn state_count(&self) -> usize {
        self.state_count
    }

    /// The states' nominal values.
    pub fn nominals(&self) -> &[f64] {
        &self.nominals
    }

    /// The model description's `modelName`.
    pub fn model_name(&self) -> &str {
        &self.model_name
    }

    /// The model description's `description`.
    pub fn description(&self) -> &str {
        &self.description
    }
}
