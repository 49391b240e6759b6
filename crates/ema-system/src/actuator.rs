//! The reference EMA wired from its blocks into one system `dx/dt = f(t, x)`.
//!
//! One evaluation follows the causal order of the blocks (see `ema_solver::block`):
//! 1. read the kinematics of every part with inertia from its slice of the state vector;
//! 2. evaluate the parts without states: the screw's kinematic nut travel `u = r·θm`, the
//!    clearance contact `Fc(δ, δ')` with `δ = xh + u − xn`, the nut–rod and transmission
//!    spring-dampers, the anchorage, the aerodynamic load, the screw torque `TL = (l/2π)·Fc`,
//!    the friction `Tf(ωm, TL)` and the gear's motor-side torque `Tin(TL + Tf, ωm)`;
//! 3. evaluate the controller from the sensors → voltage;
//! 4. hand every part with inertia its efforts and collect the derivatives.

use crate::command::Command;
use crate::error::EmaError;
use crate::parameters::EmaParameters;
use crate::state::{STATE_COUNT, STATE_NAMES};
use ema_control::{CascadeController, ControllerMeasurements, PlantScaling};
use ema_motor::{Motor, MotorEfforts};
use ema_prsm::{ClearanceContact, Gear, RollerScrew, ScrewFriction};
use ema_solver::block::{Compliant, Inertial};
use ema_solver::ports::{Force, TranslationalMotion};
use ema_solver::system::OdeSystem;
use ema_structure::{AerodynamicLoad, Mass, SpringDamper};

/// How the screw's contact through the clearance is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactModel {
    /// The spec's dead zone with a contact that never pulls (the nonlinear model).
    Clearance,
    /// A bilateral linear spring-damper `Fc = kc·δ + cc·δ'` (clearance closed, for the linear
    /// model: the dead zone's one-sided clamp has no derivative at the closed operating point).
    Bilateral,
}

/// External inputs at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Rod-position command, m.
    pub position_command: f64,
    /// Slope of the command, m/s (used by the velocity feed-forward).
    pub command_rate: f64,
    /// External hinge force on the surface, N (added to `load.external_force`).
    pub external_force: f64,
    /// When set, the position loop is broken: this error (m) replaces `x_cmd − xm`.
    pub position_error_override: Option<f64>,
}

/// Every algebraic quantity of one evaluation: the efforts and the controller's signals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Signals {
    /// Rod-position command, m.
    pub position_command: f64,
    /// Position the controller measures (resolver or LVDT), m.
    pub measured_position: f64,
    /// Speed demand of the position loop, rad/s.
    pub speed_demand: f64,
    /// Current demand after the current limit, A.
    pub current_demand: f64,
    /// Voltage after the voltage limit, V.
    pub voltage: f64,
    /// Deflection of the screw contact δ = xh + r·θm − xn, m.
    pub contact_deflection: f64,
    /// Force through the screw contact (on the nut), N.
    pub contact_force: f64,
    /// Screw torque that the contact force demands, TL = (l/2π)·Fc, N·m.
    pub screw_torque: f64,
    /// Roller-screw friction torque, N·m.
    pub friction_torque: f64,
    /// Torque the gear demands from the motor shaft, N·m.
    pub motor_load_torque: f64,
    /// Force in the nut–rod connection, N.
    pub nut_rod_force: f64,
    /// Force in the transmission (rod → surface), N.
    pub transmission_force: f64,
    /// Aerodynamic hinge force on the surface, N.
    pub aerodynamic_force: f64,
    /// Force in the anchorage (airframe → housing), N.
    pub anchorage_force: f64,
}

impl Signals {
    /// Every signal NaN: what an evaluation on a state vector of the wrong length reports.
    pub const NAN: Self = Self {
        position_command: f64::NAN,
        measured_position: f64::NAN,
        speed_demand: f64::NAN,
        current_demand: f64::NAN,
        voltage: f64::NAN,
        contact_deflection: f64::NAN,
        contact_force: f64::NAN,
        screw_torque: f64::NAN,
        friction_torque: f64::NAN,
        motor_load_torque: f64::NAN,
        nut_rod_force: f64::NAN,
        transmission_force: f64::NAN,
        aerodynamic_force: f64::NAN,
        anchorage_force: f64::NAN,
    };
}

/// The reference EMA as one ODE system over [`StateIndex`]'s 14 states.
#[derive(Debug, Clone)]
pub struct Actuator {
    parameters: EmaParameters,
    command: Command,
    contact_model: ContactModel,
    motor: Motor,
    gear: Gear,
    screw: RollerScrew,
    friction: ScrewFriction,
    contact: ClearanceContact,
    housing: Mass,
    nut: Mass,
    rod: Mass,
    surface: Mass,
    anchorage: SpringDamper,
    nut_rod: SpringDamper,
    transmission: SpringDamper,
    aerodynamic_load: AerodynamicLoad,
    controller: CascadeController,
    /// `r = l/(2πN)`, m/rad, cached: the sensors need it at every evaluation.
    travel_per_radian: f64,
}

/// Slices of the state vector owned by each block.
const MOTOR: core::ops::Range<usize> = 0..3;
const HOUSING: core::ops::Range<usize> = 3..5;
const NUT: core::ops::Range<usize> = 5..7;
const ROD: core::ops::Range<usize> = 7..9;
const SURFACE: core::ops::Range<usize> = 9..11;
const CONTROLLER: core::ops::Range<usize> = 11..14;

impl Actuator {
    /// Builds the actuator from validated parameters, following `command`.
    pub fn new(parameters: &EmaParameters, command: Command) -> Result<Self, EmaError> {
        parameters.validate()?;
        let p = parameters;
        let motor = Motor::new(p.motor)?;
        let gear = Gear::new(&p.gear, p.prsm.sign_regularization_speed)?;
        let screw = RollerScrew::new(p.prsm.lead)?;
        let travel_per_radian = p.travel_per_motor_radian();
        let scaling = PlantScaling {
            travel_per_radian,
            force_to_current: travel_per_radian / (p.gear.efficiency * p.motor.torque_constant),
        };
        let s = &p.structure;
        Ok(Self {
            parameters: *p,
            command,
            contact_model: ContactModel::Clearance,
            motor,
            gear,
            screw,
            friction: ScrewFriction::new(&p.prsm)?,
            contact: ClearanceContact::new(&p.prsm)?,
            housing: Mass::new(
                s.housing_mass,
                "structure.housing_mass",
                &["housing_position", "housing_velocity"],
            )?,
            nut: Mass::new(
                s.nut_mass,
                "structure.nut_mass",
                &["nut_position", "nut_velocity"],
            )?,
            rod: Mass::new(
                s.rod_mass,
                "structure.rod_mass",
                &["rod_position", "rod_velocity"],
            )?,
            surface: Mass::new(
                s.surface_mass(),
                "structure.surface_inertia",
                &["surface_position", "surface_velocity"],
            )?,
            anchorage: SpringDamper::new(
                s.anchorage_stiffness,
                s.anchorage_damping,
                "structure.anchorage",
            )?,
            nut_rod: SpringDamper::new(
                s.nut_rod_stiffness,
                s.nut_rod_damping,
                "structure.nut_rod",
            )?,
            transmission: SpringDamper::new(
                s.transmission_stiffness,
                s.transmission_damping,
                "structure.transmission",
            )?,
            aerodynamic_load: AerodynamicLoad::new(s.aero_stiffness)?,
            controller: CascadeController::new(p.controller, scaling)?,
            travel_per_radian,
        })
    }

    /// The same actuator with another contact model.
    pub fn with_contact_model(mut self, contact_model: ContactModel) -> Self {
        self.contact_model = contact_model;
        self
    }

    /// The parameters it was built from.
    pub fn parameters(&self) -> &EmaParameters {
        &self.parameters
    }

    /// The command it follows.
    pub fn command(&self) -> &Command {
        &self.command
    }

    /// The initial state: everything at rest at zero.
    pub fn initial_state(&self) -> [f64; STATE_COUNT] {
        [0.0; STATE_COUNT]
    }

    /// The inputs at `time`: the command's value and slope, no extra load, the loop closed.
    #[inline]
    fn command_inputs(&self, time: f64) -> Inputs {
        let (position_command, command_rate) = self.command.value_and_rate(time);
        Inputs {
            position_command,
            command_rate,
            external_force: 0.0,
            position_error_override: None,
        }
    }

    /// Evaluates the system at `time` with the command's inputs: writes `dx/dt` and returns
    /// every algebraic signal.
    ///
    /// `state` and `derivative` must hold at least [`STATE_COUNT`] values (only the first
    /// [`STATE_COUNT`] are used); shorter slices give NaN derivatives and NaN signals (which a
    /// solver reports as a non-finite state) rather than a panic.
    pub fn evaluate(&self, time: f64, state: &[f64], derivative: &mut [f64]) -> Signals {
        self.evaluate_with(state, &self.command_inputs(time), derivative)
    }

    /// Evaluates the system with explicit inputs (the linear analysis uses this); slice
    /// lengths as for [`Actuator::evaluate`].
    pub fn evaluate_with(&self, state: &[f64], inputs: &Inputs, derivative: &mut [f64]) -> Signals {
        match (
            state.first_chunk::<STATE_COUNT>(),
            derivative.first_chunk_mut::<STATE_COUNT>(),
        ) {
            (Some(state), Some(derivative)) => self.evaluate_fixed(state, inputs, derivative),
            _ => {
                derivative.fill(f64::NAN);
                Signals::NAN
            }
        }
    }

    /// The one evaluation behind [`Actuator::evaluate_with`] and [`OdeSystem::rhs`], on the
    /// fixed-size state vector: every block's slice is then at a position known at compile
    /// time, so its bounds are checked by the compiler, not at run time.
    ///
    /// Always inlined, so that [`OdeSystem::rhs`], which discards the signals, does not build
    /// them (nor compute what only they need, such as the measured position).
    #[inline(always)]
    fn evaluate_fixed(
        &self,
        state: &[f64; STATE_COUNT],
        inputs: &Inputs,
        derivative: &mut [f64; STATE_COUNT],
    ) -> Signals {
        // 1. Kinematics of the parts with inertia.
        let motor = self.motor.ports(&state[MOTOR]);
        let housing = self.housing.ports(&state[HOUSING]);
        let nut = self.nut.ports(&state[NUT]);
        let rod = self.rod.ports(&state[ROD]);
        let surface = self.surface.ports(&state[SURFACE]);

        // 2. Parts without states. The screw's thrust bearing sits in the housing, so the
        // kinematic nut position is the housing's plus the screw's travel.
        let screw_shaft = self.gear.screw_motion(motor.shaft);
        let kinematic_nut = housing + self.screw.nut_travel(screw_shaft);
        let deflection = kinematic_nut - nut;
        let contact_force = match self.contact_model {
            ContactModel::Clearance => self.contact.effort(&deflection),
            ContactModel::Bilateral => Force(
                self.parameters.prsm.contact_stiffness * deflection.position
                    + self.parameters.prsm.contact_damping * deflection.velocity,
            ),
        };
        let nut_rod_force = self.nut_rod.effort(&(nut - rod));
        let transmission_force = self.transmission.effort(&(rod - surface));
        let anchorage_force = self
            .anchorage
            .effort(&(housing - TranslationalMotion::GROUND));
        let external_force = Force(self.parameters.load.external_force + inputs.external_force);
        let aerodynamic_force = self.aerodynamic_load.force(surface, external_force);
        let screw_torque = self.screw.torque_for_force(contact_force);
        // Friction and gear share one regularised speed sign (same ε, validated at build).
        let speed_sign = ema_prsm::regularized_sign(
            motor.shaft.speed,
            self.parameters.prsm.sign_regularization_speed,
        );
        let friction_torque =
            self.friction
                .torque_with_speed_sign(motor.shaft.speed, speed_sign, screw_torque);
        let motor_load_torque = self
            .gear
            .motor_torque_with_speed_sign(screw_torque + friction_torque, speed_sign);

        // 3. The controller, from its sensors.
        let r = self.travel_per_radian;
        let measurements = ControllerMeasurements {
            position_command: inputs.position_command,
            command_rate: inputs.command_rate,
            motor_position: r * motor.shaft.angle,
            lvdt_position: rod.position - housing.position,
            motor_speed: motor.shaft.speed,
            current: motor.current,
            transmission_force,
        };
        let speed_demand = match inputs.position_error_override {
            Some(error) => self.parameters.controller.position_gain * error,
            None => self.controller.speed_demand(&measurements),
        };
        let command = self.controller.inner_loops(
            &state[CONTROLLER],
            &measurements,
            speed_demand,
            &mut derivative[CONTROLLER],
        );

        // 4. Efforts into the parts with inertia.
        self.motor.derivatives(
            &state[MOTOR],
            &MotorEfforts {
                voltage: command.voltage,
                load_torque: motor_load_torque,
            },
            &mut derivative[MOTOR],
        );
        self.housing.derivatives(
            &state[HOUSING],
            &(-anchorage_force - contact_force),
            &mut derivative[HOUSING],
        );
        self.nut.derivatives(
            &state[NUT],
            &(contact_force - nut_rod_force),
            &mut derivative[NUT],
        );
        self.rod.derivatives(
            &state[ROD],
            &(nut_rod_force - transmission_force),
            &mut derivative[ROD],
        );
        self.surface.derivatives(
            &state[SURFACE],
            &(transmission_force - aerodynamic_force),
            &mut derivative[SURFACE],
        );

        Signals {
            position_command: inputs.position_command,
            measured_position: self.controller.measured_position(&measurements),
            speed_demand,
            current_demand: command.current_demand.value(),
            voltage: command.voltage.value(),
            contact_deflection: deflection.position,
            contact_force: contact_force.value(),
            screw_torque: screw_torque.value(),
            friction_torque: friction_torque.value(),
            motor_load_torque: motor_load_torque.value(),
            nut_rod_force: nut_rod_force.value(),
            transmission_force: transmission_force.value(),
            aerodynamic_force: aerodynamic_force.value(),
            anchorage_force: anchorage_force.value(),
        }
    }

    /// The algebraic signals at `time` and `state` (one extra evaluation).
    pub fn signals(&self, time: f64, state: &[f64]) -> Signals {
        let mut scratch = [0.0; STATE_COUNT];
        self.evaluate(time, state, &mut scratch)
    }
}

impl OdeSystem for Actuator {
    fn dimension(&self) -> usize {
        STATE_COUNT
    }

    fn state_names(&self) -> &[&'static str] {
        &STATE_NAMES
    }

    /// Writes `f(t, x)` without building the [`Signals`] (slice lengths as for
    /// [`Actuator::evaluate`]).
    #[inline]
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]) {
        let inputs = self.command_inputs(time);
        match (
            state.first_chunk::<STATE_COUNT>(),
            derivative.first_chunk_mut::<STATE_COUNT>(),
        ) {
            (Some(state), Some(derivative)) => {
                // The signals are dead here: once inlined, none of them is computed.
                let _ = self.evaluate_fixed(state, &inputs, derivative);
            }
            _ => derivative.fill(f64::NAN),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// `rhs` (which skips the signals) and `evaluate` write the same derivatives, to the bit.
    #[test]
    fn rhs_is_evaluate_without_the_signals() {
        let actuator = actuator();
        let mut state = [0.0; STATE_COUNT];
        for k in 0..50 {
            for (i, x) in state.iter_mut().enumerate() {
                // Deterministic spread over signs and scales (positions ~mm, speeds ~100 rad/s).
                let phase = (k * STATE_COUNT + i) as f64;
                *x = (phase * 0.7).sin() * [30.0, 50.0, 300.0, 1e-4, 1e-2][i % 5];
            }
            let time = 0.004 * k as f64;
            let mut from_rhs = [f64::NAN; STATE_COUNT];
            let mut from_evaluate = [f64::NAN; STATE_COUNT];
            actuator.rhs(time, &state, &mut from_rhs);
            let _ = actuator.evaluate(time, &state, &mut from_evaluate);
            for (a, b) in from_rhs.iter().zip(&from_evaluate) {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{from_rhs:?} vs {from_evaluate:?}"
                );
            }
        }
    }

    #[test]
    fn short_slices_give_nan_not_a_panic() {
        let actuator = actuator();
        let state = [0.0; STATE_COUNT];
        let mut short = [0.0; 5];
        actuator.rhs(0.2, &state[..13], &mut short);
        assert!(short.iter().all(|d| d.is_nan()));
        let mut derivative = [0.0; STATE_COUNT];
        let signals = actuator.evaluate(0.2, &state[..3], &mut derivative);
        assert!(derivative.iter().all(|d| d.is_nan()));
        assert!(signals.voltage.is_nan() && signals.measured_position.is_nan());
        // A longer vector uses its first STATE_COUNT values, as the slicing did before.
        let mut long = [f64::NAN; STATE_COUNT + 2];
        actuator.rhs(0.2, &[0.0; STATE_COUNT + 2], &mut long);
        assert!(long[..STATE_COUNT].iter().all(|d| d.is_finite()));
        assert!(long[STATE_COUNT..].iter().all(|d| d.is_nan()));
    }
}
