//! The energy audit of a drive chain: every power term as a quadrature state, so that the
//! integrator's error control covers them, and the energy stored at any instant.
//!
//! Each loss is the power balance of the part that dissipates it, computed from the efforts
//! that part wrote in this evaluation (its own equations) and the kinematics of its flanges:
//!
//! ```text
//! drawn, regenerated  ∫ max(±V·i, 0)               electrical power at the motor terminals
//! copper              ∫ R·i²                        R hot or faulty when the winding is modelled
//! conversion          ∫ (Ke − Kt)·f·i·ωm            Ke ≠ Kt: the spec's constants are not power-conserving
//! viscous             ∫ Bm·ωm²
//! gear                ∫ Tin·ωm − (TL + Tf)·ωm/N     the motor's torque in, the screw's out
//! friction            ∫ Tf·ωm/N                     on the screw
//! contact             ∫ Fc·δ' − kc·dz(δ)·δ'         power into the contact less its strain energy's rate
//! structural damping  ∫ Σ c·Δv²                     anchorage, nut–rod, transmission
//! aerodynamic work    ∫ Faero·vs
//! jam work            ∫ F_jam·vn                    into the stop (its spring and damper)
//! stored              ½L i² + ½Jm ωm² + Σ ½m v² + ½kc dz(δ)² + Σ ½k Δx²
//! ```
//!
//! The balance `drawn − regenerated = losses + aerodynamic work + jam work + Δstored` then
//! holds pointwise: what remains after a run is integration error.
//!
//! The audit also writes the powers as signals (so they are in the trace): at the motor
//! terminals `V·i`, at the DC bus `V·i/η_d` while drawing and `V·i·η_d` while regenerating
//! (η_d the drive's efficiency), and delivered to the surface `Ft·vs`.

use crate::chain::ChainHandle;
use crate::parameters::EmaParameters;
use ema_motor::WindingHandle;
use ema_prsm::{ClearanceContact, JamHandle, dead_zone};
use ema_solver::model::{
    Component, Frame, ModelBuilder, ModelError, Part, Role, Signal, StateId, TranslationalNode,
};
use ema_solver::ports::Force;
use ema_solver::scalar::{Scalar, constant, value_of};
use ema_structure::{Mass, SpringDamper};

/// The audit's quadrature states, in declaration order.
pub const AUDIT_TERMS: [&str; 12] = [
    "drawn",
    "regenerated",
    "copper",
    "conversion",
    "viscous",
    "gear",
    "friction",
    "contact",
    "structural_damping",
    "aerodynamic_work",
    "jam_work",
    "current_squared",
];

/// The audit of one drive chain (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyAudit {
    parameters: EmaParameters,
    chain: ChainHandle,
    aero_force: Signal<Force>,
    surface_mass: f64,
    drive_efficiency: f64,
}

impl EnergyAudit {
    /// The audit of the chain `chain` of `parameters` whose surface carries the aerodynamic
    /// force `aero_force`.
    pub fn new(parameters: &EmaParameters, chain: ChainHandle, aero_force: Signal<Force>) -> Self {
        Self {
            parameters: *parameters,
            chain,
            aero_force,
            surface_mass: parameters.structure.surface_mass(),
            drive_efficiency: crate::mission::DEFAULT_DRIVE_EFFICIENCY,
        }
    }

    /// The same audit with the drive's efficiency `efficiency` (DC bus → terminals, in
    /// (0, 1]) for the bus power.
    pub fn with_drive_efficiency(mut self, efficiency: f64) -> Self {
        self.drive_efficiency = efficiency;
        self
    }

    fn springs(
        &self,
    ) -> Result<[(SpringDamper, TranslationalNode, TranslationalNode); 3], ModelError> {
        let s = &self.parameters.structure;
        let c = &self.chain;
        Ok([
            (
                SpringDamper::new(
                    s.anchorage_stiffness,
                    s.anchorage_damping,
                    "structure.anchorage",
                )?,
                c.housing,
                TranslationalNode::GROUND,
            ),
            (
                SpringDamper::new(s.nut_rod_stiffness, s.nut_rod_damping, "structure.nut_rod")?,
                c.nut,
                c.rod,
            ),
            (
                SpringDamper::new(
                    s.transmission_stiffness,
                    s.transmission_damping,
                    "structure.transmission",
                )?,
                c.rod,
                c.surface,
            ),
        ])
    }
}

/// The audit's handle: its states, by [`AUDIT_TERMS`] order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AuditHandle {
    /// The quadrature states, J (A²·s for `current_squared`).
    pub states: [StateId; 12],
}

/// The powers an [`EnergyAudit`] writes, W.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PowerSignals {
    /// `V·i` at the motor terminals (`{name}_terminal_power`).
    pub terminal: Signal<Power>,
    /// At the DC bus (`{name}_bus_power`).
    pub bus: Signal<Power>,
    /// `Ft·vs` delivered to the surface (`{name}_surface_power`).
    pub surface: Signal<Power>,
}

/// Marker: a power, W.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Power;

/// The part of an [`EnergyAudit`].
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyAuditPart {
    audit: EnergyAudit,
    powers: PowerSignals,
    springs: [(SpringDamper, TranslationalNode, TranslationalNode); 3],
    contact: ClearanceContact,
    travel_per_radian: f64,
    gear_ratio: f64,
    states: [StateId; 12],
}

impl EnergyAuditPart {
    fn winding(&self) -> Option<&WindingHandle> {
        self.audit.chain.winding.as_ref()
    }

    fn jam(&self) -> Option<&JamHandle> {
        self.audit.chain.jam.as_ref()
    }

    /// The energy stored at `state` with the model's `signals`, J: magnetic, kinetic, and
    /// the strain of the contact and the springs.
    pub fn stored_energy(&self, state: &[f64]) -> f64 {
        let p = &self.audit.parameters;
        let c = &self.audit.chain;
        let read = |id: Option<StateId>| {
            id.map_or(0.0, |s| state.get(s.index()).copied().unwrap_or(f64::NAN))
        };
        let current = read(Some(c.motor.current));
        let speed = read(Some(c.motor.rotor.speed_state()));
        let angle = read(Some(c.motor.rotor.angle_state()));
        let position = |n: TranslationalNode| read(n.position_state());
        let velocity = |n: TranslationalNode| read(n.velocity_state());
        let mut stored = 0.5 * p.motor.inductance * current * current
            + 0.5 * p.motor.rotor_inertia * speed * speed;
        let s = &p.structure;
        for (mass, node) in [
            (s.housing_mass, c.housing),
            (s.nut_mass, c.nut),
            (s.rod_mass, c.rod),
            (self.audit.surface_mass, c.surface),
        ] {
            stored +=
                Mass::new(mass, "structure").map_or(f64::NAN, |m| m.kinetic_energy(velocity(node)));
        }
        let deflection = position(c.housing) + self.travel_per_radian * angle - position(c.nut);
        let engaged = dead_zone(deflection, self.contact.half_gap());
        stored += 0.5 * self.contact.contact_stiffness() * engaged * engaged;
        for (spring, a, b) in &self.springs {
            stored += spring.strain_energy(position(*a) - position(*b));
        }
        stored
    }
}

impl Part for EnergyAuditPart {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_read(&self) -> Vec<usize> {
        let c = &self.audit.chain;
        let mut read = vec![
            c.voltage.index(),
            c.drive.contact_force.index(),
            c.drive.screw_torque.index(),
            c.drive.friction_torque.index(),
            c.drive.motor_load_torque.index(),
            self.audit.aero_force.index(),
            c.transmission_force.index(),
        ];
        if let Some(w) = self.winding() {
            read.extend([
                w.signals.resistance.index(),
                w.signals.constant_factor.index(),
            ]);
        }
        if let Some(j) = self.jam() {
            read.push(j.force.index());
        }
        read
    }

    fn signals_written(&self) -> Vec<usize> {
        let w = &self.powers;
        vec![w.terminal.index(), w.bus.index(), w.surface.index()]
    }

    #[inline]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let p = &self.audit.parameters;
        let c = &self.audit.chain;
        let m = &p.motor;
        let current = frame.state(c.motor.current);
        let rotor = frame.rotation(c.motor.rotor);
        let speed = rotor.speed;
        let (resistance, factor) = match self.winding() {
            Some(w) => (
                frame.signal(w.signals.resistance),
                frame.signal(w.signals.constant_factor),
            ),
            None => (constant(m.resistance), constant(1.0)),
        };
        let electrical = frame.signal(c.voltage) * current;
        let zero = constant::<S>(0.0);
        let drawn = if value_of(electrical) > 0.0 {
            electrical
        } else {
            zero
        };
        let regenerated = if value_of(electrical) < 0.0 {
            -electrical
        } else {
            zero
        };
        let copper = resistance * current * current;
        let conversion = factor * current * speed * (m.back_emf_constant - m.torque_constant);
        let viscous = speed * speed * m.viscous_friction;
        let screw_speed = speed * (1.0 / self.gear_ratio);
        let screw_demand =
            frame.signal(c.drive.screw_torque) + frame.signal(c.drive.friction_torque);
        let gear = frame.signal(c.drive.motor_load_torque) * speed - screw_demand * screw_speed;
        let friction = frame.signal(c.drive.friction_torque) * screw_speed;

        let housing = frame.motion(c.housing);
        let nut = frame.motion(c.nut);
        let deflection = housing.position + rotor.angle * self.travel_per_radian - nut.position;
        let deflection_rate = housing.velocity + speed * self.travel_per_radian - nut.velocity;
        let engaged = dead_zone(deflection, self.contact.half_gap());
        let contact = (frame.signal(c.drive.contact_force)
            - engaged * self.contact.contact_stiffness())
            * deflection_rate;
        let mut structural = zero;
        for (spring, a, b) in &self.springs {
            let relative = frame.motion(*a).velocity - frame.motion(*b).velocity;
            structural += relative * relative * spring.damping();
        }
        let aerodynamic = frame.signal(self.audit.aero_force) * frame.motion(c.surface).velocity;
        let jam = match self.jam() {
            Some(j) => frame.signal(j.force) * nut.velocity,
            None => zero,
        };
        let rates = [
            drawn,
            regenerated,
            copper,
            conversion,
            viscous,
            gear,
            friction,
            contact,
            structural,
            aerodynamic,
            jam,
            current * current,
        ];
        for (id, rate) in self.states.iter().zip(rates) {
            frame.set_derivative(*id, rate);
        }
        let efficiency = self.audit.drive_efficiency;
        let bus = drawn * (1.0 / efficiency) - regenerated * efficiency;
        let surface = frame.signal(c.transmission_force) * frame.motion(c.surface).velocity;
        frame.set_signal(self.powers.terminal, electrical);
        frame.set_signal(self.powers.bus, bus);
        frame.set_signal(self.powers.surface, surface);
    }
}

/// Declared as the states `{name}_{term}` of [`AUDIT_TERMS`].
impl Component for EnergyAudit {
    type Connections = ();
    type Handle = (AuditHandle, EnergyAuditPart);

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        _connections: (),
    ) -> Result<(AuditHandle, EnergyAuditPart), ModelError> {
        let states = AUDIT_TERMS.map(|term| model.state(name, term));
        let powers = PowerSignals {
            terminal: model.signal(name, "terminal_power"),
            bus: model.signal(name, "bus_power"),
            surface: model.signal(name, "surface_power"),
        };
        let p = &self.parameters;
        let gear_ratio = p.gear.ratio;
        let part = EnergyAuditPart {
            springs: self.springs()?,
            contact: ClearanceContact::new(&p.prsm)?,
            travel_per_radian: p.travel_per_motor_radian(),
            gear_ratio,
            states,
            powers,
            audit: self,
        };
        model.part(name, part.clone());
        Ok((AuditHandle { states }, part))
    }
}
