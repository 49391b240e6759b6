//! The dense inverse of the iteration matrix: Gauss–Jordan elimination with partial pivoting,
//! four columns at a time.

use wide::f64x4;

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
pub(crate) struct DenseInverse {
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
    pub(crate) fn new(n: usize) -> Self {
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
    pub(crate) fn factorise(&mut self, jacobian: &[f64], scale: f64) -> bool {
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
    pub(crate) fn solve(&self, rhs: &[f64], out: &mut [f64]) {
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
    pub(crate) fn solve_many(&self, rhs: &[f64], out: &mut [f64]) {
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
