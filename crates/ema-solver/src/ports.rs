//! Typed ports: what flows between blocks, one type per physical domain and direction.
//!
//! The types follow bond-graph causality. Parts with inertia (rotor, masses, the motor's
//! winding) *give* kinematics read from their states — [`RotationalMotion`],
//! [`TranslationalMotion`], [`Current`] — and *take* efforts — [`Torque`], [`Force`],
//! [`Voltage`]. Parts without states (springs, contacts, friction, the gear) take kinematics and
//! give efforts. Because a rotational port and a translational port are different types, a
//! rotor cannot be wired to a nut without a screw that converts one into the other:
//!
//! ```compile_fail
//! use ema_solver::ports::{RotationalMotion, TranslationalMotion};
//! fn nut_sees(_motion: TranslationalMotion) {}
//! let shaft = RotationalMotion { angle: 1.0, speed: 0.0 };
//! nut_sees(shaft); // error[E0308]: expected `TranslationalMotion`, found `RotationalMotion`
//! ```
//!
//! All values are SI: rad, rad/s, N·m, m, m/s, N, V, A.

use crate::scalar::{Scalar, constant};
use core::ops::{Add, Mul, Neg, Sub};

/// Kinematics of a rotational flange: angle in rad, speed in rad/s (positive = the direction
/// that extends the rod).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RotationalMotion<S = f64> {
    /// Angle, rad.
    pub angle: S,
    /// Angular speed, rad/s.
    pub speed: S,
}

/// Kinematics of a translational flange: position in m, velocity in m/s (positive = rod
/// extension).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TranslationalMotion<S = f64> {
    /// Position, m.
    pub position: S,
    /// Velocity, m/s.
    pub velocity: S,
}

impl TranslationalMotion {
    /// A flange at rest at the origin (the airframe).
    pub const GROUND: Self = Self {
        position: 0.0,
        velocity: 0.0,
    };
}

impl<S: Scalar> TranslationalMotion<S> {
    /// A flange at rest at the origin, in any scalar.
    #[inline(always)]
    pub fn ground() -> Self {
        Self {
            position: constant(0.0),
            velocity: constant(0.0),
        }
    }

    /// Both components scaled by `factor` (a lever, a screw's travel per radian).
    #[inline(always)]
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            position: self.position * factor,
            velocity: self.velocity * factor,
        }
    }
}

impl<S: Scalar> RotationalMotion<S> {
    /// Both components scaled by `factor` (a gear's 1/N).
    #[inline(always)]
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            angle: self.angle * factor,
            speed: self.speed * factor,
        }
    }
}

impl<S: Scalar> Sub for TranslationalMotion<S> {
    type Output = TranslationalMotion<S>;
    /// Relative motion `self − other` (e.g. the deflection of a spring between two flanges).
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        Self {
            position: self.position - other.position,
            velocity: self.velocity - other.velocity,
        }
    }
}

impl<S: Scalar> Add for TranslationalMotion<S> {
    type Output = TranslationalMotion<S>;
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        Self {
            position: self.position + other.position,
            velocity: self.velocity + other.velocity,
        }
    }
}

macro_rules! effort {
    ($(#[$doc:meta])* $name:ident, $unit:literal) => {
        $(#[$doc])*
        #[doc = concat!("\n\nUnit: ", $unit, ".")]
        #[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default)]
        pub struct $name<S = f64>(pub S);

        impl<S> crate::quantity::PhysicalQuantity for $name<S> {
            const UNIT: crate::params::Unit = crate::unit!($unit);
        }

        impl $name {
            /// The zero value.
            pub const ZERO: Self = Self(0.0);
        }

        impl<S: Scalar> $name<S> {
            /// The value in SI units.
            #[inline(always)]
            pub fn value(self) -> S {
                self.0
            }

            /// The zero value, in any scalar.
            #[inline(always)]
            pub fn zero() -> Self {
                Self(constant(0.0))
            }
        }

        impl<S: Scalar> Add for $name<S> {
            type Output = $name<S>;
            #[inline(always)]
            fn add(self, other: Self) -> Self {
                Self(self.0 + other.0)
            }
        }

        impl<S: Scalar> Sub for $name<S> {
            type Output = $name<S>;
            #[inline(always)]
            fn sub(self, other: Self) -> Self {
                Self(self.0 - other.0)
            }
        }

        impl<S: Scalar> Neg for $name<S> {
            type Output = $name<S>;
            #[inline(always)]
            fn neg(self) -> Self {
                Self(-self.0)
            }
        }

        impl<S: Scalar> Mul<f64> for $name<S> {
            type Output = $name<S>;
            #[inline(always)]
            fn mul(self, factor: f64) -> Self {
                Self(self.0 * factor)
            }
        }
    };
}

effort!(
    /// A torque acting on a rotational flange (positive drives the flange in its positive
    /// direction).
    Torque,
    "N·m"
);
effort!(
    /// A force acting on a translational flange (positive pushes towards rod extension).
    Force,
    "N"
);
effort!(
    /// A voltage applied to an electrical port.
    Voltage,
    "V"
);
effort!(
    /// A current flowing through an electrical port.
    Current,
    "A"
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_motion_is_componentwise_difference() {
        let a = TranslationalMotion {
            position: 3.0,
            velocity: -1.0,
        };
        let b = TranslationalMotion {
            position: 1.0,
            velocity: 2.0,
        };
        let d = a - b;
        assert_eq!(d.position, 2.0);
        assert_eq!(d.velocity, -3.0);
        assert_eq!((d + b), a);
    }

    #[test]
    fn efforts_add_and_negate() {
        assert_eq!((Force(2.0) - Force(5.0)).value(), -3.0);
        assert_eq!((-Torque(1.5)).value(), -1.5);
        assert_eq!(Voltage::ZERO + Voltage(4.0), Voltage(4.0));
    }
}
