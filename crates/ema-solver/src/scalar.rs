//! The scalar every block equation is written over: `f64` on the hot path, a dual number for
//! exact derivatives.
//!
//! A block's equations are written once, generic over `S: Scalar`. Run with `f64` they are
//! the simulation's right-hand side; run with [`Dual64`] (value and one directional
//! derivative) they give one column of the exact Jacobian. Branches compare the value part
//! (`x > 0.0` compares the real part of a dual number), so at a kink the derivative is that of
//! the branch taken; the model layer warns when an operating point sits on one.

pub use num_dual::{Dual64, DualNum};

/// Tangents a [`DualLanes`] number carries: parameters differentiated in one pass.
pub const TANGENT_LANES: usize = 4;

/// A dual number with [`TANGENT_LANES`] tangents: one evaluation gives that many directional
/// derivatives (the forward sensitivities of several parameters) for the cost of little more
/// than one, the value and the library's calls shared.
pub type DualLanes = num_dual::DualSVec64<TANGENT_LANES>;

/// `value` with the tangents `tangents`.
#[inline(always)]
pub fn lanes(value: f64, tangents: [f64; TANGENT_LANES]) -> DualLanes {
    DualLanes::new(
        value,
        num_dual::Derivative::some(nalgebra::SVector::from(tangents)),
    )
}

/// The tangents of `x` (zeros where it carries none).
#[inline(always)]
pub fn tangents_of(x: &DualLanes) -> [f64; TANGENT_LANES] {
    match &x.eps.0 {
        Some(v) => [v[0], v[1], v[2], v[3]],
        None => [0.0; TANGENT_LANES],
    }
}

/// A real number type the block equations can run on: `f64`, a forward-mode dual number, or
/// the [`Probe`] that records what a part reads and writes.
pub trait Scalar: DualNum<Primitive = f64> + Copy + Send + Sync {
    /// Whether a frame over this scalar records every access of a part to the model's
    /// vectors (the [`Probe`] alone): a constant, so the other scalars' evaluations carry no
    /// trace of it.
    const RECORDS: bool = false;

    /// `tanh(self)`, finite for every finite argument: num-dual's dual `tanh` is
    /// `sinh/cosh`, which is NaN beyond |x| ≈ 710 (a regularised sign at 300 rad/s with
    /// ε = 0.01 rad/s reaches 30 000).
    fn stable_tanh(self) -> Self;

    /// `value` with the derivative `tangent` in tangent lane `lane`: the value itself in
    /// `f64` (and in the [`Probe`]), value and tangent in a [`Dual64`] (which has one lane,
    /// whatever `lane`), the tangent in lane `lane` of a [`DualLanes`].
    fn with_tangent(value: f64, tangent: f64, lane: usize) -> Self;
}

/// A real number whose frames record every state, input and signal a part reads, every
/// signal and derivative it writes and every effort it applies: the model evaluates each part
/// once in it when it is built, and compares what the part did with what it declared.
pub type Probe = num_dual::Real<f64>;

impl Scalar for Probe {
    const RECORDS: bool = true;

    fn stable_tanh(self) -> Self {
        Probe::from_re(self.re.stable_tanh())
    }

    fn with_tangent(value: f64, _tangent: f64, _lane: usize) -> Self {
        Probe::from_re(value)
    }
}

/// Where `tanh` is ±1 to the last bit: `1 − tanh(22) ≈ 1.6e-19`, far below half an ulp of 1
/// (`2⁻⁵⁴ ≈ 5.6e-17`), so every correctly rounded `tanh` returns ±1 from here on (glibc's
/// returns it without computing, from the same bound).
const TANH_SATURATED: f64 = 22.0;

impl Scalar for f64 {
    // The saturated sign without the call: a call costs its own time and the saving of every
    // float still needed after it, and a regularised sign is saturated at every speed beyond
    // 22·ε. The value is `tanh`'s to the bit (tested).
    #[inline(always)]
    fn stable_tanh(self) -> Self {
        if self.abs() >= TANH_SATURATED {
            1.0f64.copysign(self)
        } else {
            self.tanh()
        }
    }

    #[inline(always)]
    fn with_tangent(value: f64, _tangent: f64, _lane: usize) -> Self {
        value
    }
}

impl Scalar for Dual64 {
    #[inline(always)]
    fn stable_tanh(self) -> Self {
        let value = self.re.stable_tanh();
        Dual64::new(value, self.eps * (1.0 - value * value))
    }

    #[inline(always)]
    fn with_tangent(value: f64, tangent: f64, _lane: usize) -> Self {
        Dual64::new(value, tangent)
    }
}

impl Scalar for DualLanes {
    #[inline(always)]
    fn stable_tanh(self) -> Self {
        let value = self.re.stable_tanh();
        DualLanes::new(value, self.eps * (1.0 - value * value))
    }

    #[inline(always)]
    fn with_tangent(value: f64, tangent: f64, lane: usize) -> Self {
        if tangent == 0.0 {
            return DualLanes::from_re(value);
        }
        let mut tangents = [0.0; TANGENT_LANES];
        if let Some(slot) = tangents.get_mut(lane) {
            *slot = tangent;
        }
        lanes(value, tangents)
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

    /// The shortcut beyond |x| = 22 is the maths library's `tanh` to the bit: on a sweep
    /// across the bound (where a wrong bound would show as 1 − 2⁻⁵³), far beyond it, at the
    /// infinities and NaN, and in the computed range below it.
    #[test]
    fn the_saturated_tanh_is_the_maths_librarys_to_the_bit() {
        let mut arguments: Vec<f64> = (0..=40_000).map(|k| 15.0 + 1e-4 * f64::from(k)).collect();
        arguments.extend([TANH_SATURATED, 1e3, 3.0e4, 1e300, f64::MAX, f64::INFINITY]);
        arguments.extend((0..=2_000).map(|k| 1e-2 * f64::from(k)));
        for x in arguments.iter().flat_map(|&x| [x, -x]) {
            assert_eq!(x.stable_tanh().to_bits(), x.tanh().to_bits(), "tanh({x:e})");
        }
        assert!(f64::NAN.stable_tanh().is_nan());
        // Below the bound the value is computed, not saturated.
        let below = TANH_SATURATED - 4.0;
        assert!(below.stable_tanh() < 1.0);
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
