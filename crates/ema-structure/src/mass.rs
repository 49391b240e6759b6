//! A rigid translating mass: the owner of a translational node, `m·dv/dt = ΣF`.

use ema_solver::ParameterError;
use ema_solver::model::{
    Component, Energy, EnergyStore, Frame, ModelBuilder, ModelError, Parameter, ParameterVisitor,
    Part, Role, TranslationalNode,
};
use ema_solver::model::{Handles, SlotVisitor};
use ema_solver::params::check_positive;
use ema_solver::ports::Force;
use ema_solver::scalar::Scalar;

/// A point mass on the actuator axis: `dx/dt = v`, `dv/dt = F/m` with F the net force on it (N).
///
/// Declared in a model, it owns a translational node (states `{name}_position` in m and
/// `{name}_velocity` in m/s) and accelerates with the sum of the forces the elements apply
/// there.
///
/// ```
/// use ema_solver::ports::Force;
/// use ema_structure::Mass;
/// let nut = Mass::new(3.0, "structure.nut_mass")?;
/// assert_eq!(nut.acceleration(Force(6.0)), 2.0);
/// # Ok::<(), ema_solver::ParameterError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mass {
    mass: Parameter,
    /// The key when the mass is read straight from a parameter set.
    parameter_key: Option<&'static str>,
}

impl Mass {
    /// A mass of `mass` kg (> 0, checked under `key`, e.g. `structure.nut_mass`). Its number
    /// is its own (a surface's `inertia / arm²` is derived), not a parameter to differentiate
    /// by (see [`Mass::of_parameter`]).
    pub fn new(mass: f64, key: &str) -> Result<Self, ParameterError> {
        check_positive(key, mass, "kg")?;
        Ok(Self {
            mass: mass.into(),
            parameter_key: None,
        })
    }

    /// As [`Mass::new`], for a mass read straight from the parameter set under `key`: its
    /// part shows it as a parameter ([`ema_solver::model::Part::visit_parameters`]).
    pub fn of_parameter(mass: f64, key: &'static str) -> Result<Self, ParameterError> {
        Ok(Self {
            parameter_key: Some(key),
            ..Self::new(mass, key)?
        })
    }

    /// The mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass.value()
    }

    /// Newton's second law: the acceleration under the net force, m/s².
    #[inline(always)]
    pub fn acceleration<S: Scalar>(&self, net_force: Force<S>) -> S {
        self.mass.divide(net_force.value())
    }

    /// Kinetic energy `½·m·v²` at velocity `v` (m/s), J.
    pub fn kinetic_energy(&self, velocity: f64) -> f64 {
        0.5 * self.mass.value() * velocity * velocity
    }
}

/// A [`Mass`] on its node in a model.
#[derive(Debug, Clone, PartialEq)]
pub struct MassPart {
    mass: Mass,
    node: TranslationalNode,
    velocity: ema_solver::model::StateId,
}

impl Handles for MassPart {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor; node, velocity);
    }
}

impl Part for MassPart {
    fn role(&self) -> Role {
        Role::Body
    }

    // Always: a compiled model's evaluation is one function only if every part inlines.
    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let velocity = frame.motion(self.node).velocity;
        let acceleration = self.mass.acceleration(frame.net_force(self.node));
        frame.set_translational_rates(self.node, velocity, acceleration);
    }

    fn energy(&self) -> Vec<Energy> {
        vec![Energy {
            name: "",
            store: EnergyStore::Kinetic {
                inertia: self.mass.mass(),
                velocity: self.velocity,
            },
        }]
    }

    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        if let Some(key) = self.mass.parameter_key {
            visit(key, &mut self.mass.mass);
        }
    }
}

impl Component for Mass {
    type Connections = ();
    type Handle = TranslationalNode;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        _connections: (),
    ) -> Result<TranslationalNode, ModelError> {
        let node = model.translational_node(name);
        // A node past the model's capacity is the ground's slot: the model is too large.
        let (Some(_), Some(velocity)) = (node.position_state(), node.velocity_state()) else {
            return Err(ModelError::TooLarge {
                what: "states",
                count: model.state_count(),
                capacity: ema_solver::model::MAX_STATES,
            });
        };
        model.part(
            name,
            MassPart {
                mass: self,
                node,
                velocity,
            },
        );
        Ok(node)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_mass_names_the_key() {
        for bad in [0.0, -3.0, f64::NAN] {
            let err = Mass::new(bad, "structure.rod_mass").unwrap_err();
            assert_eq!(err.key, "structure.rod_mass");
        }
    }

    #[test]
    fn a_mass_beyond_the_models_capacity_says_the_model_is_too_large() {
        let mut model = ModelBuilder::new();
        for i in 0..ema_solver::model::MAX_STATES {
            model.state::<ema_solver::model::Length>("filler", &format!("s{i}"));
        }
        let error = model
            .add("rod", Mass::new(5.0, "structure.rod_mass").unwrap(), ())
            .unwrap_err();
        assert_eq!(
            error,
            ModelError::TooLarge {
                what: "states",
                count: ema_solver::model::MAX_STATES + 2,
                capacity: ema_solver::model::MAX_STATES,
            }
        );
    }

    #[test]
    fn newton_second_law_and_energy() {
        let m = Mass::new(2.0, "m").unwrap();
        assert_eq!(m.acceleration(Force(-5.0)), -2.5);
        assert_eq!(m.kinetic_energy(-2.0), 4.0);
    }

    #[test]
    fn a_declared_mass_owns_its_node_and_its_kinetic_energy() {
        let mut model = ModelBuilder::new();
        let node = model
            .add("rod", Mass::new(5.0, "structure.rod_mass").unwrap(), ())
            .unwrap();
        let model = model.build().unwrap();
        assert_eq!(model.state_names(), ["rod_position", "rod_velocity"]);
        assert_eq!(node.velocity_state().map(|s| s.index()), Some(1));
        let mut derivative = [f64::NAN; 2];
        model.derivatives(&[0.3, -0.7], &[], &mut derivative);
        // No force acts: the mass coasts.
        assert_eq!(derivative, [-0.7, 0.0]);
        let stores = model.energy_stores();
        assert_eq!(stores.len(), 1);
        assert_eq!(stores[0].0, "rod");
    }
}
