//! Parameters a part reads as numbers that a dual-number pass can differentiate by.
//!
//! A block holds each parameter it reads straight from its parameter set as a [`Parameter`]:
//! its value and a tangent, zero unless the model was seeded with
//! [`super::Model::with_parameter_tangent`]. Its equations read it with
//! [`Parameter::at`], which in `f64` is the value itself (the hot path is unchanged) and in
//! dual numbers carries the tangent, so a pass with the state's tangent `v` and a parameter's
//! tangent 1 gives `∂f/∂x·v + ∂f/∂p` exactly, through the blocks' own equations. A part lists
//! its parameters with [`super::Part::visit_parameters`], each under the key of its
//! parameter set (`prsm.coulomb_torque`); the model records which set each part read
//! ([`super::ModelBuilder::reading_set`]), so that a key is instance-scoped
//! (`right.prsm.coulomb_torque`).
//!
//! A number derived from parameters when the model is built (a ratio, a scaling) is a plain
//! `f64`: no tangent reaches it. Whoever differentiates by a key checks the derivative
//! against a difference of rebuilt models and refuses the key where they differ.

use crate::scalar::Scalar;

/// A number a part reads from its parameter set, with the tangent a seeded model carries (see
/// the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    value: f64,
    tangent: f64,
    /// The tangent lane of a [`crate::scalar::DualLanes`] evaluation it is seeded in.
    lane: u8,
}

impl Parameter {
    /// `value` with a zero tangent.
    pub const fn new(value: f64) -> Self {
        Self {
            value,
            tangent: 0.0,
            lane: 0,
        }
    }

    /// Its value.
    #[inline(always)]
    pub const fn value(self) -> f64 {
        self.value
    }

    /// Its tangent: `dp/dθ` along the direction a seeded model differentiates by (zero
    /// unless seeded).
    pub const fn tangent(self) -> f64 {
        self.tangent
    }

    /// The same value with the tangent `tangent` in lane 0.
    pub const fn with_tangent(self, tangent: f64) -> Self {
        self.seeded(tangent, 0)
    }

    /// The same value with the tangent `tangent` in tangent lane `lane` (below
    /// [`crate::scalar::TANGENT_LANES`]; a [`crate::scalar::Dual64`] evaluation has one
    /// lane and ignores it).
    pub const fn seeded(self, tangent: f64, lane: u8) -> Self {
        Self {
            value: self.value,
            tangent,
            lane,
        }
    }

    /// The parameter in the scalar `S`: the value in `f64`, value and tangent in dual
    /// numbers.
    #[inline(always)]
    pub fn at<S: Scalar>(self) -> S {
        S::with_tangent(self.value, self.tangent, usize::from(self.lane))
    }
}

impl Parameter {
    /// `numerator / p` in the scalar `S`. Unseeded, it is the division by the value itself:
    /// a dual number's quotient by another (`(a'·b − a·b')/b²`) rounds otherwise than its
    /// quotient by a plain number (`a'/b`), and a model that is not differentiated by its
    /// parameters keeps the Jacobian, and so the implicit methods' steps, it has without them.
    #[inline(always)]
    pub fn divide<S: Scalar>(self, numerator: S) -> S {
        if self.tangent == 0.0 {
            numerator / self.value
        } else {
            numerator / self.at::<S>()
        }
    }
}

impl From<f64> for Parameter {
    fn from(value: f64) -> Self {
        Self::new(value)
    }
}

/// What [`super::Part::visit_parameters`] shows each parameter to: its key local to its
/// parameter set (`motor.viscous_friction`) and the parameter, to read or seed.
pub type ParameterVisitor<'v> = dyn FnMut(&str, &mut Parameter) + 'v;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Dual64;

    #[test]
    fn a_parameter_is_its_value_in_f64_and_carries_its_tangent_in_dual_numbers() {
        let p = Parameter::new(2.5).with_tangent(1.0);
        assert_eq!(p.at::<f64>(), 2.5);
        let d = p.at::<Dual64>();
        assert_eq!((d.re, d.eps), (2.5, 1.0));
        let y = Dual64::new(3.0, 0.0) * p.at::<Dual64>();
        assert_eq!((y.re, y.eps), (7.5, 3.0));
        let lane = Parameter::new(2.5)
            .seeded(1.0, 2)
            .at::<crate::scalar::DualLanes>();
        assert_eq!(crate::scalar::tangents_of(&lane), [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(Parameter::from(4.0).tangent(), 0.0);
    }
}
