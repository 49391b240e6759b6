//! The linear algebra of the implicit methods: the Jacobian (exact from
//! [`OdeSystem::jacobian`] or by forward differences) and the iteration matrix
//! `W = I − γ·h·J`, inverted in place by Gauss–Jordan elimination with partial pivoting.

use super::{AdaptiveOptions, NonFinite, SolverError, ensure_finite};
use crate::system::OdeSystem;

/// Declares the options struct of an implicit method: the options it shares with
/// [`AdaptiveOptions`] and the finite-difference scales, then its own fields with their
/// defaults; with `Default`, `from_adaptive` (the shared options taken from an
/// [`AdaptiveOptions`], the others at their defaults), `shared` and `validate`.
macro_rules! implicit_options {
    (
        $(#[$meta:meta])*
        pub struct $name:ident;
        $(#[$from_meta:meta])*
        fn from_adaptive;
        $( $(#[$field_meta:meta])* pub $field:ident: $type:ty = $default:expr, )*
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $name {
            /// Relative tolerance (finite, > 0).
            pub relative_tolerance: f64,
            /// Absolute tolerance, in the units of each state (finite, > 0).
            pub absolute_tolerance: f64,
            /// Largest step, s (> 0; may be infinite). A step that lands on a breakpoint or
            /// on the end time may exceed it by up to 1 %, rather than leave a sliver of a step
            /// behind.
            pub max_step: f64,
            /// First step, s (finite, > 0); `None` estimates it from the problem.
            pub initial_step: Option<f64>,
            /// Most steps, accepted plus rejected (≥ 1).
            pub max_steps: usize,
            /// Wall-clock budget, s (> 0); `None` for none.
            pub wall_clock_limit_s: Option<f64>,
            /// Typical size of each state (finite, > 0; one per state), setting the
            /// finite-difference step of the Jacobian's column `j` to `√ε · max(|xⱼ|, scaleⱼ)`;
            /// `None` for 1 each.
            pub state_scales: Option<Vec<f64>>,
            $( $(#[$field_meta])* pub $field: $type, )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self::from_adaptive(&$crate::integrate::AdaptiveOptions::default())
            }
        }

        impl $name {
            $(#[$from_meta])*
            pub fn from_adaptive(options: &$crate::integrate::AdaptiveOptions) -> Self {
                Self {
                    relative_tolerance: options.relative_tolerance,
                    absolute_tolerance: options.absolute_tolerance,
                    max_step: options.max_step,
                    initial_step: options.initial_step,
                    max_steps: options.max_steps,
                    wall_clock_limit_s: options.wall_clock_limit_s,
                    state_scales: None,
                    $( $field: $default, )*
                }
            }

            /// The options shared with
            /// [`AdaptiveOptions`](crate::integrate::AdaptiveOptions).
            fn shared(&self) -> $crate::integrate::AdaptiveOptions {
                $crate::integrate::AdaptiveOptions {
                    relative_tolerance: self.relative_tolerance,
                    absolute_tolerance: self.absolute_tolerance,
                    max_step: self.max_step,
                    initial_step: self.initial_step,
                    max_steps: self.max_steps,
                    wall_clock_limit_s: self.wall_clock_limit_s,
                }
            }

            fn validate(&self) -> Result<(), $crate::integrate::SolverError> {
                $crate::integrate::dense::validate_implicit_options(
                    &self.shared(),
                    self.state_scales.as_deref(),
                    self.jacobian_max_age,
                    self.refactor_ratio,
                )
            }
        }
    };
}
pub(super) use implicit_options;

/// Declares an implicit method over its options type: the struct, `new` (which checks the
/// options), `options`, and the [`Integrator`](crate::integrate::Integrator) that runs the
/// calling module's `Method` (built by `Method::new(n, &options)`) on the shared loop.
macro_rules! implicit_method {
    ($(#[$meta:meta])* pub struct $name:ident($options:ty);) => {
        $(#[$meta])*
        #[derive(Debug, Clone)]
        pub struct $name {
            options: $options,
        }

        impl $name {
            /// Checks `options` and builds the method.
            ///
            /// # Errors
            /// [`SolverError::InvalidOption`](crate::integrate::SolverError::InvalidOption)
            /// naming the first option out of range.
            pub fn new(options: $options) -> Result<Self, $crate::integrate::SolverError> {
                options.validate()?;
                Ok(Self { options })
            }

            /// The options the method was built with.
            pub fn options(&self) -> &$options {
                &self.options
            }
        }

        impl $crate::integrate::Integrator for $name {
            fn solve<S, O>(
                &self,
                system: &S,
                problem: &$crate::integrate::Problem<'_>,
                sampling: &$crate::integrate::Sampling,
                observer: &mut O,
            ) -> Result<$crate::integrate::Solution, $crate::integrate::SolverError>
            where
                S: $crate::system::OdeSystem + ?Sized,
                O: $crate::integrate::Observer + ?Sized,
            {
                let options = &self.options;
                let n = problem.initial_state.len();
                $crate::integrate::dense::check_scale_count(options.state_scales.as_deref(), n)?;
                let mut method = Method::new(n, options);
                $crate::integrate::driver::drive(
                    &mut method,
                    $crate::integrate::driver::Limits::of(&options.shared()),
                    system,
                    problem,
                    sampling,
                    observer,
                )
            }
        }
    };
}
pub(super) use implicit_method;

/// Checks the options every implicit method has: those shared with [`AdaptiveOptions`], the
/// finite-difference scales, the Jacobian's largest age and the factorisation's reuse ratio.
pub(super) fn validate_implicit_options(
    shared: &AdaptiveOptions,
    state_scales: Option<&[f64]>,
    jacobian_max_age: usize,
    refactor_ratio: f64,
) -> Result<(), SolverError> {
    shared.validate()?;
    if let Some(&bad) = state_scales
        .unwrap_or_default()
        .iter()
        .find(|s| !(s.is_finite() && **s > 0.0))
    {
        return Err(SolverError::InvalidOption {
            name: "state_scales",
            value: bad,
            allowed: "finite and > 0, one per state",
        });
    }
    if jacobian_max_age == 0 {
        return Err(SolverError::InvalidOption {
            name: "jacobian_max_age",
            value: 0.0,
            allowed: ">= 1",
        });
    }
    if !(refactor_ratio.is_finite() && refactor_ratio >= 1.0) {
        return Err(SolverError::InvalidOption {
            name: "refactor_ratio",
            value: refactor_ratio,
            allowed: "finite and >= 1",
        });
    }
    Ok(())
}

/// Checks that the finite-difference scales, if given, number one per state of a problem with
/// `states` states (the options alone cannot know it).
pub(super) fn check_scale_count(
    state_scales: Option<&[f64]>,
    states: usize,
) -> Result<(), SolverError> {
    match state_scales {
        Some(scales) if scales.len() != states => Err(SolverError::InvalidOption {
            name: "state_scales",
            value: scales.len() as f64,
            allowed: "one scale per state",
        }),
        _ => Ok(()),
    }
}

/// The Jacobian `∂f/∂x` of the current step and the scratch to compute it.
#[derive(Debug, Clone)]
pub(super) struct JacobianWork {
    /// ∂fᵢ/∂xⱼ at `j·n + i` (column-major).
    pub(super) matrix: Vec<f64>,
    /// A supplied Jacobian, row-major, as [`OdeSystem::jacobian`] writes it.
    supplied: Vec<f64>,
    /// Finite-difference scales: column `j` is taken with a step `√ε·max(|xⱼ|, scaleⱼ)`.
    scales: Vec<f64>,
    probe_state: Vec<f64>,
    probe_slope: Vec<f64>,
}

impl JacobianWork {
    pub(super) fn new(n: usize, scales: Option<&[f64]>) -> Self {
        Self {
            matrix: vec![0.0; n * n],
            supplied: vec![0.0; n * n],
            scales: scales.map_or_else(|| vec![1.0; n], <[f64]>::to_vec),
            probe_state: vec![0.0; n],
            probe_slope: vec![0.0; n],
        }
    }

    /// The Jacobian at `(time, x)`: from the system when it supplies one, or else by forward
    /// differences (`n` evaluations, counted in `evaluations`) from `f0`, the derivative at
    /// `(time, x)` if known exactly, else evaluated here (one more). Returns whether it was
    /// supplied.
    ///
    /// `f0` must be `f(time, x)` to the last bit: a difference quotient divides its error by
    /// the perturbation (about 1e-8), so a slope that only satisfies a stage equation (the
    /// derived slope of an implicit method) would wreck the Jacobian.
    pub(super) fn evaluate<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        time: f64,
        x: &[f64],
        f0: Option<&[f64]>,
        evaluations: &mut usize,
    ) -> Result<bool, NonFinite> {
        // `max(1)`: a zero-sized system has no columns, and chunks may not be empty.
        let n = x.len().max(1);
        if system.jacobian(time, x, &mut self.supplied) {
            for (i, row) in self.supplied.chunks_exact(n).enumerate() {
                ensure_finite(row, time).map_err(|_| NonFinite { index: i, time })?;
                for (j, &value) in row.iter().enumerate() {
                    self.matrix[j * n + i] = value;
                }
            }
            return Ok(true);
        }
        let Self {
            matrix,
            supplied,
            scales,
            probe_state,
            probe_slope,
        } = self;
        // The unsupplied Jacobian's row-major buffer holds the reference derivative instead.
        let f0 = match f0 {
            Some(f0) => f0,
            None => {
                let reference = &mut supplied[..x.len()];
                system.rhs(time, x, reference);
                *evaluations += 1;
                ensure_finite(reference, time)?;
                &*reference
            }
        };
        probe_state.copy_from_slice(x);
        let root_epsilon = f64::EPSILON.sqrt();
        for (j, column) in matrix.chunks_exact_mut(n).enumerate() {
            let original = x[j];
            let perturbed = original + root_epsilon * original.abs().max(scales[j]);
            probe_state[j] = perturbed;
            // The step actually represented in floating point.
            let delta = perturbed - original;
            system.rhs(time, probe_state, probe_slope);
            *evaluations += 1;
            ensure_finite(probe_slope, time)?;
            probe_state[j] = original;
            let inverse = 1.0 / delta;
            for ((entry, &perturbed_slope), &slope0) in column.iter_mut().zip(&*probe_slope).zip(f0)
            {
                *entry = (perturbed_slope - slope0) * inverse;
            }
        }
        Ok(false)
    }
}

/// `W⁻¹` for `W = I − scale·J`, inverted in place by Gauss–Jordan elimination with partial
/// pivoting into a matrix allocated once: a factorisation and a solve allocate nothing.
///
/// The explicit inverse makes each solve one matrix–vector product down contiguous columns,
/// where a pair of triangular substitutions on a 14×14 matrix spends most of its time on the
/// set-up of 28 short, dependent column updates; the methods here solve three to eight times
/// per factorisation. Gauss–Jordan costs `n³` multiply–adds, every one in a full-length column
/// loop. A slightly inexact inverse is harmless to a W-method or to a simplified Newton
/// iteration: it is the exact inverse of `I − γhT` for a `T` near `J`.
#[derive(Debug, Clone)]
pub(super) struct IterationMatrix {
    n: usize,
    /// `W`, then `W⁻¹`, column-major.
    inverse: Vec<f64>,
    /// Row exchanged with row `k` at elimination step `k`.
    pivots: Vec<usize>,
    /// The pivot column's multipliers at the current elimination step.
    multipliers: Vec<f64>,
}

impl IterationMatrix {
    pub(super) fn new(n: usize) -> Self {
        Self {
            n,
            inverse: vec![0.0; n * n],
            pivots: (0..n).collect(),
            multipliers: vec![0.0; n],
        }
    }

    /// Inverts `I − scale·J` (`jacobian` column-major, n×n). `false` when it is singular to
    /// working precision or not finite.
    pub(super) fn factorise(&mut self, jacobian: &[f64], scale: f64) -> bool {
        let n = self.n;
        let Self {
            inverse,
            pivots,
            multipliers,
            ..
        } = self;
        for (w, &j) in inverse.iter_mut().zip(jacobian) {
            *w = -scale * j;
        }
        for k in 0..n {
            inverse[k * n + k] += 1.0;
        }
        if inverse.iter().any(|value| !value.is_finite()) {
            return false;
        }
        for k in 0..n {
            let column = &inverse[k * n..(k + 1) * n];
            let (mut pivot_row, mut largest) = (k, column[k].abs());
            for (i, value) in column.iter().enumerate().skip(k + 1) {
                if value.abs() > largest {
                    (pivot_row, largest) = (i, value.abs());
                }
            }
            pivots[k] = pivot_row;
            if pivot_row != k {
                for j in 0..n {
                    inverse.swap(j * n + k, j * n + pivot_row);
                }
            }
            let inverse_pivot = 1.0 / inverse[k * n + k];
            // A zero or subnormal pivot: singular to working precision.
            if largest == 0.0 || !inverse_pivot.is_finite() {
                return false;
            }
            multipliers.copy_from_slice(&inverse[k * n..(k + 1) * n]);
            multipliers[k] = 0.0;
            for (j, column) in inverse.chunks_exact_mut(n).enumerate() {
                if j == k {
                    for (entry, &m) in column.iter_mut().zip(&*multipliers) {
                        *entry = -m * inverse_pivot;
                    }
                    column[k] = inverse_pivot;
                } else {
                    let scaled = column[k] * inverse_pivot;
                    for (entry, &m) in column.iter_mut().zip(&*multipliers) {
                        *entry -= m * scaled;
                    }
                    column[k] = scaled;
                }
            }
        }
        // The rows were exchanged on the way: W⁻¹ has the columns exchanged back, in reverse.
        for k in (0..n).rev() {
            let pivot_row = pivots[k];
            if pivot_row != k {
                for i in 0..n {
                    inverse.swap(k * n + i, pivot_row * n + i);
                }
            }
        }
        inverse.iter().all(|value| value.is_finite())
    }

    /// Writes `W⁻¹·rhs` into `out`.
    pub(super) fn solve(&self, rhs: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        // `max(1)`: a zero-sized system has nothing to solve, and chunks may not be empty.
        for (column, &value) in self.inverse.chunks_exact(self.n.max(1)).zip(rhs) {
            for (entry, &w) in out.iter_mut().zip(column) {
                *entry += value * w;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// `I − J` for a row-major `W`, as the column-major Jacobian that `factorise` takes.
    fn jacobian_for(w: &[f64], n: usize) -> Vec<f64> {
        let mut jacobian = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let identity = if i == j { 1.0 } else { 0.0 };
                jacobian[j * n + i] = identity - w[i * n + j];
            }
        }
        jacobian
    }

    #[test]
    fn the_iteration_matrix_solves_systems_that_need_pivoting() {
        // A zero in the top-left corner: no solution without a row exchange.
        let n = 3;
        let w = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 4.0, -1.0, 3.0];
        let mut matrix = IterationMatrix::new(n);
        assert!(matrix.factorise(&jacobian_for(&w, n), 1.0));
        let x = [1.0, -2.0, 0.5];
        let b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| w[i * n + j] * x[j]).sum())
            .collect();
        let mut out = vec![0.0; n];
        matrix.solve(&b, &mut out);
        for (got, want) in out.iter().zip(x) {
            assert!((got - want).abs() < 1e-14, "{out:?}");
        }

        // A 14×14 pseudo-random matrix with a weak diagonal: W·W⁻¹ = I, column by column,
        // against nalgebra's own LU solve.
        let n = 14;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut random = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let w: Vec<f64> = (0..n * n).map(|_| random()).collect();
        let mut matrix = IterationMatrix::new(n);
        assert!(matrix.factorise(&jacobian_for(&w, n), 1.0));
        let reference = DMatrix::from_row_slice(n, n, &w).lu();
        for j in 0..n {
            let unit: Vec<f64> = (0..n).map(|i| if i == j { 1.0 } else { 0.0 }).collect();
            let mut column = vec![0.0; n];
            matrix.solve(&unit, &mut column);
            let expected = reference
                .solve(&DVector::from_column_slice(&unit))
                .unwrap_or_else(|| DVector::zeros(n));
            for i in 0..n {
                let product: f64 = (0..n).map(|k| w[i * n + k] * column[k]).sum();
                let identity = if i == j { 1.0 } else { 0.0 };
                assert!((product - identity).abs() < 1e-11, "({i}, {j}): {product}");
                assert!((column[i] - expected[i]).abs() < 1e-10);
            }
        }

        // Singular: W = I − J = 0; and a NaN in J.
        let identity: Vec<f64> = (0..9).map(|k| if k % 4 == 0 { 1.0 } else { 0.0 }).collect();
        let mut matrix = IterationMatrix::new(3);
        assert!(!matrix.factorise(&identity, 1.0));
        let mut nan = identity.clone();
        nan[1] = f64::NAN;
        assert!(!matrix.factorise(&nan, 1.0));
    }
}
