//! The scalar every block equation is written over: `f64` on the hot path, a dual number for
//! exact derivatives.
//!
//! A block's equations are written once, generic over `S: Scalar`. Run with `f64` they are
//! the simulation's right-hand side; run with [`Dual64`] (value and one directional
//! derivative) they give one column of the exact Jacobian. Branches compare the value part
//! (`x > 0.0` compares the real part of a dual number), so at a kink the derivative is that of
//! the branch taken; the model layer warns when an operating point sits on one.

pub use num_dual::{Dual64, DualNum};

/// A real number type the block equations can run on: `f64` or a forward-mode dual number.
pub trait Scalar: DualNum<Primitive = f64> + Copy + Send + Sync {
    /// `tanh(self)`, finite for every finite argument: num-dual's dual `tanh` is
    /// `sinh/cosh`, which is NaN beyond |x| ≈ 710 (a regularised sign at 300 rad/s with
    /// ε = 0.01 rad/s reaches 30 000).
    fn stable_tanh(self) -> Self;
}

impl Scalar for f64 {
    #[inline(always)]
    fn stable_tanh(self) -> Self {
        self.tanh()
    }
}

impl Scalar for Dual64 {
    #[inline(always)]
    fn stable_tanh(self) -> Self {
        let value = self.re.tanh();
        Dual64::new(value, self.eps * (1.0 - value * value))
    }
}

/// `value` as a scalar with zero derivative.
#[inline(always)]
pub fn constant<S: Scalar>(value: f64) -> S {
    S::from(value)
}

/// The value part of `x` (for `f64`, `x` itself).
#[inline(always)]
pub fn value_of<S: Scalar>(x: S) -> f64 {
    x.re()
}

/// The larger of `x` and `bound` (the derivative of the branch taken; `x` on a tie).
#[inline(always)]
pub fn max_with<S: Scalar>(x: S, bound: f64) -> S {
    if x.re() < bound { constant(bound) } else { x }
}

/// The smaller of `x` and `bound` (the derivative of the branch taken; `x` on a tie).
#[inline(always)]
pub fn min_with<S: Scalar>(x: S, bound: f64) -> S {
    if x.re() > bound { constant(bound) } else { x }
}

/// `x` clamped to `[−limit, limit]` (`limit ≥ 0`).
#[inline(always)]
pub fn clamp_symmetric<S: Scalar>(x: S, limit: f64) -> S {
    min_with(max_with(x, -limit), limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_tanh_stays_finite_where_sinh_over_cosh_does_not() {
        let x = Dual64::new(3.0e4, 1.0);
        assert!(
            x.tanh().eps.is_nan(),
            "num-dual's tanh changed: the guard may go"
        );
        let y = x.stable_tanh();
        assert_eq!((y.re, y.eps), (1.0, 0.0));
        let z = Dual64::new(0.3, 2.0).stable_tanh();
        assert!((z.eps - 2.0 * (1.0 - 0.3f64.tanh().powi(2))).abs() < 1e-15);
        assert_eq!(0.3f64.stable_tanh().to_bits(), 0.3f64.tanh().to_bits());
    }

    #[test]
    fn dual_numbers_carry_the_derivative_through_branches() {
        let x = Dual64::new(2.0, 1.0);
        let y = (x * x).stable_tanh();
        assert_eq!(y.re, 4.0f64.tanh());
        let expected = 4.0 * (1.0 - 4.0f64.tanh().powi(2));
        assert!((y.eps - expected).abs() < 1e-15);
        // Clamped from above: the derivative of the constant branch, 0.
        assert_eq!(clamp_symmetric(x, 1.5).eps, 0.0);
        assert_eq!(clamp_symmetric(x, 3.0).eps, 1.0);
        assert_eq!(clamp_symmetric(-x, 1.5).re, -1.5);
        assert_eq!(value_of(clamp_symmetric(7.0, 1.0)), 1.0);
    }
}
