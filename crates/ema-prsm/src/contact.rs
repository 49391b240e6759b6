//! The axial screw–nut contact through the clearance: a dead zone with stiffness and damping.
//!
//! The deflection is the kinematic nut travel relative to the real nut,
//! `δ = xh + r·θm − xn` (m), with rate `δ' = vh + r·ωm − vn` (m/s). With the half gap
//! `α = b/2` (b = `prsm.clearance`, the *total* axial gap):
//!
//! ```text
//! D(δ) = δ − α  (δ > α),   0  (|δ| ≤ α),   δ + α  (δ < −α)
//! δ >  α:  Fc = max(kc·(δ − α) + cc·δ', 0)
//! δ < −α:  Fc = min(kc·(δ + α) + cc·δ', 0)
//! else:    Fc = 0
//! ```
//!
//! `Fc` (N) pushes the nut with `+Fc` and the housing (which carries the screw's thrust
//! bearing) with `−Fc`. The clamp keeps the damper from pulling the flanks together while they
//! separate (as Modelica's ElastoBacklash does): a contact can only push.

use crate::params::PrsmParameters;
use ema_solver::ParameterError;
use ema_solver::model::{Parameter, ParameterVisitor};
use ema_solver::ports::{Force, TranslationalMotion};
use ema_solver::scalar::{Scalar, constant, max_with, min_with};

/// The dead-zone function `D(x)` of half gap `α`: `x − α` above the gap, `x + α` below it, 0
/// inside. It is odd, 1-Lipschitz and zero on `[−α, α]`. A negative `half_gap` is treated as
/// 0 (no gap).
///
/// ```
/// use ema_prsm::dead_zone;
/// assert_eq!(dead_zone(3.0, 1.0), 2.0);
/// assert_eq!(dead_zone(-0.5, 1.0), 0.0);
/// assert_eq!(dead_zone(-3.0, 1.0), -2.0);
/// ```
#[inline]
pub fn dead_zone<S: Scalar>(deflection: S, half_gap: f64) -> S {
    let alpha = half_gap.max(0.0);
    if deflection > alpha {
        deflection - alpha
    } else if deflection < -alpha {
        deflection + alpha
    } else {
        constant(0.0)
    }
}

/// The screw–nut contact with clearance, taking the deflection
/// (`δ`, `δ'` as a [`TranslationalMotion`]) and giving the contact force `Fc` on the nut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClearanceContact {
    contact_stiffness: Parameter,
    contact_damping: Parameter,
    half_gap: f64,
}

impl ClearanceContact {
    /// The contact of validated `parameters`; the half gap is `clearance / 2`.
    pub fn new(parameters: &PrsmParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        Ok(Self {
            contact_stiffness: parameters.contact_stiffness.into(),
            contact_damping: parameters.contact_damping.into(),
            half_gap: 0.5 * parameters.clearance,
        })
    }

    /// Shows `visit` the contact's parameters under their keys (see
    /// [`ema_solver::model::Part::visit_parameters`]). The clearance is not one: its half
    /// gap places the dead zone's edges, which the equations compare in value.
    pub fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        visit("prsm.contact_stiffness", &mut self.contact_stiffness);
        visit("prsm.contact_damping", &mut self.contact_damping);
    }

    /// The half gap α = b/2, m.
    pub fn half_gap(&self) -> f64 {
        self.half_gap
    }

    /// Contact stiffness kc, N/m.
    pub fn contact_stiffness(&self) -> f64 {
        self.contact_stiffness.value()
    }

    /// Contact damping cc, N·s/m.
    pub fn contact_damping(&self) -> f64 {
        self.contact_damping.value()
    }

    /// The deflection `δ = xh + u − xn` and its rate, where `u` is the kinematic nut travel
    /// `r·θm` from [`crate::RollerScrew::nut_travel`] (relative to the housing).
    #[inline]
    pub fn deflection<S: Scalar>(
        housing: TranslationalMotion<S>,
        kinematic_travel: TranslationalMotion<S>,
        nut: TranslationalMotion<S>,
    ) -> TranslationalMotion<S> {
        housing + kinematic_travel - nut
    }
}

impl ClearanceContact {
    /// The contact force on the nut for the deflection `δ, δ'` (see the module documentation):
    /// zero inside the gap, `max(kc·(δ − α) + cc·δ', 0)` beyond `+α`, `min(kc·(δ + α) + cc·δ', 0)`
    /// beyond `−α`, N.
    #[inline(always)]
    pub fn effort<S: Scalar>(&self, deflection: TranslationalMotion<S>) -> Force<S> {
        let delta = deflection.position;
        let elastic = dead_zone(delta, self.half_gap) * self.contact_stiffness.at::<S>();
        let damped = elastic + deflection.velocity * self.contact_damping.at::<S>();
        if delta > self.half_gap {
            Force(max_with(damped, 0.0))
        } else if delta < -self.half_gap {
            Force(min_with(damped, 0.0))
        } else {
            Force(constant(0.0))
        }
    }

    /// The energy the contact's spring holds at the deflection `delta` (m): `½·kc·D(δ)²`
    /// through the clearance, `½·kc·δ²` for the bilateral contact, J.
    #[inline]
    pub fn strain_energy<S: Scalar>(&self, delta: S, bilateral: bool) -> S {
        let engaged = if bilateral {
            delta
        } else {
            dead_zone(delta, self.half_gap)
        };
        engaged * engaged * (self.contact_stiffness.at::<S>() * 0.5)
    }

    /// The power the contact dissipates while it carries `force` (N) at the deflection
    /// `deflection`: the power into it, `Fc·δ'`, less the rate of its spring's energy, W. It is
    /// the damper's while the flanks are pressed, and the spring's released energy where the
    /// clamp keeps the contact from pulling.
    #[inline]
    pub fn dissipated_power<S: Scalar>(
        &self,
        deflection: TranslationalMotion<S>,
        force: Force<S>,
        bilateral: bool,
    ) -> S {
        let engaged = if bilateral {
            deflection.position
        } else {
            dead_zone(deflection.position, self.half_gap)
        };
        (force.value() - engaged * self.contact_stiffness.at::<S>()) * deflection.velocity
    }

    /// The bilateral linear spring-damper `kc·δ + cc·δ'` of the closed contact (the linear
    /// model's, with the clearance closed), N.
    #[inline(always)]
    pub fn bilateral_effort<S: Scalar>(&self, deflection: TranslationalMotion<S>) -> Force<S> {
        Force(
            deflection.position * self.contact_stiffness.at::<S>()
                + deflection.velocity * self.contact_damping.at::<S>(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn contact(clearance: f64) -> ClearanceContact {
        ClearanceContact::new(&PrsmParameters {
            clearance,
            ..PrsmParameters::default()
        })
        .unwrap()
    }

    fn motion(position: f64, velocity: f64) -> TranslationalMotion {
        TranslationalMotion { position, velocity }
    }

    #[test]
    fn half_gap_is_half_the_total_clearance() {
        assert_eq!(contact(2e-6).half_gap(), 1e-6);
        assert_eq!(contact(5e-5).half_gap(), 2.5e-5);
        let err = ClearanceContact::new(&PrsmParameters {
            clearance: -1e-6,
            ..PrsmParameters::default()
        })
        .unwrap_err();
        assert_eq!(err.key, "prsm.clearance");
    }

    #[test]
    fn spring_and_damper_beyond_the_gap() {
        let c = contact(2e-6);
        // δ = 3 µm, δ' = 1 mm/s: kc·2 µm + cc·1e-3 = 200 + 8.944 N.
        assert_relative_eq!(
            c.effort(motion(3e-6, 1e-3)).value(),
            208.944,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            c.effort(motion(-3e-6, -1e-3)).value(),
            -208.944,
            max_relative = 1e-12
        );
        // Inside the gap nothing is transmitted, whatever the rate.
        assert_eq!(c.effort(motion(0.9e-6, 10.0)).value(), 0.0);
        assert_eq!(c.effort(motion(-1e-6, -10.0)).value(), 0.0);
        // Separating fast: the damper would pull, the clamp says 0.
        assert_eq!(c.effort(motion(3e-6, -1.0)).value(), 0.0);
        assert_eq!(c.effort(motion(-3e-6, 1.0)).value(), 0.0);
    }

    #[test]
    fn deflection_is_housing_plus_travel_minus_nut() {
        let d = ClearanceContact::deflection(motion(1.0, 0.1), motion(0.5, 0.2), motion(0.25, 0.4));
        assert_eq!(d, motion(1.25, 0.1 + 0.2 - 0.4));
    }

    #[test]
    fn no_gap_is_a_linear_spring_damper_while_pushing() {
        let c = contact(0.0);
        assert_relative_eq!(
            c.effort(motion(1e-6, 0.0)).value(),
            100.0,
            max_relative = 1e-12
        );
        assert_eq!(dead_zone(-2.0, -1.0), -2.0);
    }

    proptest! {
        #[test]
        fn dead_zone_is_odd(x in -1e-3f64..1e-3, alpha in 0.0f64..1e-4) {
            prop_assert_eq!(dead_zone(-x, alpha), -dead_zone(x, alpha));
        }

        #[test]
        fn dead_zone_is_one_lipschitz(x in -1e-3f64..1e-3, h in -1e-4f64..1e-4, alpha in 0.0f64..1e-4) {
            let change = (dead_zone(x + h, alpha) - dead_zone(x, alpha)).abs();
            let rounding = 4.0 * f64::EPSILON * (x.abs() + h.abs() + alpha);
            prop_assert!(change <= h.abs() + rounding, "change {} for step {}", change, h);
        }

        #[test]
        fn dead_zone_is_zero_inside_the_gap(alpha in 0.0f64..1e-4, fraction in -1.0f64..=1.0) {
            prop_assert_eq!(dead_zone(fraction * alpha, alpha), 0.0);
        }

        /// The contact can only push: Fc ≥ 0 beyond +α, Fc ≤ 0 beyond −α, 0 inside.
        #[test]
        fn contact_never_pulls(
            delta in -1e-4f64..1e-4,
            rate in -10.0f64..10.0,
            clearance in 0.0f64..1e-4,
        ) {
            let c = contact(clearance);
            let force = c.effort(motion(delta, rate)).value();
            if delta > c.half_gap() {
                prop_assert!(force >= 0.0);
            } else if delta < -c.half_gap() {
                prop_assert!(force <= 0.0);
            } else {
                prop_assert_eq!(force, 0.0);
            }
            prop_assert!(force * delta.signum() >= 0.0);
        }
    }
}
