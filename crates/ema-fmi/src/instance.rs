//! One FMU instance in safe Rust: its mode, parameters, state and inputs, Model Exchange's
//! state and derivative access, and Co-Simulation's step through ema's own TR-BDF2, resumed
//! from one communication point to the next over the actuator's compiled evaluation. The C
//! boundary (`ffi`) only converts pointers and statuses and calls these methods.

use crate::error::FmuError;
use crate::variables::{Catalogue, Role, SolverSetting, ValueType, Variability, format_f64};
use ema_solver::integrate::{
    AdaptiveOptions, Integrator, Resumable, Start, Stop, TrBdf2, TrBdf2Options, TrBdf2Stepper,
};
use ema_solver::model::Model;
use ema_solver::system::OdeSystem;
use ema_system::actuator::inputs;
use ema_system::{Actuator, Command, EmaParameters, SimulationOptions, reference_model};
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

/// The parameter file the FMU carries in its `resources/` folder.
pub const PARAMETER_FILE: &str = "parameters.toml";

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

/// One instance of the FMU.
#[derive(Debug)]
pub struct Instance {
    interface: Interface,
    mode: Mode,
    catalogue: Catalogue,
    start: EmaParameters,
    start_values: Vec<ParameterValue>,
    values: Vec<ParameterValue>,
    parameters: EmaParameters,
    model: Model,
    /// The same model, evaluated as `ema simulate` evaluates it (compiled where it can be),
    /// for `fmi3DoStep`.
    actuator: Actuator,
    /// TR-BDF2 as the last `fmi3DoStep` left it (its step size, Jacobian and factorisation),
    /// and the inputs its derivative was evaluated with; `None` until the first step and
    /// after anything that invalidates it (parameters, states or tolerances set, a failure).
    stepper: Option<(TrBdf2Stepper, [f64; inputs::COUNT])>,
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

fn values_of(parameters: &EmaParameters) -> Result<Vec<ParameterValue>, FmuError> {
    crate::variables::parameter_values(parameters)?
        .into_iter()
        .map(|(_, value, _)| {
            Ok(match value {
                toml::Value::Float(x) => ParameterValue::Number(x),
                toml::Value::Integer(n) => ParameterValue::Number(n as f64),
                toml::Value::Boolean(b) => ParameterValue::Switch(b),
                toml::Value::String(s) => ParameterValue::Choice(s),
                other => ParameterValue::Choice(other.to_string()),
            })
        })
        .collect()
}

impl Instance {
    /// A new instance whose start values are those of `resources/parameters.toml` under
    /// `resource_directory`, the file `ema fmu` packs into every FMU.
    ///
    /// # Errors
    /// [`FmuError::MissingResources`] without a resource directory, [`FmuError::Model`] if
    /// the parameter file is missing, unreadable (not a regular file, over the size limit) or
    /// refused: the defaults are never taken in its place.
    pub fn new(interface: Interface, resource_directory: Option<&Path>) -> Result<Self, FmuError> {
        let file = resource_directory
            .map(|dir| dir.join(PARAMETER_FILE))
            .ok_or(FmuError::MissingResources)?;
        let no_settings: [&str; 0] = [];
        let start = EmaParameters::from_layers(Some(&file), &no_settings)?;
        Self::with_parameters(interface, start)
    }

    /// A new instance whose start values are `parameters`.
    ///
    /// # Errors
    /// [`FmuError::Model`] if the parameters are refused.
    pub fn with_parameters(
        interface: Interface,
        parameters: EmaParameters,
    ) -> Result<Self, FmuError> {
        crate::ranges::check_parameters(&parameters)?;
        let catalogue = Catalogue::new(&parameters)?;
        let (model, _) = reference_model(&parameters)?;
        let actuator = held_actuator(&parameters)?;
        let start_values = values_of(&parameters)?;
        let defaults = SimulationOptions::default();
        let n = model.state_count();
        Ok(Self {
            interface,
            mode: Mode::Instantiated,
            catalogue,
            start: parameters,
            values: start_values.clone(),
            start_values,
            parameters,
            time: 0.0,
            state: vec![0.0; n],
            inputs: vec![0.0; model.input_count()],
            derivatives: vec![0.0; n],
            signals: vec![0.0; model.signal_count()],
            model,
            actuator,
            stepper: None,
            evaluated: false,
            relative_tolerance: defaults.relative_tolerance,
            absolute_tolerance: defaults.absolute_tolerance,
            host_tolerance: None,
        })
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

    /// The parameters in force (validated).
    pub fn parameters(&self) -> &EmaParameters {
        &self.parameters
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

    /// `fmi3EnterInitializationMode`.
    pub fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
    ) -> Result<(), FmuError> {
        self.require("fmi3EnterInitializationMode", &[Mode::Instantiated])?;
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
        self.host_tolerance = tolerance;
        self.time = start_time;
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// The parameter values as settings over the defaults, validated as a whole.
    fn validated(&self, values: &[ParameterValue]) -> Result<EmaParameters, FmuError> {
        let settings: Vec<String> = self
            .catalogue
            .keys()
            .iter()
            .zip(values)
            .map(|(key, value)| format!("{key}={}", value.setting()))
            .collect();
        Ok(EmaParameters::from_layers(None, &settings)?)
    }

    /// Makes `values` the parameters in force (rebuilding the model), or leaves everything
    /// as it was.
    fn apply(&mut self, values: Vec<ParameterValue>) -> Result<(), FmuError> {
        let parameters = self.validated(&values)?;
        crate::ranges::check_parameters(&parameters)?;
        let (model, _) = reference_model(&parameters)?;
        let actuator = held_actuator(&parameters)?;
        self.values = values;
        self.parameters = parameters;
        self.model = model;
        self.actuator = actuator;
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
        let fresh = Self::with_parameters(self.interface, self.start)?;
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
                let mut probe = self.parameters;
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
                crate::ranges::check_input(&variable.name, value)?;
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
                crate::ranges::check_switch(&variable.name, value)?;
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

    /// Whether `fmi3DoStep` evaluates the model through the compiled reference part list
    /// (as `ema simulate` does; else part by part).
    pub fn is_compiled(&self) -> bool {
        self.actuator.is_compiled()
    }

    /// What `fmi3DoStep` has cost since its integrator was last started (`None` before the
    /// first step, and after anything that makes the next step start afresh).
    pub fn step_statistics(&self) -> Option<ema_solver::integrate::Statistics> {
        self.stepper
            .as_ref()
            .map(|(stepper, _)| stepper.statistics())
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
        let mut held = [0.0; inputs::COUNT];
        for (slot, &value) in held.iter_mut().zip(&self.inputs) {
            *slot = value;
        }
        let system = HeldInputs {
            actuator: &self.actuator,
            inputs: held,
        };
        let (mut stepper, stepped_with) = match self.stepper.take() {
            Some(resumed) => resumed,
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
                (method.start(&system, start).map_err(failed)?, held)
            }
        };
        if stepped_with != held {
            stepper.restart(&system).map_err(failed)?;
        }
        let end_time = self.time + step;
        stepper
            .advance_to(&system, Stop::at(end_time), &mut |_: f64, _: &[f64]| {})
            .map_err(failed)?;
        let started = std::mem::replace(&mut self.state, stepper.state().to_vec());
        let start_time = std::mem::replace(&mut self.time, end_time);
        self.stepper = Some((stepper, held));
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

/// The actuator that `fmi3DoStep` integrates: the reference model, compiled where the
/// parameters allow. Its own command is never read (the host's inputs replace it).
fn held_actuator(parameters: &EmaParameters) -> Result<Actuator, FmuError> {
    let unused = Command::Step {
        time: 0.0,
        amplitude: 0.0,
    };
    Ok(Actuator::new(parameters, unused)?)
}

/// The actuator with the host's inputs held over a communication step.
struct HeldInputs<'a> {
    actuator: &'a Actuator,
    inputs: [f64; inputs::COUNT],
}

impl OdeSystem for HeldInputs<'_> {
    fn dimension(&self) -> usize {
        self.actuator.dimension()
    }

    fn state_name(&self, index: usize) -> &str {
        self.actuator.state_name(index)
    }

    #[inline]
    fn rhs(&self, _time: f64, state: &[f64], derivative: &mut [f64]) {
        self.actuator
            .derivatives_with(state, &self.inputs, derivative);
    }

    fn jacobian(&self, _time: f64, state: &[f64], out: &mut [f64]) -> bool {
        self.actuator.jacobian_with(state, &self.inputs, out)
    }

    fn switching_count(&self) -> usize {
        self.actuator.switching_count()
    }

    fn switching(&self, time: f64, state: &[f64], out: &mut [f64]) {
        self.actuator.switching(time, state, out);
    }
}
