//! The roller-screw drive as one part of a model: gear (optional), screw, friction and the
//! clearance contact between the rotor, the housing that carries the thrust bearing, and the
//! nut.
//!
//! Kinematics flow forward, efforts back, through the massless gear and screw:
//!
//! ```text
//! θsc = θm / N,  u = (l/2π)·θsc                 kinematic nut = housing + u
//! δ   = kinematic nut − nut                     Fc = contact(δ, δ')   (+Fc on the nut, −Fc on the housing)
//! TL  = (l/2π)·Fc,  Tf = friction(ωm, TL),      Tin = gear(TL + Tf, ωm)   (−Tin on the rotor)
//! ```
//!
//! Without a gear (a direct drive) the screw turns with the rotor and `Tin = TL + Tf`.
//! Friction and gear share one regularised speed sign `tanh(ωm/ε)`.

use crate::contact::ClearanceContact;
use crate::friction::ScrewFriction;
use crate::gear::Gear;
use crate::screw::RollerScrew;
use crate::sign::regularised_sign;
use ema_solver::model::{
    Component, Energy, EnergyStore, Frame, ModelBuilder, ModelError, ParameterVisitor, Part,
    PowerTerm, Role, RotationalNode, Signal, Simplification, Simplifications, Smoothness,
    SmoothnessNote, TranslationalNode,
};
use ema_solver::model::{Handles, SlotVisitor};
use ema_solver::ports::{Force, Torque};
use ema_solver::scalar::Scalar;
use ema_solver::{ParameterError, params::check_positive};

/// The drive's contact made a bilateral spring-damper, the clearance closed
/// ([`ContactModel::Bilateral`]): the dead zone's one-sided clamp has no derivative at the
/// closed rest point.
pub const CLEARANCE_CLOSED: Simplification = Simplification::new("clearance_closed");
/// The drive's gear made ideal (efficiency 1, [`Gear::ideal`]): the four-quadrant blend
/// switches at zero power.
pub const IDEAL_GEAR: Simplification = Simplification::new("ideal_gear");
/// The screw's dry friction removed (Coulomb, Stribeck, load-dependent:
/// [`ScrewFriction::frictionless`]): its slope at rest is an artefact of the regularisation.
pub const REMOVE_FRICTION: Simplification = Simplification::new("remove_friction");

/// How the screw's contact through the clearance is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactModel {
    /// The spec's dead zone with a contact that never pulls (the nonlinear model).
    Clearance,
    /// A bilateral linear spring-damper `Fc = kc·δ + cc·δ'`: the clearance closed (the linear
    /// model's: the dead zone's clamp has no derivative at the closed rest point).
    Bilateral,
}

/// The drive's blocks, before they are connected.
#[derive(Debug, Clone, PartialEq)]
pub struct ScrewDrive {
    // Whether there is a gear is a flag beside it, not an `Option`: a pinned evaluation
    // (`PinnedSlots`) fixes the flag from its table like a handle, so the reference drive's
    // code has no branch on it. A direct drive holds the unit gear here, never evaluated.
    gear: Gear,
    geared: bool,
    screw: RollerScrew,
    friction: ScrewFriction,
    contact: ClearanceContact,
    contact_model: ContactModel,
    sign_regularization_speed: f64,
}

impl ScrewDrive {
    /// A drive of these blocks; `gear` is `None` for a direct drive. `sign_regularization_speed`
    /// (rad/s of motor speed, > 0) is the ε of friction and gear.
    pub fn new(
        gear: Option<Gear>,
        screw: RollerScrew,
        friction: ScrewFriction,
        contact: ClearanceContact,
        sign_regularization_speed: f64,
    ) -> Result<Self, ParameterError> {
        check_positive(
            "prsm.sign_regularization_speed",
            sign_regularization_speed,
            "rad/s",
        )?;
        Ok(Self {
            geared: gear.is_some(),
            gear: gear.unwrap_or(Gear::unit(sign_regularization_speed)),
            screw,
            friction,
            contact,
            contact_model: ContactModel::Clearance,
            sign_regularization_speed,
        })
    }

    /// Nut travel per radian of motor angle `r = l/(2π·N)` (N = 1 without a gear), m/rad.
    pub fn travel_per_motor_radian(&self) -> f64 {
        let ratio = self.gear().map_or(1.0, Gear::ratio);
        crate::screw::travel_per_motor_radian(self.screw.lead(), ratio)
    }

    /// The gear, if any.
    pub fn gear(&self) -> Option<&Gear> {
        self.geared.then_some(&self.gear)
    }

    /// The contact model in use.
    pub fn contact_model(&self) -> ContactModel {
        self.contact_model
    }

    /// The same drive with another contact model.
    pub fn with_contact_model(mut self, contact_model: ContactModel) -> Self {
        self.contact_model = contact_model;
        self
    }
}

/// What the drive connects: the rotor, the housing that carries the thrust bearing, the nut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DriveConnections {
    /// The motor's rotor.
    pub rotor: RotationalNode,
    /// The housing.
    pub housing: TranslationalNode,
    /// The nut.
    pub nut: TranslationalNode,
}

/// The drive's signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DriveSignals {
    /// Contact deflection δ = xh + r·θm − xn, m.
    pub contact_deflection: Signal<ema_solver::model::Length>,
    /// Contact force on the nut Fc, N.
    pub contact_force: Signal<Force>,
    /// Screw torque TL = (l/2π)·Fc, N·m.
    pub screw_torque: Signal<Torque>,
    /// Friction torque Tf, N·m.
    pub friction_torque: Signal<Torque>,
    /// Torque demanded from the rotor Tin, N·m.
    pub motor_load_torque: Signal<Torque>,
}

/// A [`ScrewDrive`] in a model.
#[derive(Debug, Clone, PartialEq)]
pub struct ScrewDrivePart {
    drive: ScrewDrive,
    connections: DriveConnections,
    signals: DriveSignals,
}

impl ScrewDrivePart {
    fn signal_indices(&self) -> Vec<usize> {
        let s = &self.signals;
        vec![
            s.contact_deflection.index(),
            s.contact_force.index(),
            s.screw_torque.index(),
            s.friction_torque.index(),
            s.motor_load_torque.index(),
        ]
    }
}

impl Handles for ScrewDrivePart {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self.drive, visitor; geared);
        ema_solver::visit_fields!(self.connections, visitor; rotor, housing, nut);
        ema_solver::visit_fields!(self.signals, visitor;
            contact_deflection, contact_force, screw_torque, friction_torque, motor_load_torque);
    }
}

impl Part for ScrewDrivePart {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_written(&self) -> Vec<usize> {
        self.signal_indices()
    }

    // The drive's efforts reach the nodes as forces and torques; its signals are for observers.
    fn observer_signals(&self) -> Vec<usize> {
        self.signal_indices()
    }

    // Always: a compiled model's evaluation is one function only if every part inlines.
    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let d = &self.drive;
        let c = &self.connections;
        let shaft = frame.rotation(c.rotor);
        // The terms of the speed alone first: they are the two calls to the maths library,
        // and what is computed before a call and used after it is saved to memory around it.
        let speed_sign = regularised_sign(shaft.speed, d.sign_regularization_speed);
        let stribeck_decay = d.friction.stribeck_decay(shaft.speed);
        let housing = frame.motion(c.housing);
        let nut = frame.motion(c.nut);

        let screw_shaft = if d.geared {
            d.gear.screw_motion(shaft)
        } else {
            shaft
        };
        // The thrust bearing sits in the housing: the kinematic nut is the housing's position
        // plus the screw's travel.
        let kinematic_nut = housing + d.screw.nut_travel(screw_shaft);
        let deflection = kinematic_nut - nut;
        let contact_force = match d.contact_model {
            ContactModel::Clearance => d.contact.effort(deflection),
            ContactModel::Bilateral => d.contact.bilateral_effort(deflection),
        };
        let screw_torque = d.screw.torque_for_force(contact_force);
        let friction_torque =
            d.friction
                .torque_with_speed_terms(speed_sign, stribeck_decay, screw_torque);
        let screw_demand = screw_torque + friction_torque;
        let motor_load_torque = if d.geared {
            d.gear
                .motor_torque_with_speed_sign(screw_demand, speed_sign)
        } else {
            screw_demand
        };

        frame.apply_force(c.housing, -contact_force);
        frame.apply_force(c.nut, contact_force);
        frame.apply_torque(c.rotor, -motor_load_torque);

        let s = &self.signals;
        frame.set_observer_signal(s.contact_deflection, deflection.position);
        frame.set_observer_signal(s.contact_force, contact_force.value());
        frame.set_observer_signal(s.screw_torque, screw_torque.value());
        frame.set_observer_signal(s.friction_torque, friction_torque.value());
        frame.set_observer_signal(s.motor_load_torque, motor_load_torque.value());
    }

    fn energy(&self) -> Vec<Energy> {
        let c = &self.connections;
        let mut deflection = vec![(c.rotor.angle_state(), self.drive.travel_per_motor_radian())];
        deflection.extend(c.housing.position_state().map(|s| (s, 1.0)));
        deflection.extend(c.nut.position_state().map(|s| (s, -1.0)));
        vec![Energy {
            name: "contact",
            store: EnergyStore::Strain {
                stiffness: self.drive.contact.contact_stiffness(),
                deflection,
            },
        }]
    }

    // The contact's spring through the clearance; the modal participation's store above is
    // the closed contact's.
    fn stored_energy<S: Scalar>(&self, frame: &Frame<'_, S>) -> S {
        let delta = frame.signal(self.signals.contact_deflection);
        self.drive
            .contact
            .strain_energy(delta, self.drive.contact_model == ContactModel::Bilateral)
    }

    // The gear's ratio and efficiency are not among them: the controller's plant scaling is
    // derived from them at build, and a tangent would not reach it.
    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        self.drive.friction.visit_parameters(visit);
        self.drive.contact.visit_parameters(visit);
    }

    fn power_terms(&self) -> Vec<PowerTerm> {
        vec![
            PowerTerm::dissipated("gear"),
            PowerTerm::dissipated("friction"),
            PowerTerm::dissipated("contact"),
        ]
    }

    /// The gear's loss `Tin·ωm − (TL + Tf)·ωsc`, the friction's `Tf·ωsc` and the contact's,
    /// from the torques and the force this evaluation wrote.
    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        let d = &self.drive;
        let c = &self.connections;
        let s = &self.signals;
        let shaft = frame.rotation(c.rotor);
        let screw_shaft = if d.geared {
            d.gear.screw_motion(shaft)
        } else {
            shaft
        };
        let screw_torque = frame.signal(s.screw_torque);
        let friction_torque = frame.signal(s.friction_torque);
        let gear = frame.signal(s.motor_load_torque) * shaft.speed
            - (screw_torque + friction_torque) * screw_shaft.speed;
        let friction = friction_torque * screw_shaft.speed;
        let kinematic_nut = frame.motion(c.housing) + d.screw.nut_travel(screw_shaft);
        let deflection = kinematic_nut - frame.motion(c.nut);
        let contact = d.contact.dissipated_power(
            deflection,
            Force(frame.signal(s.contact_force)),
            d.contact_model == ContactModel::Bilateral,
        );
        for (slot, value) in powers.iter_mut().zip([gear, friction, contact]) {
            *slot = value;
        }
    }

    fn simplifications(&self) -> Vec<Simplification> {
        vec![CLEARANCE_CLOSED, IDEAL_GEAR, REMOVE_FRICTION]
    }

    fn simplified(&self, simplifications: &Simplifications) -> Option<Self> {
        if !self
            .simplifications()
            .into_iter()
            .any(|s| simplifications.contains(s))
        {
            return None;
        }
        let mut drive = self.drive.clone();
        if simplifications.contains(CLEARANCE_CLOSED) {
            drive.contact_model = ContactModel::Bilateral;
        }
        if simplifications.contains(IDEAL_GEAR) {
            drive.gear = drive.gear.ideal();
        }
        if simplifications.contains(REMOVE_FRICTION) {
            drive.friction = drive.friction.frictionless();
        }
        Some(Self {
            drive,
            ..self.clone()
        })
    }

    fn smoothness(&self, frame: &Frame<'_, f64>) -> Vec<SmoothnessNote> {
        let d = &self.drive;
        let mut notes = Vec::new();
        let delta = frame.signal(self.signals.contact_deflection);
        let half_gap = d.contact.half_gap();
        let edge_tolerance = 1e-9 * half_gap.max(1e-12);
        if d.contact_model == ContactModel::Clearance {
            if (delta.abs() - half_gap).abs() <= edge_tolerance {
                notes.push(SmoothnessNote {
                    severity: Smoothness::Kink,
                    reason: format!(
                        "the contact deflection {delta:e} m sits on the edge ±{half_gap:e} m of \
                         the clearance, where the contact force has no derivative; close the \
                         clearance for the linear model"
                    ),
                });
            } else if delta.abs() < half_gap {
                notes.push(SmoothnessNote {
                    severity: Smoothness::Caution,
                    reason: format!(
                        "the contact is open (|δ| = {:e} m inside the half-gap {half_gap:e} m): \
                         the motor is decoupled from the nut in the linear model",
                        delta.abs()
                    ),
                });
            }
        }
        let speed = frame.rotation(self.connections.rotor).speed;
        let band = 10.0 * d.sign_regularization_speed;
        if !d.friction.is_frictionless() && speed.abs() < band {
            notes.push(SmoothnessNote {
                severity: Smoothness::Caution,
                reason: format!(
                    "the motor speed {speed:e} rad/s is inside the friction's regularisation \
                     band (10·ε = {band:e} rad/s): the linear model sees the slope of tanh(ω/ε), \
                     an artefact of ε, as a damping"
                ),
            });
        }
        let screw_demand =
            frame.signal(self.signals.screw_torque) + frame.signal(self.signals.friction_torque);
        if let Some(gear) = d.gear()
            && gear.efficiency() < 1.0
            && screw_demand == 0.0
            && speed != 0.0
        {
            notes.push(SmoothnessNote {
                severity: Smoothness::Kink,
                reason: "the gear's screw torque is zero while the motor turns: its \
                         efficiency switches between η and 1/η there (no derivative); use the \
                         ideal gear for the linear model"
                    .into(),
            });
        }
        notes
    }
}

/// Declared between the rotor, the housing and the nut; with an empty name its signals are
/// `contact_deflection`, `contact_force`, `screw_torque`, `friction_torque`,
/// `motor_load_torque` in the current scope, and its strain energy is `contact`.
impl Component for ScrewDrive {
    type Connections = DriveConnections;
    type Handle = DriveSignals;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        connections: DriveConnections,
    ) -> Result<DriveSignals, ModelError> {
        let signals = DriveSignals {
            contact_deflection: model.signal(name, "contact_deflection"),
            contact_force: model.signal(name, "contact_force"),
            screw_torque: model.signal(name, "screw_torque"),
            friction_torque: model.signal(name, "friction_torque"),
            motor_load_torque: model.signal(name, "motor_load_torque"),
        };
        model.part(
            name,
            ScrewDrivePart {
                drive: self,
                connections,
                signals,
            },
        );
        Ok(signals)
    }
}
