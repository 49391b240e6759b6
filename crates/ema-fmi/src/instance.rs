//! One FMU instance in safe Rust: its mode, parameters, state and inputs, Model Exchange's
//! state and derivative access, and Co-Simulation's step through ema's own TR-BDF2, resumed
//! from one communication point to the next over the model's compiled evaluation. The C
//! boundary (`ffi`) only converts pointers and statuses and calls these methods.
//!
//! An instance is of an [`FmuModel`]: the reference or any model file, through the same code.
//! It builds the design on the parameter values in force, evaluates the declared model for
//! Model Exchange and the outputs, and integrates the design's [`DrivenModel`] (the path
//! `ema simulate` takes) in `fmi3DoStep`.

use crate::error::FmuError;
use crate::model::FmuModel;
use crate::variables::{Catalogue, Role, SolverSetting, ValueType, Variability, format_f64};
use ema_solver::integrate::{
    AdaptiveOptions, Integrator, Resumable, Start, Stop, TrBdf2, TrBdf2Options, TrBdf2Stepper,
};
use ema_solver::model::{InputSignal, Model};
use ema_system::design::ParameterSets;
use ema_system::evaluation::{DrivenModel, EvaluationPath};
use ema_system::{EmaParameters, SimulationOptions};
use std::path::Path;

/// The FMI interface an instance was created for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// The host integrates the states.
    ModelExchange,
    /// `fmi3DoStep` integrates them.
    CoSimulation,
}

/// The FMI 3.0 state of an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// After instantiation.
    Instantiated,
    /// Between `fmi3EnterInitializationMode` and `fmi3ExitInitializationMode`.
    Initialization,
    /// Model Exchange's Event Mode.
    Event,
    /// Model Exchange's Continuous-Time Mode.
    ContinuousTime,
    /// Co-Simulation's Step Mode.
    Step,
    /// After `fmi3Terminate`.
    Terminated,
}

impl Mode {
    /// The mode's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Instantiated => "Instantiated mode",
            Mode::Initialization => "Initialization Mode",
            Mode::Event => "Event Mode",
            Mode::ContinuousTime => "Continuous-Time Mode",
            Mode::Step => "Step Mode",
            Mode::Terminated => "Terminated state",
        }
    }
}

pub use crate::model::{MODEL_FILE, PARAMETER_FILE};

/// A value of a parameter, as the parameter file types it.
#[derive(Debug, Clone, PartialEq)]
enum ParameterValue {
    Number(f64),
    Switch(bool),
    Choice(String),
}

impl ParameterValue {
    /// The value as the right-hand side of a `KEY=VALUE` setting.
    fn setting(&self) -> String {
        match self {
            ParameterValue::Number(x) => format_f64(*x),
            ParameterValue::Switch(b) => b.to_string(),
            ParameterValue::Choice(s) => toml::Value::String(s.clone()).to_string(),
        }
    }
}

/// The host's inputs, held over a communication step.
#[derive(Debug, Clone)]
struct HeldInputs {
    values: Vec<f64>,
}

impl InputSignal for HeldInputs {
    #[inline]
    fn inputs_at(&self, _time: f64, inputs: &mut [f64]) {
        for (slot, &value) in inputs.iter_mut().zip(&self.values) {
            *slot = value;
        }
    }
}

/// One instance of the FMU.
#[derive(Debug)]
pub struct Instance {
    interface: Interface,
    mode: Mode,
    catalogue: Catalogue,
    start: FmuModel,
    start_values: Vec<ParameterValue>,
    values: Vec<ParameterValue>,
    parameters: ParameterSets,
    model: Model,
    /// The same model, evaluated as `ema simulate` evaluates it (compiled where it can be),
    /// driven by the host's inputs, for `fmi3DoStep`.
    driven: DrivenModel<HeldInputs>,
    /// TR-BDF2 as the last `fmi3DoStep` left it (its step size, Jacobian and factorisation);
    /// `None` until the first step and after anything that invalidates it (parameters, states
    /// or tolerances set, a failure).
    stepper: Option<TrBdf2Stepper>,
    /// The inputs the stepper's derivative was last evaluated with.
    stepped_with: Vec<f64>,
    time: f64,
    state: Vec<f64>,
    inputs: Vec<f64>,
    derivatives: Vec<f64>,
    signals: Vec<f64>,
    evaluated: bool,
    relative_tolerance: f64,
    absolute_tolerance: f64,
    host_tolerance: Option<f64>,
}

/// The value of every parameter of `sets`, in the order of [`ParameterSets::keys`].
fn values_of(sets: &ParameterSets) -> Result<Vec<ParameterValue>, FmuError> {
    let mut values = Vec::new();
    for scope in sets.scopes() {
        for (_, value, _) in crate::variables::parameter_values(sets.get(scope)?)? {
            values.push(match value {
                toml::Value::Float(x) => ParameterValue::Number(x),
                toml::Value::Integer(n) => ParameterValue::Number(n as f64),
                toml::Value::Boolean(b) => ParameterValue::Switch(b),
                toml::Value::String(s) => ParameterValue::Choice(s),
                other => ParameterValue::Choice(other.to_string()),
            });
        }
    }
    Ok(values)
}

/// The model of `source`'s design on `parameters`, and its evaluation for `fmi3DoStep`.
fn built(
    source: &FmuModel,
    parameters: &ParameterSets,
) -> Result<(Model, DrivenModel<HeldInputs>), FmuError> {
    crate::ranges::check_parameters(parameters)?;
    let declared = source
        .design()
        .with_parameters(parameters.clone())
        .build(&Default::default())?;
    let held = HeldInputs {
        values: vec![0.0; declared.model.input_count()],
    };
    let driven = DrivenModel::for_declared(&declared, held);
    Ok((declared.model, driven))
}

impl Instance {
    /// A new instance of the FMU whose resources are under `resource_directory`: the
    /// reference's with the start values of `resources/parameters.toml`, or a model's from
    /// its `resources/model.toml` (the file `ema fmu` packs into every FMU).
    ///
    /// # Errors
    /// As [`FmuModel::load`]; [`FmuError::Model`] if the start values are refused.
    pub fn new(interface: Interface, resource_directory: Option<&Path>) -> Result<Self, FmuError> {
        Self::of(interface, FmuModel::load(resource_directory)?)
    }

    /// A new instance of the reference whose start values are `parameters`.
    ///
    /// # Errors
    /// [`FmuError::Model`] if the parameters are refused.
    pub fn with_parameters(
        interface: Interface,
        parameters: EmaParameters,
    ) -> Result<Self, FmuError> {
        Self::of(interface, FmuModel::reference(&parameters))
    }

    /// A new instance of `source`, on its start values.
    ///
    /// # Errors
    /// [`FmuError::Model`] if the parameters are refused or the design does not build;
    /// as [`Catalogue::of`].
    pub fn of(interface: Interface, source: FmuModel) -> Result<Self, FmuError> {
        let parameters = source.parameters().clone();
        let (model, driven) = built(&source, &parameters)?;
        let catalogue = Catalogue::of(&source)?;
        let start_values = values_of(&parameters)?;
        let defaults = SimulationOptions::default();
        let n = model.state_count();
        Ok(Self {
            interface,
            mode: Mode::Instantiated,
            catalogue,
            start: source,
            values: start_values.clone(),
            start_values,
            parameters,
            time: 0.0,
            state: vec![0.0; n],
            inputs: vec![0.0; model.input_count()],
            stepped_with: vec![0.0; model.input_count()],
            derivatives: vec![0.0; n],
            signals: vec![0.0; model.signal_count()],
            model,
            driven,
            stepper: None,
            evaluated: false,
            relative_tolerance: defaults.relative_tolerance,
            absolute_tolerance: defaults.absolute_tolerance,
            host_tolerance: None,
        })
    }

    /// Refuses a host's instantiation token that is not this FMU's: the model description
    /// the host read is of another FMU than the resources this instance was built from.
    ///
    /// # Errors
    /// [`FmuError::TokenMismatch`].
    pub fn check_token(&self, token: &str) -> Result<(), FmuError> {
        let expected = self.catalogue.instantiation_token();
        if token == expected {
            Ok(())
        } else {
            Err(FmuError::TokenMismatch {
                given: token.to_owned(),
                expected: expected.to_owned(),
            })
        }
    }

    /// The interface it was created for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// Its mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Its variables.
    pub fn catalogue(&self) -> &Catalogue {
        &self.catalogue
    }

    /// The parameter sets in force (validated).
    pub fn parameters(&self) -> &ParameterSets {
        &self.parameters
    }

    /// What the instance is of, on its start values.
    pub fn source(&self) -> &FmuModel {
        &self.start
    }

    /// Its time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    fn require(&self, function: &'static str, allowed: &[Mode]) -> Result<(), FmuError> {
        if allowed.contains(&self.mode) {
            Ok(())
        } else {
            Err(FmuError::WrongMode {
                function,
                mode: self.mode.name(),
            })
        }
    }

    fn require_interface(
        &self,
        function: &'static str,
        interface: Interface,
    ) -> Result<(), FmuError> {
        if self.interface == interface {
            Ok(())
        } else {
            Err(FmuError::Unsupported {
                function,
                reason: match self.interface {
                    Interface::ModelExchange => "this instance is Model Exchange",
                    Interface::CoSimulation => "this instance is Co-Simulation",
                },
            })
        }
    }

    /// Checks the host's tolerance and start time (`fmi3EnterInitializationMode`,
    /// `fmi2SetupExperiment`).
    ///
    /// # Errors
    /// [`FmuError::InvalidArgument`] for a start time that is not finite, as
    /// [`crate::ranges::check_tolerance`] for the tolerance.
    pub fn check_experiment(tolerance: Option<f64>, start_time: f64) -> Result<(), FmuError> {
        if !start_time.is_finite() {
            return Err(FmuError::InvalidArgument {
                name: "startTime",
                value: start_time,
                allowed: "a finite time in s",
            });
        }
        if let Some(tolerance) = tolerance {
            crate::ranges::check_tolerance("tolerance", tolerance, true)?;
        }
        Ok(())
    }

    /// `fmi3EnterInitializationMode`.
    pub fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
    ) -> Result<(), FmuError> {
        self.require("fmi3EnterInitializationMode", &[Mode::Instantiated])?;
        Self::check_experiment(tolerance, start_time)?;
        self.host_tolerance = tolerance;
        self.time = start_time;
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// The parameter values as settings, validated as a whole, set by set.
    fn validated(&self, values: &[ParameterValue]) -> Result<ParameterSets, FmuError> {
        let settings: Vec<String> = self
            .catalogue
            .keys()
            .iter()
            .zip(values)
            .map(|(key, value)| format!("{key}={}", value.setting()))
            .collect();
        Ok(self.start.parameters().with_settings(&settings)?)
    }

    /// Makes `values` the parameters in force (rebuilding the model), or leaves everything
    /// as it was.
    fn apply(&mut self, values: Vec<ParameterValue>) -> Result<(), FmuError> {
        let parameters = self.validated(&values)?;
        let (model, driven) = built(&self.start, &parameters)?;
        self.values = values;
        self.parameters = parameters;
        self.model = model;
        self.driven = driven;
        self.stepper = None;
        self.evaluated = false;
        Ok(())
    }

    /// `fmi3ExitInitializationMode`: the parameters are checked together here (two that are
    /// only valid together may be set in either order).
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.require("fmi3ExitInitializationMode", &[Mode::Initialization])?;
        self.apply(self.values.clone())?;
        if let Some(tolerance) = self.host_tolerance {
            let ratio = self.absolute_tolerance / self.relative_tolerance;
            self.relative_tolerance = tolerance;
            self.absolute_tolerance = tolerance * ratio;
        }
        self.mode = match self.interface {
            Interface::ModelExchange => Mode::Event,
            Interface::CoSimulation => Mode::Step,
        };
        Ok(())
    }

    /// `fmi3EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        self.require_interface("fmi3EnterEventMode", Interface::ModelExchange)?;
        self.require("fmi3EnterEventMode", &[Mode::ContinuousTime, Mode::Event])?;
        self.mode = Mode::Event;
        Ok(())
    }

    /// `fmi3UpdateDiscreteStates`: the model has no discrete states and no time events.
    pub fn update_discrete_states(&mut self) -> Result<(), FmuError> {
        self.require("fmi3UpdateDiscreteStates", &[Mode::Event, Mode::Step])?;
        Ok(())
    }

    /// `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        self.require_interface("fmi3EnterContinuousTimeMode", Interface::ModelExchange)?;
        self.require("fmi3EnterContinuousTimeMode", &[Mode::Event])?;
        self.mode = Mode::ContinuousTime;
        Ok(())
    }

    /// `fmi3EnterStepMode`.
    pub fn enter_step_mode(&mut self) -> Result<(), FmuError> {
        self.require_interface("fmi3EnterStepMode", Interface::CoSimulation)?;
        self.require("fmi3EnterStepMode", &[Mode::Step])?;
        Ok(())
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.require(
            "fmi3Terminate",
            &[Mode::Event, Mode::ContinuousTime, Mode::Step],
        )?;
        self.mode = Mode::Terminated;
        Ok(())
    }

    /// `fmi3Reset`: back to the start values, at rest, as after instantiation.
    pub fn reset(&mut self) -> Result<(), FmuError> {
        let fresh = Self::of(self.interface, self.start.clone())?;
        *self = fresh;
        self.values.clone_from(&self.start_values);
        Ok(())
    }

    /// `fmi3SetTime` (Model Exchange).
    pub fn set_time(&mut self, time: f64) -> Result<(), FmuError> {
        self.require_interface("fmi3SetTime", Interface::ModelExchange)?;
        self.require("fmi3SetTime", &[Mode::Event, Mode::ContinuousTime])?;
        if !time.is_finite() {
            return Err(FmuError::InvalidArgument {
                name: "time",
                value: time,
                allowed: "a finite time in s",
            });
        }
        self.time = time;
        Ok(())
    }

    /// `fmi3SetContinuousStates`: a non-finite state is refused, naming it.
    pub fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), FmuError> {
        self.require_interface("fmi3SetContinuousStates", Interface::ModelExchange)?;
        self.require(
            "fmi3SetContinuousStates",
            &[Mode::Event, Mode::ContinuousTime],
        )?;
        self.check_length("fmi3SetContinuousStates", "continuousStates", states.len())?;
        if let Some((i, &x)) = states.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(FmuError::NotFinite {
                name: self.model.state_names().get(i).cloned().unwrap_or_default(),
                value: x,
                unit: String::new(),
            });
        }
        self.state.copy_from_slice(states);
        self.evaluated = false;
        Ok(())
    }

    fn check_length(
        &self,
        function: &'static str,
        what: &'static str,
        given: usize,
    ) -> Result<(), FmuError> {
        if given == self.state.len() {
            Ok(())
        } else {
            Err(FmuError::WrongLength {
                function,
                what,
                given,
                expected: self.state.len(),
            })
        }
    }

    /// The continuous states.
    pub fn continuous_states(&self) -> &[f64] {
        &self.state
    }

    /// Evaluates the model at the current state and inputs, once, and refuses a non-finite
    /// derivative or output.
    fn evaluate(&mut self) -> Result<(), FmuError> {
        if !self.evaluated {
            self.model.evaluate(
                &self.state,
                &self.inputs,
                &mut self.derivatives,
                &mut self.signals,
            );
            self.evaluated = true;
        }
        crate::ranges::check_evaluation(
            &self.model,
            self.time,
            &self.state,
            &self.inputs,
            &self.derivatives,
            &self.signals,
        )
    }

    /// `fmi3GetContinuousStateDerivatives`.
    ///
    /// # Errors
    /// [`FmuError::NonFinite`] naming the derivative or output and the state that gave it.
    pub fn derivatives(&mut self) -> Result<&[f64], FmuError> {
        self.evaluate()?;
        Ok(&self.derivatives)
    }

    /// The states' nominal values.
    pub fn nominals(&self) -> &[f64] {
        self.catalogue.nominals()
    }

    /// `fmi3GetFloat64` of one variable.
    pub fn get_float64(&mut self, value_reference: u32) -> Result<f64, FmuError> {
        let variable = self.catalogue.find(value_reference)?;
        let role = variable.role;
        if variable.value_type != ValueType::Float64 {
            return Err(FmuError::WrongType {
                name: variable.name.clone(),
                actual: variable.value_type.name(),
                requested: "Float64",
            });
        }
        Ok(match role {
            Role::Time => self.time,
            Role::Input(i) => self.inputs.get(i).copied().unwrap_or(f64::NAN),
            Role::State(i) => self.state.get(i).copied().unwrap_or(f64::NAN),
            Role::Derivative(i) => {
                self.evaluate()?;
                self.derivatives.get(i).copied().unwrap_or(f64::NAN)
            }
            Role::Signal(i) => {
                self.evaluate()?;
                self.signals.get(i).copied().unwrap_or(f64::NAN)
            }
            Role::Parameter(i) => match self.values.get(i) {
                Some(ParameterValue::Number(x)) => *x,
                _ => f64::NAN,
            },
            Role::Solver(SolverSetting::RelativeTolerance) => self.relative_tolerance,
            Role::Solver(SolverSetting::AbsoluteTolerance) => self.absolute_tolerance,
        })
    }

    /// `fmi3GetBoolean` of one variable.
    pub fn get_boolean(&self, value_reference: u32) -> Result<bool, FmuError> {
        let variable = self.catalogue.find(value_reference)?;
        match (variable.role, variable.value_type) {
            (Role::Parameter(i), ValueType::Boolean) => match self.values.get(i) {
                Some(ParameterValue::Switch(b)) => Ok(*b),
                _ => Ok(false),
            },
            _ => Err(FmuError::WrongType {
                name: variable.name.clone(),
                actual: variable.value_type.name(),
                requested: "Boolean",
            }),
        }
    }

    /// `fmi3GetString` of one variable.
    pub fn get_string(&self, value_reference: u32) -> Result<String, FmuError> {
        let variable = self.catalogue.find(value_reference)?;
        match (variable.role, variable.value_type) {
            (Role::Parameter(i), ValueType::String) => match self.values.get(i) {
                Some(ParameterValue::Choice(s)) => Ok(s.clone()),
                _ => Ok(String::new()),
            },
            _ => Err(FmuError::WrongType {
                name: variable.name.clone(),
                actual: variable.value_type.name(),
                requested: "String",
            }),
        }
    }

    /// Whether a parameter of this variability may be set now.
    fn check_settable(&self, value_reference: u32) -> Result<(), FmuError> {
        let variable = self.catalogue.find(value_reference)?;
        let allowed: &[Mode] = match (variable.role, variable.variability) {
            (Role::Input(_), _) => &[
                Mode::Instantiated,
                Mode::Initialization,
                Mode::Event,
                Mode::ContinuousTime,
                Mode::Step,
            ],
            (Role::Parameter(_), Variability::Tunable) => &[
                Mode::Instantiated,
                Mode::Initialization,
                Mode::Event,
                Mode::Step,
            ],
            (Role::Parameter(_) | Role::Solver(_) | Role::State(_), _) => {
                &[Mode::Instantiated, Mode::Initialization]
            }
            _ => &[],
        };
        if allowed.contains(&self.mode) {
            Ok(())
        } else {
            Err(FmuError::NotSettable {
                name: variable.name.clone(),
                causality: variable.causality,
                variability: variable.variability.name(),
                mode: self.mode.name(),
            })
        }
    }

    /// Sets parameter `index` to `value`: checked at once where the mode allows no later
    /// check (a tunable parameter after initialisation), else at `fmi3ExitInitializationMode`.
    fn set_parameter(&mut self, index: usize, value: ParameterValue) -> Result<(), FmuError> {
        let mut values = self.values.clone();
        if let Some(slot) = values.get_mut(index) {
            *slot = value;
        }
        if matches!(self.mode, Mode::Event | Mode::Step) {
            self.apply(values)
        } else {
            // Type and choice are checked now, ranges and cross-field rules with the rest.
            if let Some(key) = self.catalogue.keys().get(index) {
                let setting = format!(
                    "{key}={}",
                    values
                        .get(index)
                        .map(ParameterValue::setting)
                        .unwrap_or_default()
                );
                let mut probe = self.parameters.clone();
                if let Err(error) = probe.apply_setting(&setting)
                    && !matches!(error, ema_system::EmaError::Parameter(_))
                {
                    return Err(error.into());
                }
            }
            self.values = values;
            Ok(())
        }
    }

    /// `fmi3SetFloat64` of one variable: a NaN or infinite value is refused, naming it.
    pub fn set_float64(&mut self, value_reference: u32, value: f64) -> Result<(), FmuError> {
        self.check_settable(value_reference)?;
        let variable = self.catalogue.find(value_reference)?;
        if variable.value_type != ValueType::Float64 {
            return Err(FmuError::WrongType {
                name: variable.name.clone(),
                actual: variable.value_type.name(),
                requested: "Float64",
            });
        }
        if !value.is_finite() {
            return Err(FmuError::NotFinite {
                name: variable.name.clone(),
                value,
                unit: variable
                    .unit
                    .as_ref()
                    .map(|u| format!(" in {u}"))
                    .unwrap_or_default(),
            });
        }
        match variable.role {
            Role::Input(i) => {
                if let Some(kind) = self.catalogue.input_kind(i) {
                    crate::ranges::check_input(&variable.name, kind, value)?;
                }
                if let Some(slot) = self.inputs.get_mut(i) {
                    *slot = value;
                }
                self.evaluated = false;
                Ok(())
            }
            Role::State(i) => {
                if let Some(slot) = self.state.get_mut(i) {
                    *slot = value;
                }
                self.stepper = None;
                self.evaluated = false;
                Ok(())
            }
            Role::Parameter(i) => self.set_parameter(i, ParameterValue::Number(value)),
            Role::Solver(setting) => {
                crate::ranges::check_tolerance(
                    &variable.name,
                    value,
                    setting == SolverSetting::RelativeTolerance,
                )?;
                match setting {
                    SolverSetting::RelativeTolerance => self.relative_tolerance = value,
                    SolverSetting::AbsoluteTolerance => self.absolute_tolerance = value,
                }
                self.stepper = None;
                Ok(())
            }
            Role::Time | Role::Derivative(_) | Role::Signal(_) => Err(FmuError::NotSettable {
                name: variable.name.clone(),
                causality: variable.causality,
                variability: variable.variability.name(),
                mode: self.mode.name(),
            }),
        }
    }

    /// `fmi3SetBoolean` of one variable.
    pub fn set_boolean(&mut self, value_reference: u32, value: bool) -> Result<(), FmuError> {
        self.check_settable(value_reference)?;
        let variable = self.catalogue.find(value_reference)?;
        match (variable.role, variable.value_type) {
            (Role::Parameter(i), ValueType::Boolean) => {
                if let Some(key) = self.catalogue.parameter_keys().get(i) {
                    crate::ranges::check_switch(&key.local, &key.key, value)?;
                }
                self.set_parameter(i, ParameterValue::Switch(value))
            }
            _ => Err(FmuError::WrongType {
                name: variable.name.clone(),
                actual: variable.value_type.name(),
                requested: "Boolean",
            }),
        }
    }

    /// `fmi3SetString` of one variable.
    pub fn set_string(&mut self, value_reference: u32, value: &str) -> Result<(), FmuError> {
        self.check_settable(value_reference)?;
        let variable = self.catalogue.find(value_reference)?;
        match (variable.role, variable.value_type) {
            (Role::Parameter(i), ValueType::String) => {
                self.set_parameter(i, ParameterValue::Choice(value.to_owned()))
            }
            _ => Err(FmuError::WrongType {
                name: variable.name.clone(),
                actual: variable.value_type.name(),
                requested: "String",
            }),
        }
    }

    /// How `fmi3DoStep` evaluates the model: as `ema simulate` does, the pinned reference
    /// for the reference, pinned chains for a model of library chains.
    pub fn evaluation_path(&self) -> EvaluationPath {
        self.driven.evaluator().path()
    }

    /// Whether `fmi3DoStep` evaluates the model on a compiled path (the pinned reference or
    /// pinned chains, as `ema simulate` does), not part by part.
    pub fn is_compiled(&self) -> bool {
        self.evaluation_path() != EvaluationPath::Declared
    }

    /// What `fmi3DoStep` has cost since its integrator was last started (`None` before the
    /// first step, and after anything that makes the next step start afresh).
    pub fn step_statistics(&self) -> Option<ema_solver::integrate::Statistics> {
        self.stepper.as_ref().map(|stepper| stepper.statistics())
    }

    /// `fmi3DoStep`: TR-BDF2 over `[time, time + step]` with the inputs held at their values,
    /// to the tolerances of `solver.*`, resumed from where the previous step left it: its
    /// step size, Jacobian and factorisation are kept, and an input the host changed restarts
    /// it (the derivative there, the error history) only when one did change. On failure the
    /// state and time stay at the start of the step.
    pub fn do_step(&mut self, current_time: f64, step: f64) -> Result<(), FmuError> {
        self.require_interface("fmi3DoStep", Interface::CoSimulation)?;
        self.require("fmi3DoStep", &[Mode::Step])?;
        if !(step.is_finite() && step > 0.0) {
            return Err(FmuError::InvalidArgument {
                name: "communicationStepSize",
                value: step,
                allowed: "> 0 s and finite",
            });
        }
        let tolerance = 1e-9 * self.time.abs().max(step);
        if !current_time.is_finite() || (current_time - self.time).abs() > tolerance {
            return Err(FmuError::InvalidArgument {
                name: "currentCommunicationPoint",
                value: current_time,
                allowed: "the time the previous step ended at",
            });
        }
        let failed = |source| FmuError::Step {
            time: current_time,
            step,
            source,
        };
        for (held, &value) in self.driven.inputs_mut().values.iter_mut().zip(&self.inputs) {
            *held = value;
        }
        let system = &self.driven;
        let (mut stepper, restart) = match self.stepper.take() {
            Some(resumed) => (resumed, self.stepped_with != self.inputs),
            None => {
                let options = AdaptiveOptions {
                    relative_tolerance: self.relative_tolerance,
                    absolute_tolerance: self.absolute_tolerance,
                    max_step: f64::INFINITY,
                    initial_step: None,
                    max_steps: ema_system::scenario::DEFAULT_MAX_STEPS,
                    wall_clock_limit_s: None,
                };
                let method = TrBdf2::new(TrBdf2Options::from_adaptive(&options)).map_err(failed)?;
                let start = Start {
                    time: self.time,
                    state: &self.state,
                    jump: false,
                    end_time: f64::INFINITY,
                };
                (method.start(system, start).map_err(failed)?, false)
            }
        };
        if restart {
            stepper.restart(system).map_err(failed)?;
        }
        self.stepped_with.clone_from(&self.inputs);
        let end_time = self.time + step;
        stepper
            .advance_to(system, Stop::at(end_time), &mut |_: f64, _: &[f64]| {})
            .map_err(failed)?;
        let started = std::mem::replace(&mut self.state, stepper.state().to_vec());
        let start_time = std::mem::replace(&mut self.time, end_time);
        self.stepper = Some(stepper);
        self.evaluated = false;
        if let Err(error) = self.evaluate() {
            // A step that ends in a non-finite output is not taken, and the integrator that
            // took it starts afresh.
            self.state = started;
            self.time = start_time;
            self.evaluated = false;
            self.stepper = None;
            return Err(error);
        }
        Ok(())
    }
}
