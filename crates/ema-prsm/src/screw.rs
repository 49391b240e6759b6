//! The roller screw's kinematics: the one place where rotation becomes translation.
//!
//! `x = (l / 2π) · θsc`, `v = (l / 2π) · ωsc`, and by virtual work the screw torque needed to
//! push with an axial force F is `TL = (l / 2π) · F` (the ideal screw; its friction is
//! [`crate::ScrewFriction`]). With the gear in front, the nut travel per motor radian is
//! `r = l / (2π N)` ([`travel_per_motor_radian`]).
//!
//! Because [`RotationalMotion`] and [`TranslationalMotion`] are different types, the only way
//! to hand a shaft's motion to a translational part is through [`RollerScrew::nut_travel`]:
//!
//! ```compile_fail,E0308
//! use ema_solver::ports::{RotationalMotion, TranslationalMotion};
//! fn nut_sees(_kinematic_travel: TranslationalMotion) {}
//! let screw_shaft = RotationalMotion { angle: 1.0, speed: 0.0 };
//! nut_sees(screw_shaft); // error[E0308]: expected `TranslationalMotion`, found `RotationalMotion`
//! ```
//!
//! whereas through the screw it compiles:
//!
//! ```
//! use ema_prsm::RollerScrew;
//! use ema_solver::ports::{RotationalMotion, TranslationalMotion};
//! fn nut_sees(kinematic_travel: TranslationalMotion) -> f64 { kinematic_travel.position }
//! let screw = RollerScrew::new(0.002)?;
//! let screw_shaft = RotationalMotion { angle: std::f64::consts::TAU, speed: 0.0 };
//! assert!((nut_sees(screw.nut_travel(screw_shaft)) - 0.002).abs() < 1e-15); // one lead per turn
//! # Ok::<(), ema_solver::ParameterError>(())
//! ```

use core::f64::consts::TAU;
use ema_solver::ParameterError;
use ema_solver::params::check_positive;
use ema_solver::ports::{Force, RotationalMotion, Torque, TranslationalMotion};
use ema_solver::scalar::Scalar;

/// Nut travel per radian of *motor* angle, `r = l / (2π N)`, in m/rad (9.558e-5 m/rad for
/// l = 2 mm, N = 3.33). No validation: a non-positive ratio gives a meaningless value.
///
/// ```
/// let r = ema_prsm::travel_per_motor_radian(0.002, 3.33);
/// assert!((r - 9.558e-5).abs() < 1e-8);
/// ```
pub fn travel_per_motor_radian(lead: f64, ratio: f64) -> f64 {
    lead / (TAU * ratio)
}

/// The ideal roller screw of lead l: screw rotation to kinematic nut travel, axial force to
/// screw torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollerScrew {
    lead: f64,
    /// `l / 2π`, m/rad, computed once (it is on the hot path of every evaluation).
    travel_per_screw_radian: f64,
}

impl RollerScrew {
    /// A screw of lead `lead` (m per screw revolution, > 0; checked as `prsm.lead`).
    pub fn new(lead: f64) -> Result<Self, ParameterError> {
        check_positive("prsm.lead", lead, "m")?;
        Ok(Self {
            lead,
            travel_per_screw_radian: lead / TAU,
        })
    }

    /// The lead l, m.
    pub fn lead(&self) -> f64 {
        self.lead
    }

    /// Travel per screw radian `l / 2π`, m/rad.
    #[inline]
    pub fn travel_per_screw_radian(&self) -> f64 {
        self.travel_per_screw_radian
    }

    /// The kinematic nut travel (where a rigid, gap-free nut would be relative to the housing):
    /// `(l/2π)·θsc` and `(l/2π)·ωsc`.
    #[inline]
    pub fn nut_travel<S: Scalar>(&self, screw: RotationalMotion<S>) -> TranslationalMotion<S> {
        let travel = self.travel_per_screw_radian();
        TranslationalMotion {
            position: screw.angle * travel,
            velocity: screw.speed * travel,
        }
    }

    /// The screw torque `TL = (l/2π)·F` that pushes the nut with the axial force F (before
    /// friction). Positive F (towards extension) demands positive torque.
    #[inline]
    pub fn torque_for_force<S: Scalar>(&self, force: Force<S>) -> Torque<S> {
        Torque(force.value() * self.travel_per_screw_radian())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Gear, GearParameters};
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn default_travel_per_motor_radian() {
        let r = travel_per_motor_radian(0.002, 3.33);
        assert_relative_eq!(r, 9.558855e-5, max_relative = 1e-6);
        assert_eq!(format!("{r:.3e}"), "9.559e-5");
    }

    #[test]
    fn lead_is_validated() {
        for bad in [0.0, -0.002, f64::NAN] {
            assert_eq!(RollerScrew::new(bad).unwrap_err().key, "prsm.lead");
        }
    }

    #[test]
    fn one_turn_is_one_lead() {
        let screw = RollerScrew::new(0.002).unwrap();
        let travel = screw.nut_travel(RotationalMotion {
            angle: -TAU,
            speed: TAU,
        });
        assert_relative_eq!(travel.position, -0.002, max_relative = 1e-15);
        assert_relative_eq!(travel.velocity, 0.002, max_relative = 1e-15);
    }

    proptest! {
        /// Gear then screw gives `r·θm` and `r·ωm`.
        #[test]
        fn gear_then_screw_is_r_times_motor_motion(
            angle in -1e4f64..1e4, speed in -1e3f64..1e3,
            lead in 1e-4f64..0.02, ratio in 0.5f64..20.0,
        ) {
            let gear = Gear::new(&GearParameters { ratio, efficiency: 0.9 }, 0.01).unwrap();
            let screw = RollerScrew::new(lead).unwrap();
            let travel = screw.nut_travel(gear.screw_motion(RotationalMotion { angle, speed }));
            let r = travel_per_motor_radian(lead, ratio);
            prop_assert!((travel.position - r * angle).abs() <= 1e-14 * (r * angle).abs() + 1e-300);
            prop_assert!((travel.velocity - r * speed).abs() <= 1e-14 * (r * speed).abs() + 1e-300);
        }

        /// Virtual work: the torque times the screw speed equals the force times the nut speed.
        #[test]
        fn ideal_screw_conserves_power(force in -1e5f64..1e5, speed in -1e3f64..1e3) {
            let screw = RollerScrew::new(0.002).unwrap();
            let torque = screw.torque_for_force(Force(force)).value();
            let velocity = screw.nut_travel(RotationalMotion { angle: 0.0, speed }).velocity;
            prop_assert!((torque * speed - force * velocity).abs() <= 1e-12 * (force * velocity).abs() + 1e-300);
        }
    }
}
