//! A linear spring with a parallel viscous damper between two flanges.

use ema_solver::ParameterError;
use ema_solver::model::{
    Component, Energy, EnergyStore, Frame, ModelBuilder, ModelError, Parameter, ParameterVisitor,
    Part, PowerTerm, Role, Signal, TranslationalNode,
};
use ema_solver::model::{Handles, SlotVisitor};
use ema_solver::params::{check_non_negative, check_positive};
use ema_solver::ports::{Force, TranslationalMotion};
use ema_solver::scalar::Scalar;

/// The forces a two-flange element applies to its flanges (Newton's third law: they sum to
/// zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlangeForces<S = f64> {
    /// Force on the upstream flange, `−F`, N.
    pub upstream: Force<S>,
    /// Force on the downstream flange, `+F`, N.
    pub downstream: Force<S>,
}

/// A spring–damper `F = k·Δx + c·Δv` between an upstream and a downstream flange, with
/// `Δ = upstream − downstream` (the compression when the upstream flange is further towards
/// extension).
///
/// `F` is the compression force it transmits: it pushes the downstream flange with `+F` and
/// the upstream flange with `−F`. For the spec's chain the upstream side is the one nearer the
/// airframe: anchorage (housing, ground), nut–rod (nut, rod), transmission (rod, surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringDamper {
    stiffness: Parameter,
    damping: Parameter,
    /// The keys' prefix when both numbers are read straight from a parameter set.
    parameter_prefix: Option<&'static str>,
}

impl SpringDamper {
    /// A spring–damper of `stiffness` N/m (> 0) and `damping` N·s/m (≥ 0); errors name the key
    /// `<key_prefix>_stiffness` or `<key_prefix>_damping` (e.g. prefix `structure.anchorage`).
    /// Its numbers are its own, not parameters to differentiate by (see
    /// [`SpringDamper::of_parameters`]).
    pub fn new(stiffness: f64, damping: f64, key_prefix: &str) -> Result<Self, ParameterError> {
        check_positive(&format!("{key_prefix}_stiffness"), stiffness, "N/m")?;
        check_non_negative(&format!("{key_prefix}_damping"), damping, "N·s/m")?;
        Ok(Self {
            stiffness: stiffness.into(),
            damping: damping.into(),
            parameter_prefix: None,
        })
    }

    /// As [`SpringDamper::new`], for numbers read straight from the parameter set under the
    /// keys `<key_prefix>_stiffness` and `<key_prefix>_damping`: its part shows them as
    /// parameters ([`ema_solver::model::Part::visit_parameters`]).
    pub fn of_parameters(
        stiffness: f64,
        damping: f64,
        key_prefix: &'static str,
    ) -> Result<Self, ParameterError> {
        Ok(Self {
            parameter_prefix: Some(key_prefix),
            ..Self::new(stiffness, damping, key_prefix)?
        })
    }

    /// Stiffness k, N/m.
    pub fn stiffness(&self) -> f64 {
        self.stiffness.value()
    }

    /// Damping c, N·s/m.
    pub fn damping(&self) -> f64 {
        self.damping.value()
    }

    /// Strain energy `½·k·Δx²`, J.
    pub fn strain_energy(&self, deflection: f64) -> f64 {
        0.5 * self.stiffness.value() * deflection * deflection
    }

    /// Power dissipated by the damper, `c·Δv² ≥ 0`, W.
    #[inline]
    pub fn dissipated_power<S: Scalar>(&self, relative_velocity: S) -> S {
        relative_velocity * relative_velocity * self.damping.at::<S>()
    }

    /// The forces on both flanges: `−F` upstream and `+F` downstream.
    pub fn flange_forces<S: Scalar>(
        &self,
        upstream: TranslationalMotion<S>,
        downstream: TranslationalMotion<S>,
    ) -> FlangeForces<S> {
        let force = self.effort(upstream - downstream);
        FlangeForces {
            upstream: -force,
            downstream: force,
        }
    }

    /// The transmitted force `F = k·Δx + c·Δv` for the relative motion `Δ = upstream −
    /// downstream`, N.
    #[inline(always)]
    pub fn effort<S: Scalar>(&self, relative_motion: TranslationalMotion<S>) -> Force<S> {
        Force(
            relative_motion.position * self.stiffness.at::<S>()
                + relative_motion.velocity * self.damping.at::<S>(),
        )
    }
}

/// A [`SpringDamper`] between two nodes of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringPart {
    spring: SpringDamper,
    upstream: TranslationalNode,
    downstream: TranslationalNode,
    force: Signal<Force>,
}

impl Part for SpringPart {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_written(&self) -> Vec<usize> {
        vec![self.force.index()]
    }

    // Always: a compiled model's evaluation is one function only if every part inlines.
    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let forces = self
            .spring
            .flange_forces(frame.motion(self.upstream), frame.motion(self.downstream));
        frame.apply_force(self.upstream, forces.upstream);
        frame.apply_force(self.downstream, forces.downstream);
        frame.set_signal(self.force, forces.downstream.value());
    }

    fn energy(&self) -> Vec<Energy> {
        // The ground's position (zero) is left out of the deflection.
        let deflection = [(self.upstream, 1.0), (self.downstream, -1.0)]
            .into_iter()
            .filter_map(|(node, weight)| node.position_state().map(|s| (s, weight)))
            .collect();
        vec![Energy {
            name: "",
            store: EnergyStore::Strain {
                stiffness: self.spring.stiffness.value(),
                deflection,
            },
        }]
    }

    fn power_terms(&self) -> Vec<PowerTerm> {
        vec![PowerTerm::dissipated("damping")]
    }

    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        if let Some(prefix) = self.spring.parameter_prefix {
            visit(&format!("{prefix}_stiffness"), &mut self.spring.stiffness);
            visit(&format!("{prefix}_damping"), &mut self.spring.damping);
        }
    }

    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        let relative = frame.motion(self.upstream) - frame.motion(self.downstream);
        if let Some(slot) = powers.first_mut() {
            *slot = self.spring.dissipated_power(relative.velocity);
        }
    }
}

impl Handles for SpringPart {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor; upstream, downstream, force);
    }
}

/// Declared between `(upstream, downstream)`; gives the transmitted force `{name}_force`.
impl Component for SpringDamper {
    type Connections = (TranslationalNode, TranslationalNode);
    type Handle = Signal<Force>;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        (upstream, downstream): Self::Connections,
    ) -> Result<Signal<Force>, ModelError> {
        let force = model.signal(name, "force");
        model.part(
            name,
            SpringPart {
                spring: self,
                upstream,
                downstream,
                force,
            },
        );
        Ok(force)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn motion(position: f64, velocity: f64) -> TranslationalMotion {
        TranslationalMotion { position, velocity }
    }

    #[test]
    fn validation_names_the_prefixed_keys() {
        let err = SpringDamper::new(0.0, 1.0, "structure.anchorage").unwrap_err();
        assert_eq!(err.key, "structure.anchorage_stiffness");
        let err = SpringDamper::new(1e7, -1.0, "structure.transmission").unwrap_err();
        assert_eq!(err.key, "structure.transmission_damping");
        assert!(SpringDamper::new(1e7, 0.0, "x").is_ok());
    }

    #[test]
    fn compressed_spring_pushes_downstream_forward_and_upstream_back() {
        let spring = SpringDamper::new(1000.0, 10.0, "s").unwrap();
        // Upstream 1 mm ahead of downstream and closing at 0.1 m/s: compression.
        let forces = spring.flange_forces(motion(1e-3, 0.1), motion(0.0, 0.0));
        assert_eq!(forces.downstream.value(), 2.0); // 1000·1e-3 + 10·0.1
        assert_eq!(forces.upstream.value(), -2.0);
        // Stretched: pulls the downstream flange back.
        let forces = spring.flange_forces(motion(0.0, 0.0), motion(1e-3, 0.0));
        assert_eq!(forces.downstream.value(), -1.0);
        assert_eq!(forces.upstream.value(), 1.0);
    }

    /// A spring to the ground: its force, derivatives and strain energy are the two-flange
    /// spring's with the ground at rest, `F = k·x + c·v`, declared and compiled alike.
    #[test]
    fn a_spring_to_the_ground_has_the_ground_at_rest() {
        use crate::{Mass, MassPart};
        use ema_solver::model::Compiled;
        let mut m = ModelBuilder::new();
        let rod = m.add("rod", Mass::new(2.0, "m").unwrap(), ()).unwrap();
        let spring = SpringDamper::new(300.0, 5.0, "s").unwrap();
        m.add("anchor", spring, (rod, TranslationalNode::GROUND))
            .unwrap();
        let model = m.build().unwrap();
        let compiled = Compiled::<(SpringPart, MassPart)>::new(model.clone()).unwrap();
        let state = [0.01, -0.2];
        let force = 300.0 * 0.01 + 5.0 * -0.2;
        let (mut derivative, mut signals) = ([f64::NAN; 2], [f64::NAN; 1]);
        model.evaluate(&state, &[], &mut derivative, &mut signals);
        assert_eq!(signals, [force]);
        assert_eq!(derivative, [-0.2, -force / 2.0]);
        let (mut compiled_derivative, mut compiled_signals) = ([f64::NAN; 2], [f64::NAN; 1]);
        compiled.evaluate(&state, &[], &mut compiled_derivative, &mut compiled_signals);
        assert_eq!(compiled_derivative, derivative);
        assert_eq!(compiled_signals, signals);
        let strain = EnergyStore::Strain {
            stiffness: 300.0,
            deflection: vec![(rod.position_state().unwrap(), 1.0)],
        };
        assert!(
            model
                .energy_stores()
                .iter()
                .any(|(name, store)| name == "anchor" && *store == strain),
            "{:?}",
            model.energy_stores()
        );
    }

    #[test]
    fn energies() {
        let spring = SpringDamper::new(200.0, 3.0, "s").unwrap();
        assert_eq!(spring.strain_energy(-0.1), 1.0);
        assert_eq!(spring.dissipated_power(-2.0), 12.0);
        assert_eq!((spring.stiffness(), spring.damping()), (200.0, 3.0));
    }

    proptest! {
        /// Newton's third law and the sign: the pair sums to zero, the downstream force is the
        /// transmitted force F, and F has the sign of the compression for a pure spring.
        #[test]
        fn flange_forces_are_equal_and_opposite(
            xu in -1e-2f64..1e-2, vu in -1.0f64..1.0, xd in -1e-2f64..1e-2, vd in -1.0f64..1.0,
            k in 1.0f64..1e9, c in 0.0f64..1e4,
        ) {
            let spring = SpringDamper::new(k, c, "s").unwrap();
            let (up, down) = (motion(xu, vu), motion(xd, vd));
            let forces = spring.flange_forces(up, down);
            prop_assert_eq!((forces.upstream + forces.downstream).value(), 0.0);
            prop_assert_eq!(forces.downstream, spring.effort(up - down));
            let pure = SpringDamper::new(k, 0.0, "s").unwrap().flange_forces(up, down);
            prop_assert!(pure.downstream.value() * (xu - xd) >= 0.0);
            prop_assert!(spring.dissipated_power(vu - vd) >= 0.0);
        }
    }
}
