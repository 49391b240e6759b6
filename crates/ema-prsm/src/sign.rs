//! Signs: the strict sign of a torque and the regularised sign of a speed.
//!
//! Every sign of a *speed* in the model is smoothed with `tanh(x/ε)` so that the right-hand side
//! stays Lipschitz at zero speed (a discontinuous sign would make the adaptive solver crawl
//! through every speed reversal). Signs of *torques* are taken strictly, with `sign(0) = 0`, as
//! the spec writes them: they only ever multiply a regularised speed sign or a quantity that
//! vanishes with them, so they do not create a discontinuity in the torques themselves.

use ema_solver::scalar::Scalar;

/// The regularised sign `tanh(x / regularisation)`, in (−1, 1).
///
/// `regularisation` is the width ε of the smooth band, in the unit of `x` (for a motor speed,
/// rad/s); at |x| = 3ε the value is within 0.5 % of ±1. A non-positive ε gives NaN or ±1
/// (the constructors of this crate reject it, so the blocks never see one).
///
/// ```
/// use ema_prsm::regularised_sign;
/// assert_eq!(regularised_sign(0.0, 0.01), 0.0);
/// assert!((regularised_sign(1.0, 0.01) - 1.0).abs() < 1e-12);
/// assert_eq!(regularised_sign(-0.2, 0.1), -regularised_sign(0.2, 0.1));
/// ```
#[inline(always)]
pub fn regularised_sign<S: Scalar>(x: S, regularisation: f64) -> S {
    (x / regularisation).stable_tanh()
}

/// The strict sign with `sign(0) = 0` (and `sign(−0) = 0`, `sign(NaN) = 0`).
///
/// `f64::signum` returns ±1 at zero, which would give a zero screw torque a direction of power
/// flow; the spec's `sign(Tsc)` means 0 there.
///
/// ```
/// use ema_prsm::strict_sign;
/// assert_eq!(strict_sign(0.0), 0.0);
/// assert_eq!(strict_sign(-0.0), 0.0);
/// assert_eq!(strict_sign(-3.0), -1.0);
/// assert_eq!(strict_sign(2.5), 1.0);
/// ```
#[inline]
pub fn strict_sign<S: Scalar>(x: S) -> f64 {
    let x = x.re();
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn regularised_sign_reaches_its_limits() {
        assert!(regularised_sign(3.0, 1.0) > 0.995);
        assert!(regularised_sign(-3.0, 1.0) < -0.995);
        assert!(regularised_sign(1e-6, 0.01).abs() < 1e-3);
    }

    proptest! {
        #[test]
        fn regularised_sign_is_odd_bounded_and_agrees_with_strict_sign(
            x in -10.0f64..10.0, eps in 1e-4f64..1.0
        ) {
            let s = regularised_sign(x, eps);
            prop_assert!(s.abs() <= 1.0);
            prop_assert_eq!(regularised_sign(-x, eps), -s);
            prop_assert!(s * strict_sign(x) >= 0.0);
        }
    }
}
