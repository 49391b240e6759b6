//! The controller declared in a model, as the drive chain declares it, on a bench of stub
//! parts: every measurement it reads is a state or an input the test sets, so a test checks
//! the two parts the model evaluates (sensing and loops), not a copy of their equations.
//!
//! The bench's parts: a rotor and two masses that own the nodes the controller reads (each
//! holds its node still: the rates are the node's velocity and zero acceleration), a winding
//! that owns the current state (rate zero), and a source that writes the transmission force
//! from an input.

// Helpers shared by several test files: each uses a part of them, and a failed construction
// is a test failure like any other.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ema_control::{
    CascadeController, ControllerConnections, ControllerFaults, ControllerParameters,
    ControllerSignals, PlantScaling,
};
use ema_solver::model::{
    Frame, Input, Model, ModelBuilder, Part, Quantity, Role, RotationalNode, Signal, StateId,
    TranslationalNode,
};
use ema_solver::ports::{Force, Voltage};
use ema_solver::scalar::Scalar;

/// The drivetrain numbers of the reference EMA (lead 2 mm, ratio 3.33, η 0.98, Kt 0.179).
pub fn scaling() -> PlantScaling {
    PlantScaling::from_drivetrain(0.002, 3.33, 0.98, 0.179).unwrap()
}

/// A body that owns a rotational node and holds it at its state: `dθ/dt = ω`, `dω/dt = 0`.
#[derive(Debug, Clone)]
struct HeldRotor {
    node: RotationalNode,
}

impl Part for HeldRotor {
    fn role(&self) -> Role {
        Role::Body
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let motion = frame.rotation(self.node);
        frame.set_derivative(self.node.angle_state(), motion.speed);
        frame.set_derivative(
            self.node.speed_state(),
            frame.net_torque(self.node).value() * 0.0,
        );
    }
}

/// A body that owns a translational node and holds it at its state.
#[derive(Debug, Clone)]
struct HeldMass {
    node: TranslationalNode,
}

impl Part for HeldMass {
    fn role(&self) -> Role {
        Role::Body
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let velocity = frame.motion(self.node).velocity;
        let still = frame.net_force(self.node).value() * 0.0;
        frame.set_translational_rates(self.node, velocity, still);
    }
}

/// The owner of the current state, reading the controller's voltage (rate zero).
#[derive(Debug, Clone)]
struct HeldWinding {
    current: StateId,
    voltage: Signal<Voltage>,
}

impl Part for HeldWinding {
    fn role(&self) -> Role {
        Role::Element
    }
    fn signals_read(&self) -> Vec<usize> {
        vec![self.voltage.index()]
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let still = frame.signal(self.voltage) * 0.0;
        frame.set_derivative(self.current, still);
    }
}

/// The transmission force, written from an input.
#[derive(Debug, Clone)]
struct ForceSource {
    input: Input<Force>,
    force: Signal<Force>,
}

impl Part for ForceSource {
    fn role(&self) -> Role {
        Role::Element
    }
    fn signals_written(&self) -> Vec<usize> {
        vec![self.force.index()]
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let force = frame.input(self.input);
        frame.set_signal(self.force, force);
    }
}

/// What the controller sees at one instant: the bench's states and inputs. The rod's and the
/// housing's positions are what the LVDT measures (`xr − xh`), the rotor's angle what the
/// resolver measures (`r·θm`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Operating {
    /// The position command x_cmd, m.
    pub position_command: f64,
    /// Its slope, m/s.
    pub command_rate: f64,
    /// The rotor angle θm, rad.
    pub motor_angle: f64,
    /// The rotor speed ωm, rad/s.
    pub motor_speed: f64,
    /// The winding current i, A.
    pub current: f64,
    /// The rod's position and velocity, m and m/s.
    pub rod: (f64, f64),
    /// The housing's position and velocity, m and m/s.
    pub housing: (f64, f64),
    /// The transmission force Ft, N.
    pub transmission_force: f64,
    /// The controller's states zv (A), zi (V), zf (N).
    pub integrators: [f64; 3],
}

/// The controller on the bench.
pub struct Bench {
    /// The model: the controller's two parts and the bench's.
    pub model: Model,
    /// The controller's signals.
    pub signals: ControllerSignals,
}

/// What one evaluation of the bench gives.
#[derive(Debug, Clone)]
pub struct Evaluated {
    /// Every derivative, in the model's state order.
    pub derivative: Vec<f64>,
    /// Every signal, in the model's signal order.
    pub signals: Vec<f64>,
    signal_names: Vec<String>,
    state_names: Vec<String>,
}

impl Evaluated {
    /// The signal `name`.
    pub fn signal(&self, name: &str) -> f64 {
        let i = self
            .signal_names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no signal `{name}`"));
        self.signals[i]
    }

    /// The derivative of the state `name`.
    pub fn rate(&self, name: &str) -> f64 {
        let i = self
            .state_names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no state `{name}`"));
        self.derivative[i]
    }

    /// The motor voltage the controller commands, V.
    pub fn voltage(&self) -> f64 {
        self.signal("voltage")
    }

    /// The current demand after the limit, A.
    pub fn current_demand(&self) -> f64 {
        self.signal("current_demand")
    }

    /// The speed demand, rad/s.
    pub fn speed_demand(&self) -> f64 {
        self.signal("speed_demand")
    }

    /// The rates of zv, zi and zf.
    pub fn integrator_rates(&self) -> [f64; 3] {
        ema_control::cascade::STATE_NAMES.map(|name| self.rate(name))
    }
}

impl Bench {
    /// The healthy controller with `parameters` on the bench.
    pub fn new(parameters: ControllerParameters) -> Self {
        Self::with_faults(parameters, |_| ControllerFaults::default())
    }

    /// The controller with `parameters` and the faults `faults` declares on the builder (its
    /// inputs are the model's, set through [`Bench::evaluate_with`]).
    pub fn with_faults(
        parameters: ControllerParameters,
        faults: impl FnOnce(&mut ModelBuilder) -> ControllerFaults,
    ) -> Self {
        let mut m = ModelBuilder::new();
        let position_command = m.input("position_command");
        let command_rate = m.input("command_rate");
        let force_input = m.input("transmission_force_input");
        let faults = faults(&mut m);
        let controller = CascadeController::new(parameters, scaling())
            .unwrap()
            .with_faults(faults);
        let rotor = m.rotational_node("motor");
        let current = m.state::<ema_solver::ports::Current>("motor", "current");
        let rod = m.translational_node("rod");
        let housing = m.translational_node("housing");
        let transmission_force = m.signal("", "transmission_force");
        let voltage = m.signal("", "voltage");
        m.part(
            "force_source",
            ForceSource {
                input: force_input,
                force: transmission_force,
            },
        );
        let signals = m
            .add(
                "",
                controller,
                ControllerConnections {
                    position_command,
                    command_rate,
                    rotor,
                    current,
                    rod,
                    housing,
                    transmission_force,
                    voltage,
                },
            )
            .unwrap();
        m.part("winding", HeldWinding { current, voltage });
        m.part("motor", HeldRotor { node: rotor });
        m.part("rod", HeldMass { node: rod });
        m.part("housing", HeldMass { node: housing });
        Self {
            model: m.build().unwrap(),
            signals,
        }
    }

    /// The model's state at `operating` (a fault's hold state, when declared, at 0).
    pub fn state(&self, operating: &Operating) -> Vec<f64> {
        let mut state = vec![0.0; self.model.state_count()];
        let mut set = |name: &str, value: f64| {
            let i = self.model.state_index(name).unwrap();
            state[i] = value;
        };
        set("motor_angle", operating.motor_angle);
        set("motor_speed", operating.motor_speed);
        set("motor_current", operating.current);
        set("rod_position", operating.rod.0);
        set("rod_velocity", operating.rod.1);
        set("housing_position", operating.housing.0);
        set("housing_velocity", operating.housing.1);
        for (name, value) in ema_control::cascade::STATE_NAMES
            .iter()
            .zip(operating.integrators)
        {
            set(name, value);
        }
        state
    }

    /// The model's inputs at `operating`, with `extra` (input name, value) for the faults'.
    pub fn inputs(&self, operating: &Operating, extra: &[(&str, f64)]) -> Vec<f64> {
        let mut inputs = vec![0.0; self.model.input_count()];
        let mut set = |name: &str, value: f64| match self.model.quantity(name) {
            Ok(Quantity::Input(i)) => inputs[i] = value,
            other => panic!("`{name}` is not an input: {other:?}"),
        };
        set("position_command", operating.position_command);
        set("command_rate", operating.command_rate);
        set("transmission_force_input", operating.transmission_force);
        for (name, value) in extra {
            set(name, *value);
        }
        inputs
    }

    /// The model evaluated at `operating`.
    pub fn evaluate(&self, operating: &Operating) -> Evaluated {
        self.evaluate_with(operating, &[])
    }

    /// The model evaluated at `operating` with the faults' inputs `extra`, and its state
    /// overridden by `state` where given.
    pub fn evaluate_with(&self, operating: &Operating, extra: &[(&str, f64)]) -> Evaluated {
        let state = self.state(operating);
        self.evaluate_at(&state, &self.inputs(operating, extra))
    }

    /// The model evaluated at `state` and `inputs`.
    pub fn evaluate_at(&self, state: &[f64], inputs: &[f64]) -> Evaluated {
        let mut derivative = vec![f64::NAN; self.model.state_count()];
        let mut signals = vec![f64::NAN; self.model.signal_count()];
        self.model
            .evaluate(state, inputs, &mut derivative, &mut signals);
        Evaluated {
            derivative,
            signals,
            signal_names: self.model.signal_names().to_vec(),
            state_names: self.model.state_names().to_vec(),
        }
    }
}
