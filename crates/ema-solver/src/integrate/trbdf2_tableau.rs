//! The TR-BDF2 tableau, shared by the state's steps ([`super::trbdf2`]) and the
//! sensitivities carried along them ([`super::sensitivity`]): a trapezoidal stage to `t + γh`,
//! then a BDF2 stage to `t + h`, as a three-stage ESDIRK `a = [[0], [d, d], [w, w, d]]` with
//! weights `b = (w, w, d)` and embedded third-order weights
//! `b̂ = ((1 − w)/3, (3w + 1)/3, d/3)`.

/// `γ = 2 − √2`: the node of the trapezoidal stage.
pub(super) const GAMMA: f64 = 2.0 - std::f64::consts::SQRT_2;
/// `d = γ/2`: the diagonal of the tableau.
pub(super) const D: f64 = GAMMA / 2.0;
/// `w = √2/4 = (1 − d)/2`.
pub(super) const W: f64 = std::f64::consts::SQRT_2 / 4.0;
/// `b − b̂`: the error weights.
pub(super) const E1: f64 = W - (1.0 - W) / 3.0;
pub(super) const E2: f64 = W - (3.0 * W + 1.0) / 3.0;
pub(super) const E3: f64 = D - D / 3.0;
