//! The cascade controller in a model: two parts, the position sensing (sensor and error) and
//! the loops, with the position error as the signal between them, so that the loop can be cut
//! there for the margins.
//!
//! ```text
//! sensing:  motor_position = r·θm,  measured_position = motor_position | xr − xh,
//!           position_error = x_cmd − measured_position
//! loops:    speed_demand = Kp·position_error (+ ẋ_cmd/r),  current_demand, voltage;
//!           derivatives of speed_integrator, current_integrator, filtered_force
//! ```

use crate::cascade::{CascadeController, Limits, STATE_NAMES};
use crate::faults::{ControllerFaults, FaultSet, LimitFactor, NoFaults};
use crate::sensor::PositionSensor;
use crate::signals::{ControllerCommand, ControllerMeasurements};
use ema_solver::model::{
    Component, Frame, Input, Length, ModelBuilder, ModelError, Part, Role, RotationalNode, Signal,
    Simplification, Simplifications, Smoothness, SmoothnessNote, StateId, TranslationalNode,
    Velocity,
};
use ema_solver::model::{Handles, SlotVisitor};
use ema_solver::ports::{Current, Force, TranslationalMotion, Voltage};
use ema_solver::scalar::{Scalar, constant, value_of};

/// The loops' current and voltage limits removed ([`CascadeController::unsaturated`]; the
/// controller keeps every other constant it was designed with): a linear model has no limits.
pub const SATURATIONS_INACTIVE: Simplification = Simplification::new("saturations_inactive");

/// What the controller reads and where its voltage goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerConnections {
    /// The rod-position command, m.
    pub position_command: Input<Length>,
    /// Its slope, m/s (velocity feed-forward).
    pub command_rate: Input<Velocity>,
    /// The motor's rotor (resolver and speed sensor).
    pub rotor: RotationalNode,
    /// The winding current state (current sensor).
    pub current: StateId,
    /// The rod and the housing (LVDT: `xr − xh`).
    pub rod: TranslationalNode,
    /// See `rod`.
    pub housing: TranslationalNode,
    /// The transmission force (force feedback).
    pub transmission_force: Signal<Force>,
    /// The motor voltage the controller writes (declared before the motor that reads it).
    pub voltage: Signal<Voltage>,
}

impl Handles for ControllerConnections {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor;
            position_command, command_rate, rotor, current, rod, housing, transmission_force,
            voltage);
    }
}

/// The controller's signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerSignals {
    /// The resolver's position `r·θm`, m.
    pub motor_position: Signal<Length>,
    /// The position that closes the loop (resolver or LVDT), m.
    pub measured_position: Signal<Length>,
    /// `x_cmd − measured_position`, m (the analysis point of the margins).
    pub position_error: Signal<Length>,
    /// The speed demand, rad/s.
    pub speed_demand: Signal<ema_solver::model::AngularSpeed>,
    /// The current demand after the limit, A.
    pub current_demand: Signal<Current>,
}

impl Handles for ControllerSignals {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor;
            motor_position, measured_position, position_error, speed_demand, current_demand);
    }
}

/// The sensing part: resolver, LVDT, the selected measurement and the error; `F` the faults
/// it is built for (healthy by default, see [`FaultSet`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionSensing<F: FaultSet = NoFaults> {
    sensor: PositionSensor,
    travel_per_radian: f64,
    connections: ControllerConnections,
    signals: ControllerSignals,
    faults: F,
    /// The frozen sensor's sample-and-hold state, when that fault is declared.
    hold: Option<StateId>,
}

impl<F: FaultSet> Handles for PositionSensing<F> {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor; connections, signals, faults, hold);
    }
}

impl<F: FaultSet> Part for PositionSensing<F> {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_written(&self) -> Vec<usize> {
        let s = &self.signals;
        vec![
            s.motor_position.index(),
            s.measured_position.index(),
            s.position_error.index(),
        ]
    }

    // The resolver's reading closes the loop through `measured_position`; its own signal is
    // for observers.
    fn observer_signals(&self) -> Vec<usize> {
        vec![self.signals.motor_position.index()]
    }

    // Always: a compiled model's evaluation is one function only if every part inlines.
    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let c = &self.connections;
        let motor_position = frame.rotation(c.rotor).angle * self.travel_per_radian;
        let sensed = self.sensed(frame);
        let measured = match self.faults.declared() {
            Some(faults) if faults.position_sensor() => self.faulty_reading(frame, sensed, faults),
            _ => sensed.position,
        };
        let error = frame.input(c.position_command) - measured;
        frame.set_observer_signal(self.signals.motor_position, motor_position);
        frame.set_signal(self.signals.measured_position, measured);
        frame.set_signal(self.signals.position_error, error);
    }
}

impl<F: FaultSet> PositionSensing<F> {
    /// What the selected sensor measures, and its rate: the resolver's `r·θm` (m) and
    /// `r·ωm` (m/s), or the LVDT's `xr − xh` and `vr − vh`.
    #[inline(always)]
    fn sensed<S: Scalar>(&self, frame: &Frame<'_, S>) -> TranslationalMotion<S> {
        let c = &self.connections;
        match self.sensor {
            PositionSensor::Motor => {
                let rotor = frame.rotation(c.rotor);
                TranslationalMotion {
                    position: rotor.angle * self.travel_per_radian,
                    velocity: rotor.speed * self.travel_per_radian,
                }
            }
            PositionSensor::Lvdt => frame.motion(c.rod) - frame.motion(c.housing),
        }
    }

    /// The reading of the `sensed` position under `faults` (see [`crate::faults`]); sets the
    /// hold's rate.
    fn faulty_reading<S: Scalar>(
        &self,
        frame: &mut Frame<'_, S>,
        sensed: TranslationalMotion<S>,
        faults: &ControllerFaults,
    ) -> S {
        let offset = faults
            .position_offset
            .map_or(constant::<S>(0.0), |offset| frame.input(offset));
        if let (Some(frozen), Some(hold)) = (faults.position_frozen, self.hold) {
            let activation = frame.input(frozen);
            let held = frame.state(hold);
            frame.set_derivative(hold, (constant::<S>(1.0) - activation) * sensed.velocity);
            // For a = 1 exactly the held value, to the bit.
            return (constant::<S>(1.0) - activation) * sensed.position
                + activation * held
                + offset;
        }
        sensed.position + offset
    }
}

/// The loops part: speed and current loops with anti-windup and the force filter; `F` the
/// faults it is built for (healthy by default, see [`FaultSet`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CascadeLoops<F: FaultSet = NoFaults> {
    controller: CascadeController,
    /// The controller's faults, as the part's type sees them.
    faults: F,
    connections: ControllerConnections,
    signals: ControllerSignals,
    states: [StateId; CascadeController::STATE_COUNT],
    /// The force sensor's reading, declared only when the force sensor has a fault.
    measured_force: Option<Signal<Force>>,
}

impl<F: FaultSet> CascadeLoops<F> {
    /// The force sensor's reading, N: the transmission force under the declared faults (see
    /// [`crate::faults`]).
    #[inline(always)]
    fn force_reading<S: Scalar>(&self, frame: &Frame<'_, S>) -> S {
        let force = frame.signal(self.connections.transmission_force);
        let Some(faults) = self.faults.declared() else {
            return force;
        };
        let reading = match faults.force_offset {
            Some(offset) => force + frame.input(offset),
            None => force,
        };
        match faults.force_frozen {
            Some((frozen, held)) => {
                let activation = frame.input(frozen);
                (constant::<S>(1.0) - activation) * reading + activation * frame.input(held)
            }
            None => reading,
        }
    }

    #[inline(always)]
    fn measurements<S: Scalar>(&self, frame: &Frame<'_, S>) -> ControllerMeasurements<S> {
        let c = &self.connections;
        ControllerMeasurements {
            command_rate: frame.input(c.command_rate),
            motor_speed: frame.rotation(c.rotor).speed,
            current: Current(frame.state(c.current)),
            transmission_force: Force(self.force_reading(frame)),
        }
    }

    /// The current and voltage limits: the parameters' times the faults' factors.
    #[inline(always)]
    fn limits<S: Scalar>(&self, frame: &Frame<'_, S>) -> Limits {
        let limits = self.controller.limits();
        let Some(faults) = self.faults.declared() else {
            return limits;
        };
        let factor = |input: Option<Input<LimitFactor>>| {
            input.map_or(1.0, |input| value_of(frame.input(input)))
        };
        Limits {
            current: limits.current * factor(faults.current_limit_factor),
            voltage: limits.voltage * factor(faults.voltage_limit_factor),
        }
    }

    /// The loops at the operating point of `frame` under `limits`: the command, the
    /// derivatives of the controller's states, and the measurements they read.
    #[inline(always)]
    fn command<S: Scalar>(
        &self,
        frame: &Frame<'_, S>,
        limits: Limits,
    ) -> (
        ControllerCommand<S>,
        [S; CascadeController::STATE_COUNT],
        ControllerMeasurements<S>,
    ) {
        let measurements = self.measurements(frame);
        let speed_demand = self.controller.speed_demand(
            frame.signal(self.signals.position_error),
            measurements.command_rate,
        );
        let state = self.states.map(|id| frame.state(id));
        let mut derivative = [constant::<S>(0.0); CascadeController::STATE_COUNT];
        let command = self.controller.inner_loops(
            &state,
            &measurements,
            speed_demand,
            limits,
            &mut derivative,
        );
        (command, derivative, measurements)
    }
}

impl<F: FaultSet> Handles for CascadeLoops<F> {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor;
            faults, connections, signals, states, measured_force);
    }
}

impl<F: FaultSet> Part for CascadeLoops<F> {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_read(&self) -> Vec<usize> {
        vec![
            self.signals.position_error.index(),
            self.connections.transmission_force.index(),
        ]
    }

    fn signals_written(&self) -> Vec<usize> {
        let mut written = vec![
            self.signals.speed_demand.index(),
            self.signals.current_demand.index(),
            self.connections.voltage.index(),
        ];
        written.extend(self.measured_force.map(|s| s.index()));
        written
    }

    // The voltage drives the motor; the demands between the loops are for observers.
    fn observer_signals(&self) -> Vec<usize> {
        vec![
            self.signals.speed_demand.index(),
            self.signals.current_demand.index(),
        ]
    }

    // Always: a compiled model's evaluation is one function only if every part inlines.
    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let (command, derivative, measurements) = self.command(frame, self.limits(frame));
        for (id, rate) in self.states.iter().zip(derivative) {
            frame.set_derivative(*id, rate);
        }
        frame.set_observer_signal(self.signals.speed_demand, command.speed_demand);
        frame.set_observer_signal(self.signals.current_demand, command.current_demand.value());
        frame.set_signal(self.connections.voltage, command.voltage.value());
        if self.faults.declared().is_some()
            && let Some(signal) = self.measured_force
        {
            frame.set_signal(signal, measurements.transmission_force.value());
        }
    }

    fn simplifications(&self) -> Vec<Simplification> {
        vec![SATURATIONS_INACTIVE]
    }

    fn simplified(&self, simplifications: &Simplifications) -> Option<Self> {
        simplifications
            .contains(SATURATIONS_INACTIVE)
            .then(|| Self {
                controller: self.controller.unsaturated(),
                ..self.clone()
            })
    }

    // The limits in force: a fault's derating or sag moves where the loops saturate.
    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote> {
        let limits = self.limits(frame);
        let (command, _, _) = self.command(frame, limits);
        let mut notes = Vec::new();
        for (what, value, limit) in [
            ("current", command.current_pre_clamp, limits.current),
            ("voltage", command.voltage_pre_clamp, limits.voltage),
        ] {
            if value.abs() == limit {
                notes.push(SmoothnessNote {
                    severity: Smoothness::Kink,
                    reason: format!(
                        "the {what} demand {value:e} sits exactly on its limit ±{limit:e}, \
                         where the clamp has no derivative"
                    ),
                });
            } else if value.abs() > limit {
                notes.push(SmoothnessNote {
                    severity: Smoothness::Caution,
                    reason: format!(
                        "the {what} demand {value:e} is beyond its limit ±{limit:e}: the loop \
                         is saturated, so the linear model has it open"
                    ),
                });
            }
        }
        notes
    }
}

/// Declared with empty name, its states are `speed_integrator`, `current_integrator`,
/// `filtered_force` and its signals `motor_position`, `measured_position`, `position_error`,
/// `speed_demand`, `current_demand` (and `measured_force` with a force-sensor fault) in the
/// current scope; it writes `connections.voltage`.
impl Component for CascadeController {
    type Connections = ControllerConnections;
    type Handle = ControllerSignals;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        connections: ControllerConnections,
    ) -> Result<ControllerSignals, ModelError> {
        // Each integrator holds the term its loop adds to its output: the speed loop's a
        // current demand, the current loop's a voltage.
        let [speed_integrator, current_integrator, filtered_force] = STATE_NAMES;
        let states = [
            model.state::<Current>(name, speed_integrator),
            model.state::<Voltage>(name, current_integrator),
            model.state::<Force>(name, filtered_force),
        ];
        let faults = *self.faults();
        let hold = faults
            .position_frozen
            .map(|_| model.state::<Length>(name, "position_sensor_hold"));
        let signals = ControllerSignals {
            motor_position: model.signal(name, "motor_position"),
            measured_position: model.signal(name, "measured_position"),
            position_error: model.signal(name, "position_error"),
            speed_demand: model.signal(name, "speed_demand"),
            current_demand: model.signal(name, "current_demand"),
        };
        let measured_force = faults
            .force_sensor()
            .then(|| model.signal(name, "measured_force"));
        let parts = ControllerParts {
            sensor: self.parameters().position_sensor,
            travel_per_radian: self.scaling().travel_per_radian,
            connections,
            signals,
            states,
            hold,
            measured_force,
        };
        // A healthy controller's parts carry no fault checks (see [`FaultSet`]).
        if faults == ControllerFaults::default() {
            parts.declare(model, name, self, NoFaults);
        } else {
            parts.declare(model, name, self, faults);
        }
        Ok(signals)
    }
}

/// What the two controller parts share, before the fault set picks their type.
struct ControllerParts {
    sensor: PositionSensor,
    travel_per_radian: f64,
    connections: ControllerConnections,
    signals: ControllerSignals,
    states: [StateId; CascadeController::STATE_COUNT],
    hold: Option<StateId>,
    measured_force: Option<Signal<Force>>,
}

impl ControllerParts {
    fn declare<F: FaultSet>(
        self,
        model: &mut ModelBuilder,
        name: &str,
        controller: CascadeController,
        faults: F,
    ) {
        model.part(
            name,
            PositionSensing {
                sensor: self.sensor,
                travel_per_radian: self.travel_per_radian,
                connections: self.connections,
                signals: self.signals,
                faults,
                hold: self.hold,
            },
        );
        model.part(
            name,
            CascadeLoops {
                controller,
                faults,
                connections: self.connections,
                signals: self.signals,
                states: self.states,
                measured_force: self.measured_force,
            },
        );
    }
}
