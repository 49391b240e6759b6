//! The aerodynamic hinge load on the control surface, referred to the rod travel.

use ema_solver::ParameterError;
use ema_solver::model::{
    Component, Energy, EnergyStore, Frame, Input, ModelBuilder, ModelError, Parameter,
    ParameterVisitor, Part, PowerTerm, Role, Signal, TranslationalNode,
};
use ema_solver::model::{Handles, SlotVisitor};
use ema_solver::params::check_non_negative;
use ema_solver::ports::{Force, TranslationalMotion};
use ema_solver::scalar::Scalar;

/// The hinge load `Faero = k_aero·xs + F_ext` (N) that resists the surface's travel: it acts
/// on the surface as `−Faero` (`ms·vs' = Ft − Faero`). A positive `F_ext` resists extension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AerodynamicLoad {
    stiffness: Parameter,
    /// Whether the stiffness is `structure.aero_stiffness` of a parameter set as it stands.
    is_parameter: bool,
}

impl AerodynamicLoad {
    /// A load of aerodynamic stiffness `stiffness` N/m (≥ 0, checked as
    /// `structure.aero_stiffness`). Its number is its own (half a surface's share is
    /// derived), not a parameter to differentiate by (see [`AerodynamicLoad::of_parameter`]).
    pub fn new(stiffness: f64) -> Result<Self, ParameterError> {
        check_non_negative("structure.aero_stiffness", stiffness, "N/m")?;
        Ok(Self {
            stiffness: stiffness.into(),
            is_parameter: false,
        })
    }

    /// As [`AerodynamicLoad::new`], for the stiffness read straight from the parameter set's
    /// `structure.aero_stiffness`: its part shows it as a parameter
    /// ([`ema_solver::model::Part::visit_parameters`]).
    pub fn of_parameter(stiffness: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            is_parameter: true,
            ..Self::new(stiffness)?
        })
    }

    /// Aerodynamic stiffness k_aero, N/m.
    pub fn stiffness(&self) -> f64 {
        self.stiffness.value()
    }

    /// `Faero = k_aero·xs + F_ext`: the load resisting the surface at `surface.position`.
    #[inline(always)]
    pub fn force<S: Scalar>(
        &self,
        surface: TranslationalMotion<S>,
        external_force: Force<S>,
    ) -> Force<S> {
        Force(surface.position * self.stiffness.at::<S>()) + external_force
    }

    /// Energy stored in the aerodynamic spring, `½·k_aero·xs²`, J.
    pub fn strain_energy(&self, surface_position: f64) -> f64 {
        0.5 * self.stiffness.value() * surface_position * surface_position
    }
}

/// What an [`AerodynamicLoad`] attaches to in a model: the surface's node, an external-force
/// input, and a constant external force (N) added to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AerodynamicConnections {
    /// The surface's node (travel at the arm).
    pub surface: TranslationalNode,
    /// The external hinge force input, N.
    pub external_force: Input<Force>,
    /// A constant external force added to the input, N (the parameter `load.external_force`).
    pub constant_external_force: f64,
}

/// An [`AerodynamicLoad`] on a surface of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct AerodynamicPart {
    load: AerodynamicLoad,
    connections: AerodynamicConnections,
    force: Signal<Force>,
}

impl Handles for AerodynamicPart {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self.connections, visitor; surface, external_force);
        ema_solver::visit_fields!(self, visitor; force);
    }
}

impl Part for AerodynamicPart {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_written(&self) -> Vec<usize> {
        vec![self.force.index()]
    }

    // The load reaches the surface as a force; the signal is for observers.
    fn observer_signals(&self) -> Vec<usize> {
        vec![self.force.index()]
    }

    // Always: a compiled model's evaluation is one function only if every part inlines.
    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let c = &self.connections;
        let external = Force(frame.input(c.external_force) + c.constant_external_force);
        let force = self.load.force(frame.motion(c.surface), external);
        frame.apply_force(c.surface, -force);
        frame.set_observer_signal(self.force, force.value());
    }

    fn energy(&self) -> Vec<Energy> {
        match self.connections.surface.position_state() {
            Some(position) => vec![Energy {
                name: "",
                store: EnergyStore::Strain {
                    stiffness: self.load.stiffness.value(),
                    deflection: vec![(position, 1.0)],
                },
            }],
            None => Vec::new(),
        }
    }

    /// The work the external hinge force does on the surface (the aerodynamic stiffness is a
    /// store: its strain energy).
    fn power_terms(&self) -> Vec<PowerTerm> {
        vec![PowerTerm::supplied("external_force")]
    }

    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        if self.load.is_parameter {
            visit("structure.aero_stiffness", &mut self.load.stiffness);
        }
    }

    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        let c = &self.connections;
        let external = frame.input(c.external_force) + c.constant_external_force;
        if let Some(slot) = powers.first_mut() {
            // The load resists the surface with −F_ext: its work is −F_ext·vs.
            *slot = -external * frame.motion(c.surface).velocity;
        }
    }
}

/// Declared on a surface; gives the hinge force `{name}_force` (N).
impl Component for AerodynamicLoad {
    type Connections = AerodynamicConnections;
    type Handle = Signal<Force>;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        connections: AerodynamicConnections,
    ) -> Result<Signal<Force>, ModelError> {
        let force = model.signal(name, "force");
        model.part(
            name,
            AerodynamicPart {
                load: self,
                connections,
                force,
            },
        );
        Ok(force)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_is_stiffness_times_travel_plus_external_force() {
        let load = AerodynamicLoad::new(1e5).unwrap();
        let surface = TranslationalMotion {
            position: 2e-3,
            velocity: 5.0,
        };
        assert_eq!(load.force(surface, Force(-50.0)).value(), 150.0);
        assert_eq!(load.force(surface, Force(0.0)).value(), 200.0);
        assert_eq!(
            load.force(TranslationalMotion::GROUND, Force::ZERO).value(),
            0.0
        );
        assert_eq!(load.strain_energy(2e-3), 0.2);
        assert_eq!(load.stiffness(), 1e5);
        assert_eq!(
            AerodynamicLoad::new(-1.0).unwrap_err().key,
            "structure.aero_stiffness"
        );
        assert!(AerodynamicLoad::new(0.0).is_ok());
    }
}
