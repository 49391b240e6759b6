//! Roller-screw friction: Coulomb, Stribeck and load-dependent terms, on the screw shaft.
//!
//! ```text
//! Tf = [ Tc + Ts·exp(−|ωm/ωs|) + |TL|·(c + d·sgnε(ωm·TL)) ] · sgnε(ωm)
//! sgnε(ωm)    = tanh(ωm/ε)
//! sgnε(ωm·TL) = sign(TL)·tanh(ωm/ε)
//! ```
//!
//! `Tf` (N·m) is the torque the screw needs *in addition to* the load torque `TL = (l/2π)·Fc`
//! to overcome friction, so it carries the sign of the motion: the screw demand is
//! `Tsc = TL + Tf`. The article writes `T_load` in the load term; the spec takes `|TL|` so that
//! friction always opposes motion. With `c ≥ |d|` the bracket is never negative, hence
//! `Tf·ωm ≥ 0` for every speed and load: the friction dissipates `Tf·ωm/N ≥ 0` W (ωm/N is the
//! screw speed). `d > 0` makes friction larger when the motor drives the load
//! (`ωm·TL > 0`, coefficient c + d) than when the load back-drives (c − d).

use crate::params::PrsmParameters;
use crate::sign::{regularised_sign, strict_sign};
use ema_solver::ParameterError;
use ema_solver::model::{Parameter, ParameterVisitor};
use ema_solver::ports::Torque;
use ema_solver::scalar::Scalar;

/// The screw friction torque model; built from validated [`PrsmParameters`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScrewFriction {
    coulomb_torque: Parameter,
    stribeck_torque: Parameter,
    stribeck_speed: Parameter,
    load_friction_c: Parameter,
    load_friction_d: Parameter,
    sign_regularization_speed: f64,
}

impl ScrewFriction {
    /// The friction model of `parameters` (all of which are validated, so `c ≥ |d|` holds).
    pub fn new(parameters: &PrsmParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        Ok(Self {
            coulomb_torque: parameters.coulomb_torque.into(),
            stribeck_torque: parameters.stribeck_torque.into(),
            stribeck_speed: parameters.stribeck_speed.into(),
            load_friction_c: parameters.load_friction_c.into(),
            load_friction_d: parameters.load_friction_d.into(),
            sign_regularization_speed: parameters.sign_regularization_speed,
        })
    }

    /// Shows `visit` the friction's parameters under their keys (see
    /// [`ema_solver::model::Part::visit_parameters`]); the regularisation speed is a number
    /// of the numerics, not one to fit.
    pub fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        visit("prsm.coulomb_torque", &mut self.coulomb_torque);
        visit("prsm.stribeck_torque", &mut self.stribeck_torque);
        visit("prsm.stribeck_speed", &mut self.stribeck_speed);
        visit("prsm.load_friction_c", &mut self.load_friction_c);
        visit("prsm.load_friction_d", &mut self.load_friction_d);
    }

    /// Width ε of the regularised speed sign, rad/s of motor speed.
    pub fn sign_regularization_speed(&self) -> f64 {
        self.sign_regularization_speed
    }

    /// The friction torque `Tf` on the screw for the motor speed `ωm` (rad/s) and the load
    /// torque `TL` (N·m) the contact force demands; it has the sign of `ωm`.
    #[inline]
    pub fn torque<S: Scalar>(&self, motor_speed: S, load_torque: Torque<S>) -> Torque<S> {
        let speed_sign = regularised_sign(motor_speed, self.sign_regularization_speed);
        self.torque_with_speed_terms(speed_sign, self.stribeck_decay(motor_speed), load_torque)
    }

    /// The Stribeck term's decay `exp(−|ωm/ωs|)` at the motor speed `ωm` (rad/s).
    #[inline]
    pub fn stribeck_decay<S: Scalar>(&self, motor_speed: S) -> S {
        (-self.stribeck_speed.divide(motor_speed).abs()).exp()
    }

    /// [`ScrewFriction::torque`] with both terms of the speed alone already computed: the
    /// regularised sign `tanh(ωm/ε)`, which the gear needs too, and the
    /// [`ScrewFriction::stribeck_decay`].
    #[inline]
    pub fn torque_with_speed_terms<S: Scalar>(
        &self,
        speed_sign: S,
        stribeck_decay: S,
        load_torque: Torque<S>,
    ) -> Torque<S> {
        let load = load_torque.value();
        // sgnε(ωm·TL) = sign(TL)·sgnε(ωm): driving (+) or back-driving (−) the load.
        let power_flow_sign = speed_sign * strict_sign(load);
        let bracket = stribeck_decay * self.stribeck_torque.at::<S>()
            + self.coulomb_torque.at::<S>()
            + load.abs()
                * (power_flow_sign * self.load_friction_d.at::<S>()
                    + self.load_friction_c.at::<S>());
        Torque(bracket * speed_sign)
    }

    /// The same screw without friction (the linear model's: the regularised terms' slope at
    /// zero speed is an artefact of ε, not a damping).
    pub fn frictionless(&self) -> Self {
        let zero = Parameter::new(0.0);
        Self {
            coulomb_torque: zero,
            stribeck_torque: zero,
            load_friction_c: zero,
            load_friction_d: zero,
            ..*self
        }
    }

    /// Whether any friction term is present.
    pub fn is_frictionless(&self) -> bool {
        [
            self.coulomb_torque,
            self.stribeck_torque,
            self.load_friction_c,
            self.load_friction_d,
        ]
        .iter()
        .all(|p| p.value() == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn default_friction() -> ScrewFriction {
        ScrewFriction::new(&PrsmParameters::default()).unwrap()
    }

    #[test]
    fn invalid_parameters_are_rejected_with_their_key() {
        let p = PrsmParameters {
            load_friction_d: 0.1,
            ..PrsmParameters::default()
        };
        assert_eq!(
            ScrewFriction::new(&p).unwrap_err().key,
            "prsm.load_friction_d"
        );
    }

    #[test]
    fn no_friction_at_rest() {
        let f = default_friction();
        assert_eq!(f.torque(0.0, Torque(5.0)).value(), 0.0);
        assert_eq!(f.torque(0.0, Torque::ZERO).value(), 0.0);
    }

    #[test]
    fn coulomb_plus_stribeck_at_the_stribeck_speed() {
        let f = default_friction();
        // ωm = ωs = 10 rad/s ≫ ε: tanh = 1, exp(−1).
        let expected = 0.05 + 0.03 * (-1.0f64).exp();
        assert_relative_eq!(
            f.torque(10.0, Torque::ZERO).value(),
            expected,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            f.torque(-10.0, Torque::ZERO).value(),
            -expected,
            max_relative = 1e-12
        );
        // Far beyond ωs the Stribeck term has vanished.
        assert_relative_eq!(
            f.torque(1e4, Torque::ZERO).value(),
            0.05,
            max_relative = 1e-12
        );
    }

    #[test]
    fn load_term_is_c_plus_d_when_driving_and_c_minus_d_when_back_driven() {
        let f = default_friction();
        let (tc, c, d, load) = (0.05, 0.08, 0.02, 2.0);
        let fast = 1e4; // Stribeck term gone, tanh = 1
        // Driving: speed and load torque have the same sign.
        assert_relative_eq!(
            f.torque(fast, Torque(load)).value(),
            tc + load * (c + d),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            f.torque(-fast, Torque(-load)).value(),
            -(tc + load * (c + d)),
            max_relative = 1e-12
        );
        // Back-driven: opposite signs; friction still has the sign of the motion.
        assert_relative_eq!(
            f.torque(-fast, Torque(load)).value(),
            -(tc + load * (c - d)),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            f.torque(fast, Torque(-load)).value(),
            tc + load * (c - d),
            max_relative = 1e-12
        );
    }

    fn any_friction() -> impl Strategy<Value = ScrewFriction> {
        (
            0.0f64..1.0,
            0.0f64..1.0,
            0.1f64..100.0,
            0.0f64..0.5,
            -1.0f64..=1.0,
            1e-4f64..1.0,
        )
            .prop_map(|(tc, ts, ws, c, d_fraction, eps)| {
                ScrewFriction::new(&PrsmParameters {
                    coulomb_torque: tc,
                    stribeck_torque: ts,
                    stribeck_speed: ws,
                    load_friction_c: c,
                    load_friction_d: d_fraction * c, // any d with |d| <= c
                    sign_regularization_speed: eps,
                    ..PrsmParameters::default()
                })
                .unwrap()
            })
    }

    proptest! {
        /// Friction always opposes motion: Tf·ωm ≥ 0, i.e. the power it takes from the screw,
        /// −Tf·ωm/N, is never positive — for any speed and any load torque.
        #[test]
        fn friction_always_opposes_motion(
            friction in any_friction(),
            motor_speed in -1e4f64..1e4,
            load_torque in -1e3f64..1e3,
        ) {
            let tf = friction.torque(motor_speed, Torque(load_torque)).value();
            prop_assert!(tf * motor_speed >= 0.0, "Tf {} at ωm {}, TL {}", tf, motor_speed, load_torque);
            let ratio = 3.33;
            prop_assert!(-tf * motor_speed / ratio <= 0.0);
        }

        /// Same near zero speed, where the regularisation matters.
        #[test]
        fn friction_opposes_motion_near_zero_speed(
            friction in any_friction(),
            fraction in -5.0f64..5.0,
            load_torque in -1e3f64..1e3,
        ) {
            let motor_speed = fraction * friction.sign_regularization_speed();
            let tf = friction.torque(motor_speed, Torque(load_torque)).value();
            prop_assert!(tf * motor_speed >= 0.0);
        }

        /// Reversing both the motion and the load reverses the friction torque.
        #[test]
        fn friction_is_odd_in_motion_and_load(
            friction in any_friction(),
            motor_speed in -1e3f64..1e3,
            load_torque in -1e3f64..1e3,
        ) {
            let forward = friction.torque(motor_speed, Torque(load_torque)).value();
            let backward = friction.torque(-motor_speed, Torque(-load_torque)).value();
            prop_assert_eq!(backward, -forward);
        }
    }
}
