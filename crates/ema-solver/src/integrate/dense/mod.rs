//! The linear algebra of the implicit methods: the Jacobian (exact from
//! [`OdeSystem::jacobian`] or by forward differences) and the iteration matrix
//! `W = I − γ·h·J`, inverted in place by Gauss–Jordan elimination with partial pivoting, or
//! for a large system with few couplings factorised by a sparse LU (the `sparse` module).

use super::sparse::SparseLu;
use super::{AdaptiveOptions, NonFinite, SolverError, ensure_finite};
use crate::system::OdeSystem;
use wide::f64x4;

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
            /// How `W = I − γhJ` is solved with: dense or sparse, or chosen from the size
            /// and the first Jacobian's structure
            /// ([`LinearSolver::Automatic`](crate::integrate::LinearSolver::Automatic)).
            pub linear_solver: $crate::integrate::LinearSolver,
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
                    linear_solver: $crate::integrate::LinearSolver::Automatic,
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
    ($(#[$meta:meta])* pub struct $name:ident($options:ty) -> $stepper:ident;) => {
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

        $crate::integrate::resume::resumable_wrapper! {
            /// The method started (see [`Resumable`](crate::integrate::Resumable)).
            pub struct $stepper($crate::integrate::driver::AdaptiveStepper<Method>);
        }

        impl $crate::integrate::Integrator for $name {
            type Stepper = $stepper;

            fn start<S: $crate::system::OdeSystem + ?Sized>(
                &self,
                system: &S,
                start: $crate::integrate::Start<'_>,
            ) -> Result<$stepper, $crate::integrate::SolverError> {
                let options = &self.options;
                let n = start.state.len();
                $crate::integrate::dense::check_scale_count(options.state_scales.as_deref(), n)?;
                $crate::integrate::driver::AdaptiveStepper::start(
                    Method::new(n, options),
                    $crate::integrate::driver::Limits::of(&options.shared()),
                    system,
                    start,
                )
                .map($stepper)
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

/// How the implicit methods solve with the iteration matrix `W = I − γhJ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// The dense inverse for fewer than [`SPARSE_MIN_STATES`] states or when more than
    /// [`SPARSE_MAX_DENSITY`] of the first Jacobian's entries are non-zero; the sparse LU
    /// otherwise. [`Statistics::sparse_factorisations`](super::Statistics) says which ran.
    #[default]
    Automatic,
    /// `W⁻¹` by Gauss–Jordan elimination: a solve is one matrix–vector product.
    Dense,
    /// faer's sparse LU over the structure of the Jacobians seen.
    Sparse,
}

/// The fewest states for which [`LinearSolver::Automatic`] takes the sparse LU: below it the
/// dense inverse was faster on every design measured (docs/performance.md).
pub const SPARSE_MIN_STATES: usize = 40;

/// The largest fraction of non-zero Jacobian entries for which [`LinearSolver::Automatic`]
/// takes the sparse LU.
pub const SPARSE_MAX_DENSITY: f64 = 0.25;

/// `W = I − scale·J` factorised for the implicit methods, dense or sparse as its
/// [`LinearSolver`] says (the choice made at the first factorisation, then kept).
#[derive(Debug, Clone)]
pub(super) struct IterationMatrix {
    n: usize,
    choice: LinearSolver,
    kind: Factors,
}

#[derive(Debug, Clone)]
enum Factors {
    /// Not yet factorised: the automatic choice needs the first Jacobian.
    Undecided,
    Dense(DenseInverse),
    Sparse(Box<SparseLu>),
}

impl IterationMatrix {
    pub(super) fn new(n: usize, choice: LinearSolver) -> Self {
        Self {
            n,
            choice,
            kind: Factors::Undecided,
        }
    }

    /// Factorises `I − scale·J` (`jacobian` column-major, n×n). `false` when it is singular
    /// to working precision or not finite.
    pub(super) fn factorise(&mut self, jacobian: &[f64], scale: f64) -> bool {
        if matches!(self.kind, Factors::Undecided) {
            let sparse = match self.choice {
                LinearSolver::Dense => false,
                LinearSolver::Sparse => true,
                LinearSolver::Automatic => {
                    self.n >= SPARSE_MIN_STATES
                        && SparseLu::density(jacobian, self.n) <= SPARSE_MAX_DENSITY
                }
            };
            self.kind = if sparse {
                Factors::Sparse(Box::new(SparseLu::new(self.n)))
            } else {
                Factors::Dense(DenseInverse::new(self.n))
            };
        }
        match &mut self.kind {
            Factors::Undecided => false,
            Factors::Dense(dense) => dense.factorise(jacobian, scale),
            Factors::Sparse(sparse) => sparse.factorise(jacobian, scale),
        }
    }

    /// Writes `W⁻¹·rhs` into `out` (NaN before a factorisation).
    pub(super) fn solve(&mut self, rhs: &[f64], out: &mut [f64]) {
        match &mut self.kind {
            Factors::Undecided => out.fill(f64::NAN),
            Factors::Dense(dense) => dense.solve(rhs, out),
            Factors::Sparse(sparse) => sparse.solve(rhs, out),
        }
    }

    /// Writes `W⁻¹·rhsₖ` into `outₖ` for the `rhs.len()/n` vectors `rhsₖ` laid one after the
    /// other (the sensitivities' right-hand sides): each entry as [`Self::solve`] gives it.
    pub(super) fn solve_many(&mut self, rhs: &[f64], out: &mut [f64]) {
        match &mut self.kind {
            Factors::Undecided => out.fill(f64::NAN),
            Factors::Dense(dense) => dense.solve_many(rhs, out),
            Factors::Sparse(sparse) => {
                let n = self.n.max(1);
                for (rhs, out) in rhs.chunks_exact(n).zip(out.chunks_exact_mut(n)) {
                    sparse.solve(rhs, out);
                }
            }
        }
    }

    /// Whether the factorisations are the sparse LU's.
    pub(super) fn is_sparse(&self) -> bool {
        matches!(self.kind, Factors::Sparse(_))
    }
}

/// `W⁻¹` for `W = I − scale·J`, inverted in place by Gauss–Jordan elimination with partial
/// pivoting into a matrix allocated once: a factorisation and a solve allocate nothing.
///
/// The explicit inverse makes each solve one matrix–vector product, where a pair of triangular
/// substitutions on a 14×14 matrix spends most of its time on the set-up of 28 short,
/// dependent column updates; the methods here solve three to eight times per factorisation.
/// Gauss–Jordan costs `n³` multiply–adds. A slightly inexact inverse is harmless to a W-method
/// or to a simplified Newton iteration: it is the exact inverse of `I − γhT` for a `T` near `J`.
///
/// The matrix is stored in blocks of four consecutive rows of one column (the last block
/// padded with zeros), each a SIMD vector: the inner loops of both kernels run over whole
/// blocks, with no remainder loop, no bounds check and no reliance on the auto-vectoriser,
/// which left these two loops, the implicit methods' hottest, scalar on a row-by-row layout
/// (docs/performance.md has the measurement). Each entry sees the same operations in the same order as in the plain column
/// layout, with no fused multiply–add, so the results are the same to the bit.
#[derive(Debug, Clone)]
pub(super) struct DenseInverse {
    n: usize,
    /// `W`, then `W⁻¹`: entry `(i, j)` is lane `i % 4` of block `(i / 4)·n + j`.
    blocks: Vec<f64x4>,
    /// Row exchanged with row `k` at elimination step `k`.
    pivots: Vec<usize>,
    /// The pivot column's multipliers at the current elimination step, in blocks.
    multipliers: Vec<f64x4>,
    /// Row `k` divided by the pivot at the current elimination step.
    scaled_row: Vec<f64>,
}

/// Rows per block of [`DenseInverse`].
const LANES: usize = 4;

impl DenseInverse {
    pub(super) fn new(n: usize) -> Self {
        let chunks = n.div_ceil(LANES);
        Self {
            n,
            blocks: vec![f64x4::ZERO; chunks * n],
            pivots: (0..n).collect(),
            multipliers: vec![f64x4::ZERO; chunks],
            scaled_row: vec![0.0; n],
        }
    }

    /// Inverts `I − scale·J` (`jacobian` column-major, n×n). `false` when it is singular to
    /// working precision or not finite.
    pub(super) fn factorise(&mut self, jacobian: &[f64], scale: f64) -> bool {
        let n = self.n;
        if n == 0 {
            return true;
        }
        let Self {
            blocks,
            pivots,
            multipliers,
            scaled_row,
            ..
        } = self;
        for (c, chunk) in blocks.chunks_exact_mut(n).enumerate() {
            for (j, (block, column)) in chunk.iter_mut().zip(jacobian.chunks_exact(n)).enumerate() {
                let mut lanes = [0.0; LANES];
                for (lane, (entry, &value)) in lanes
                    .iter_mut()
                    .zip(column.iter().skip(c * LANES))
                    .enumerate()
                {
                    *entry = -scale * value;
                    if c * LANES + lane == j {
                        *entry += 1.0;
                    }
                }
                *block = f64x4::new(lanes);
            }
        }
        if !all_finite(blocks) {
            return false;
        }
        for k in 0..n {
            let (pivot_chunk, pivot_lane) = (k / LANES, k % LANES);
            let mut pivot_row = k;
            let mut largest = lane(blocks, n, k, k).abs();
            for i in k + 1..n {
                let value = lane(blocks, n, i, k).abs();
                if value > largest {
                    (pivot_row, largest) = (i, value);
                }
            }
            pivots[k] = pivot_row;
            if pivot_row != k {
                exchange_rows(blocks, n, k, pivot_row);
            }
            let inverse_pivot = 1.0 / lane(blocks, n, k, k);
            // A zero or subnormal pivot: singular to working precision.
            if largest == 0.0 || !inverse_pivot.is_finite() {
                return false;
            }
            for (multiplier, chunk) in multipliers.iter_mut().zip(blocks.chunks_exact(n)) {
                *multiplier = chunk[k];
            }
            multipliers[pivot_chunk].as_mut_array()[pivot_lane] = 0.0;
            let pivot_blocks = &blocks[pivot_chunk * n..(pivot_chunk + 1) * n];
            for (scaled, block) in scaled_row.iter_mut().zip(pivot_blocks) {
                *scaled = block.as_array()[pivot_lane] * inverse_pivot;
            }
            // Every column loses its multiple of the pivot row (row k itself is untouched:
            // its multiplier is zero), then the pivot column becomes the inverse's.
            let negative_pivot = f64x4::splat(-inverse_pivot);
            for (chunk, &multiplier) in blocks.chunks_exact_mut(n).zip(&*multipliers) {
                for (block, &scaled) in chunk.iter_mut().zip(&*scaled_row) {
                    *block -= multiplier * f64x4::splat(scaled);
                }
                // `−m·p` as `m·(−p)`: the same product to the bit.
                chunk[k] = multiplier * negative_pivot;
            }
            let pivot_blocks = &mut blocks[pivot_chunk * n..(pivot_chunk + 1) * n];
            for (block, &scaled) in pivot_blocks.iter_mut().zip(&*scaled_row) {
                block.as_mut_array()[pivot_lane] = scaled;
            }
            pivot_blocks[k].as_mut_array()[pivot_lane] = inverse_pivot;
        }
        // The rows were exchanged on the way: W⁻¹ has the columns exchanged back, in reverse.
        for k in (0..n).rev() {
            let pivot_row = pivots[k];
            if pivot_row != k {
                for chunk in blocks.chunks_exact_mut(n) {
                    chunk.swap(k, pivot_row);
                }
            }
        }
        all_finite(blocks)
    }

    /// Writes `W⁻¹·rhs` into `out`.
    pub(super) fn solve(&self, rhs: &[f64], out: &mut [f64]) {
        // `max(1)`: a zero-sized system has nothing to solve, and chunks may not be empty.
        let n = self.n.max(1);
        // Two blocks of rows at a time, so that two independent sums are in flight (one alone
        // waits on its own additions); each entry is still summed in column order.
        let mut pairs = self.blocks.chunks_exact(2 * n);
        let mut rows = out.chunks_mut(2 * LANES);
        for (pair, out_rows) in pairs.by_ref().zip(rows.by_ref()) {
            let (first, second) = pair.split_at(n);
            let (mut upper, mut lower) = (f64x4::ZERO, f64x4::ZERO);
            for ((&a, &b), &value) in first.iter().zip(second).zip(rhs) {
                let value = f64x4::splat(value);
                upper += value * a;
                lower += value * b;
            }
            // Copied as one array, not through a chained iterator: the compiler does not always
            // unroll the chain's eight steps (it did not behind the dispatch over dense and
            // sparse factors, 200 instructions more a solve).
            let mut sums = [0.0; 2 * LANES];
            sums[..LANES].copy_from_slice(upper.as_array());
            sums[LANES..].copy_from_slice(lower.as_array());
            let rows = out_rows.len();
            out_rows.copy_from_slice(&sums[..rows]);
        }
        // An odd block of rows left: its rows are the rest of `out`.
        if let Some(out_rows) = rows.next() {
            let mut sum = f64x4::ZERO;
            for (&block, &value) in pairs.remainder().iter().zip(rhs) {
                sum += f64x4::splat(value) * block;
            }
            for (entry, &lane) in out_rows.iter_mut().zip(sum.as_array()) {
                *entry = lane;
            }
        }
    }
}

impl DenseInverse {
    /// As [`Self::solve`] for the vectors laid one after the other in `rhs`, four at a time:
    /// each block of `W⁻¹` is loaded once for the four, and every entry is summed in column
    /// order as [`Self::solve`] sums it, so the results are its own to the bit.
    pub(super) fn solve_many(&self, rhs: &[f64], out: &mut [f64]) {
        let n = self.n.max(1);
        let vectors = rhs.len() / n;
        let mut first = 0;
        while first + LANES <= vectors {
            let rhs = &rhs[first * n..(first + LANES) * n];
            let (a, rest) = rhs.split_at(n);
            let (b, rest) = rest.split_at(n);
            let (c, d) = rest.split_at(n);
            for (block, rows) in self.blocks.chunks_exact(n).enumerate() {
                let mut sums = [f64x4::ZERO; LANES];
                for (column, &entry) in rows.iter().enumerate() {
                    sums[0] += f64x4::splat(a[column]) * entry;
                    sums[1] += f64x4::splat(b[column]) * entry;
                    sums[2] += f64x4::splat(c[column]) * entry;
                    sums[3] += f64x4::splat(d[column]) * entry;
                }
                for (k, sum) in sums.iter().enumerate() {
                    let start = (first + k) * n + block * LANES;
                    let end = ((first + k) * n + n).min(start + LANES);
                    for (entry, &lane) in out[start..end].iter_mut().zip(sum.as_array()) {
                        *entry = lane;
                    }
                }
            }
            first += LANES;
        }
        for k in first..vectors {
            self.solve(&rhs[k * n..(k + 1) * n], &mut out[k * n..(k + 1) * n]);
        }
    }
}

/// Entry `(row, column)` of a block matrix of `n` columns.
#[inline(always)]
fn lane(blocks: &[f64x4], n: usize, row: usize, column: usize) -> f64 {
    blocks[(row / LANES) * n + column].as_array()[row % LANES]
}

/// Exchanges rows `a` and `b` of a block matrix of `n` columns.
fn exchange_rows(blocks: &mut [f64x4], n: usize, a: usize, b: usize) {
    let (lane_a, lane_b) = (a % LANES, b % LANES);
    let (chunk_a, chunk_b) = (a / LANES, b / LANES);
    if chunk_a == chunk_b {
        for block in &mut blocks[chunk_a * n..(chunk_a + 1) * n] {
            block.as_mut_array().swap(lane_a, lane_b);
        }
        return;
    }
    let (low, high) = (chunk_a.min(chunk_b), chunk_a.max(chunk_b));
    let (before, after) = blocks.split_at_mut(high * n);
    let (low_lane, high_lane) = if chunk_a < chunk_b {
        (lane_a, lane_b)
    } else {
        (lane_b, lane_a)
    };
    for (low_block, high_block) in before[low * n..(low + 1) * n]
        .iter_mut()
        .zip(&mut after[..n])
    {
        core::mem::swap(
            &mut low_block.as_mut_array()[low_lane],
            &mut high_block.as_mut_array()[high_lane],
        );
    }
}

/// Whether every entry of `blocks` is finite: `x·0` is zero for a finite `x` and NaN for
/// an infinite or NaN one, so the sum of the products is zero exactly when all are finite.
fn all_finite(blocks: &[f64x4]) -> bool {
    let mut sum = f64x4::ZERO;
    for &block in blocks {
        sum += block * f64x4::ZERO;
    }
    sum.as_array().iter().all(|&lane| lane == 0.0)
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
        let mut matrix = DenseInverse::new(n);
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

        // Pseudo-random matrices with a weak diagonal, so that rows are exchanged within and
        // across blocks of four, of sizes below, at and past a block's: W·W⁻¹ = I, column by
        // column, against nalgebra's own LU solve.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut random = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in [1, 2, 4, 5, 8, 14, 17] {
            let w: Vec<f64> = (0..n * n).map(|_| random()).collect();
            let mut matrix = DenseInverse::new(n);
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
                    assert!(
                        (product - identity).abs() < 1e-11,
                        "n {n} ({i}, {j}): {product}"
                    );
                    assert!((column[i] - expected[i]).abs() < 1e-10, "n {n}");
                }
            }
        }

        // Singular: W = I − J = 0; and a NaN in J.
        let identity: Vec<f64> = (0..9).map(|k| if k % 4 == 0 { 1.0 } else { 0.0 }).collect();
        let mut matrix = DenseInverse::new(3);
        assert!(!matrix.factorise(&identity, 1.0));
        let mut nan = identity.clone();
        nan[1] = f64::NAN;
        assert!(!matrix.factorise(&nan, 1.0));
    }
}
