//! One drive chain of an EMA as a composite: motor, cascade controller, gear, roller screw with
//! friction and clearance, housing on its anchorage, nut, nut–rod connection, rod, and the
//! transmission to a surface.
//!
//! Declared with [`ema_solver::model::ModelBuilder::add`] under a scope, it is one call:
//!
//! ```
//! use ema_solver::model::ModelBuilder;
//! use ema_system::{DriveChain, EmaParameters, chain::ChainConnections};
//!
//! let mut model = ModelBuilder::new();
//! let position_command = model.input("position_command");
//! let command_rate = model.input("command_rate");
//! let chain = model.scoped("left", |m| {
//!     m.add("", DriveChain::new(&EmaParameters::default()),
//!         ChainConnections { position_command, command_rate, surface: None })
//! })?;
//! let model = model.build()?;
//! assert_eq!(model.state_names()[0], "left.motor_current");
//! assert!(model.quantity("left.transmission_force").is_ok());
//! # let _ = chain;
//! # Ok::<(), ema_solver::model::ModelError>(())
//! ```
//!
//! The states come in the order motor (current, angle, speed), housing, nut, rod, the surface
//! (when the chain owns it), then the controller's three: the reference EMA's order.

use crate::faults::{FaultKind, FaultSchedule};
use crate::parameters::EmaParameters;
use ema_control::{
    CascadeController, ControllerConnections, ControllerFaults, ControllerSignals, PlantScaling,
};
use ema_motor::{
    Motor, MotorHandle, WindingCondition, WindingConnections, WindingHandle, WindingSignals,
};
use ema_prsm::{
    ClearanceContact, DriveConnections, DriveSignals, Gear, JamConnections, JamHandle, JamStop,
    RollerScrew, ScrewDrive, ScrewFriction,
};
use ema_solver::model::{
    Component, Input, Length, ModelBuilder, ModelError, Signal, TranslationalNode, Velocity,
};
use ema_solver::ports::{Force, Voltage};
use ema_structure::{Mass, SpringDamper};

/// A drive chain built from a parameter set (the sections `motor`, `controller`, `gear`,
/// `prsm` and `structure`); `direct_drive` drops the gear.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveChain {
    parameters: EmaParameters,
    direct_drive: bool,
    faults: FaultSchedule,
}

impl DriveChain {
    /// A geared chain of `parameters`.
    pub fn new(parameters: &EmaParameters) -> Self {
        Self {
            parameters: *parameters,
            direct_drive: false,
            faults: FaultSchedule::none(),
        }
    }

    /// The same chain with the parts and inputs of `faults` (see [`crate::faults`]).
    pub fn with_faults(mut self, faults: FaultSchedule) -> Self {
        self.faults = faults;
        self
    }

    /// The same chain with the motor on the screw and no gear (the `gear` section unused).
    pub fn direct_drive(mut self) -> Self {
        self.direct_drive = true;
        self
    }

    /// Nut travel per radian of motor angle, m/rad.
    pub fn travel_per_motor_radian(&self) -> f64 {
        let ratio = if self.direct_drive {
            1.0
        } else {
            self.parameters.gear.ratio
        };
        ema_prsm::travel_per_motor_radian(self.parameters.prsm.lead, ratio)
    }
}

/// What a chain attaches to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainConnections {
    /// The rod-position command input, m.
    pub position_command: Input<Length>,
    /// Its slope, m/s.
    pub command_rate: Input<Velocity>,
    /// The surface the transmission drives; `None`: the chain declares its own (mass
    /// `structure.surface_inertia / structure.surface_arm²`, named `surface`).
    pub surface: Option<TranslationalNode>,
}

/// What a chain gives back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainHandle {
    /// The motor's rotor and current.
    pub motor: MotorHandle,
    /// The housing, nut, rod and surface nodes.
    pub housing: TranslationalNode,
    /// See `housing`.
    pub nut: TranslationalNode,
    /// See `housing`.
    pub rod: TranslationalNode,
    /// See `housing`.
    pub surface: TranslationalNode,
    /// The drive's signals (contact force, torques).
    pub drive: DriveSignals,
    /// The controller's signals.
    pub controller: ControllerSignals,
    /// The motor voltage.
    pub voltage: Signal<Voltage>,
    /// Forces in the anchorage, the nut–rod connection and the transmission, N.
    pub anchorage_force: Signal<Force>,
    /// See `anchorage_force`.
    pub nut_rod_force: Signal<Force>,
    /// See `anchorage_force`.
    pub transmission_force: Signal<Force>,
    /// The winding's condition (hot resistance, phase loss), when the run models it.
    pub winding: Option<WindingHandle>,
    /// The jam's stop, when the run has a jam.
    pub jam: Option<JamHandle>,
    /// The inputs the chain's faults act through (none without faults).
    pub fault_inputs: ChainFaultInputs,
}

/// The inputs through which a chain's faults act, each declared only when the chain has that
/// fault: the driver sets them from time ([`crate::stimulus::ModelInputs`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChainFaultInputs {
    /// The controller's: its sensors' offsets and freezes, the factors on its limits.
    pub controller: ControllerFaults,
    /// The jam's activation, 0 or 1.
    pub jam: Option<Input<ema_prsm::jam::Activation>>,
    /// The lost phase's activation, 0 or 1.
    pub phase_loss: Option<Input<ema_motor::thermal::Ratio>>,
}

impl Component for DriveChain {
    type Connections = ChainConnections;
    type Handle = ChainHandle;

    fn declare(
        self,
        m: &mut ModelBuilder,
        name: &str,
        connections: ChainConnections,
    ) -> Result<ChainHandle, ModelError> {
        let p = &self.parameters;
        p.validate().map_err(|e| match e {
            crate::EmaError::Parameter(p) => ModelError::Parameter(p),
            other => ModelError::InvalidDeclaration {
                what: format!("the drive chain `{name}`"),
                reason: other.to_string(),
            },
        })?;
        let s = &p.structure;
        let prefixed = |local: &str| {
            if name.is_empty() {
                local.to_owned()
            } else {
                format!("{name}_{local}")
            }
        };
        let gear = if self.direct_drive {
            None
        } else {
            Some(Gear::new(&p.gear, p.prsm.sign_regularization_speed)?)
        };
        let drive = ScrewDrive::new(
            gear,
            RollerScrew::new(p.prsm.lead)?,
            ScrewFriction::new(&p.prsm)?,
            ClearanceContact::new(&p.prsm)?,
            p.prsm.sign_regularization_speed,
        )?;
        let efficiency = if self.direct_drive {
            1.0
        } else {
            p.gear.efficiency
        };
        let travel_per_radian = drive.travel_per_motor_radian();
        let scaling = PlantScaling {
            travel_per_radian,
            force_to_current: travel_per_radian / (efficiency * p.motor.torque_constant),
        };
        let faults = &self.faults;
        if let Some(gust) = faults.find("gust") {
            return Err(ModelError::InvalidDeclaration {
                what: format!("the fault `{}` on a drive chain", gust.label()),
                reason: "a gust loads a surface's external force, not a drive chain: give it \
                         no target, or the scope of the external-force input it acts on"
                    .into(),
            });
        }
        let controller_faults = ControllerFaults {
            position_offset: faults
                .has_position_offset()
                .then(|| m.input("position_sensor_offset")),
            position_frozen: faults
                .find("position_sensor.frozen")
                .map(|_| m.input("position_sensor_frozen")),
            force_offset: faults
                .find("force_sensor.bias")
                .map(|_| m.input("force_sensor_offset")),
            force_frozen: faults
                .find("force_sensor.frozen")
                .map(|_| (m.input("force_sensor_frozen"), m.input("force_sensor_held"))),
            current_limit_factor: faults
                .find("current_limit.derating")
                .map(|_| m.input("current_limit_factor")),
            voltage_limit_factor: faults
                .find("bus_voltage.sag")
                .map(|_| m.input("voltage_limit_factor")),
        };
        let controller =
            CascadeController::new(p.controller, scaling)?.with_faults(controller_faults);

        let voltage = m.signal(name, "voltage");
        let phase_loss = faults.find("winding.phase_loss").is_some();
        let winding_signals = (p.thermal.enabled || phase_loss)
            .then(|| WindingSignals::declare(m, &prefixed("winding")));
        let mut motor_block = Motor::new(p.motor)?;
        if let Some(signals) = winding_signals {
            motor_block = motor_block.with_winding_signals(signals);
        }
        let motor = m.add(&prefixed("motor"), motor_block, voltage)?;
        let mass = |kg: f64, key: &'static str| Mass::of_parameter(kg, key);
        let housing = m.add(
            &prefixed("housing"),
            mass(s.housing_mass, "structure.housing_mass")?,
            (),
        )?;
        let nut = m.add(
            &prefixed("nut"),
            mass(s.nut_mass, "structure.nut_mass")?,
            (),
        )?;
        let rod = m.add(
            &prefixed("rod"),
            mass(s.rod_mass, "structure.rod_mass")?,
            (),
        )?;
        let surface = match connections.surface {
            Some(surface) => surface,
            None => m.add(
                &prefixed("surface"),
                // Derived (inertia / arm²): not a parameter to differentiate by.
                Mass::new(s.surface_mass(), "structure.surface_inertia")?,
                (),
            )?,
        };
        let spring = |k: f64, c: f64, key: &'static str| SpringDamper::of_parameters(k, c, key);
        let anchorage_force = m.add(
            &prefixed("anchorage"),
            spring(
                s.anchorage_stiffness,
                s.anchorage_damping,
                "structure.anchorage",
            )?,
            (housing, TranslationalNode::GROUND),
        )?;
        let drive = m.add(
            name,
            drive,
            DriveConnections {
                rotor: motor.rotor,
                housing,
                nut,
            },
        )?;
        let nut_rod_force = m.add(
            &prefixed("nut_rod"),
            spring(s.nut_rod_stiffness, s.nut_rod_damping, "structure.nut_rod")?,
            (nut, rod),
        )?;
        let transmission_force = m.add(
            &prefixed("transmission"),
            spring(
                s.transmission_stiffness,
                s.transmission_damping,
                "structure.transmission",
            )?,
            (rod, surface),
        )?;
        let controller = m.add(
            name,
            controller,
            ControllerConnections {
                position_command: connections.position_command,
                command_rate: connections.command_rate,
                rotor: motor.rotor,
                current: motor.current,
                rod,
                housing,
                transmission_force,
                voltage,
            },
        )?;
        let phase_loss = phase_loss.then(|| m.input("winding_phase_loss"));
        let winding = match winding_signals {
            Some(signals) => Some(m.add(
                &prefixed("winding"),
                WindingCondition::new(&p.motor, &p.thermal)?,
                WindingConnections {
                    signals,
                    current: motor.current,
                    thermal: p.thermal.enabled,
                    phase_loss,
                },
            )?),
            None => None,
        };
        let mut jam_activation = None;
        let jam = match faults.find("jam").map(|f| &f.kind) {
            Some(&FaultKind::Jam { stiffness, damping }) => {
                let activation = m.input("jam_activation");
                jam_activation = Some(activation);
                let stop = JamStop::new(
                    stiffness.unwrap_or(p.prsm.contact_stiffness),
                    damping.unwrap_or(p.prsm.contact_damping),
                )?;
                Some(m.add(&prefixed("jam"), stop, JamConnections { nut, activation })?)
            }
            _ => None,
        };
        let fault_inputs = ChainFaultInputs {
            controller: controller_faults,
            jam: jam_activation,
            phase_loss,
        };
        Ok(ChainHandle {
            fault_inputs,
            motor,
            housing,
            nut,
            rod,
            surface,
            drive,
            controller,
            voltage,
            anchorage_force,
            nut_rod_force,
            transmission_force,
            winding,
            jam,
        })
    }
}
