//! Small dense kernels behind the analyses: balancing, Householder reduction to upper
//! Hessenberg form, and the O(n²) complex Hessenberg solve.
//!
//! They are written out here rather than taken from faer because the frequency response needs
//! the orthogonal factor applied to B and C (not formed), and a solve of `(sI − H) x = b`
//! that exploits the Hessenberg structure; faer 0.24 exposes the reduction only through its
//! low-level blocked API. The matrices of an actuator model are small (tens of states), where
//! these unblocked loops are as fast as anything.

use faer::{Mat, c64};

/// A row-major dense real matrix (row operations dominate the kernels below).
#[derive(Clone, Debug)]
pub(crate) struct Dense {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<f64>,
}

impl Dense {
    pub fn from_mat(m: &Mat<f64>) -> Self {
        let (rows, cols) = (m.nrows(), m.ncols());
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            for j in 0..cols {
                data.push(m[(i, j)]);
            }
        }
        Self { rows, cols, data }
    }

    #[inline]
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }

    #[inline]
    pub fn at_mut(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.data[i * self.cols + j]
    }

    /// Frobenius norm.
    pub fn norm(&self) -> f64 {
        self.data.iter().map(|v| v * v).sum::<f64>().sqrt()
    }
}

/// Diagonal similarity `A ← D⁻¹ A D` with `D` a vector of powers of two, chosen so that each
/// state's row and column (off-diagonal) have comparable norms (Parlett–Reinsch, as LAPACK's
/// `gebal` without permutations). Returns `D`.
///
/// Why: an actuator model mixes micrometres, amperes and kilonewtons, so entries of A span
/// many decades. Orthogonal algorithms are backward stable relative to ‖A‖, which on an
/// unbalanced A swamps the small entries; balancing shrinks ‖A‖ without changing eigenvalues
/// or transfer functions, and powers of two make it exact in floating point.
pub(crate) fn balance(a: &mut Dense) -> Vec<f64> {
    const RADIX: f64 = 2.0;
    const MAX_SWEEPS: usize = 100;
    let n = a.rows;
    let mut scale = vec![1.0; n];
    for _ in 0..MAX_SWEEPS {
        let mut converged = true;
        for (i, scale_i) in scale.iter_mut().enumerate() {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in (0..n).filter(|&j| j != i) {
                c += a.at(j, i).abs();
                r += a.at(i, j).abs();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let total = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            while c < g && f < 1e150 {
                f *= RADIX;
                c *= RADIX * RADIX;
            }
            g = r * RADIX;
            while c > g && f > 1e-150 {
                f /= RADIX;
                c /= RADIX * RADIX;
            }
            if (c + r) / f < 0.95 * total {
                converged = false;
                *scale_i *= f;
                for j in 0..n {
                    *a.at_mut(i, j) /= f;
                    *a.at_mut(j, i) *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    scale
}

/// Reduces `h` (n×n) in place to upper Hessenberg form `H = Qᵀ A Q` by Householder
/// reflections, applying `Qᵀ` to the rows of `b` (n×m) and `Q` to the columns of `c` (p×n),
/// so that `C (sI − A)⁻¹ B = (C Q) (sI − H)⁻¹ (Qᵀ B)` for every s. `Q` itself is never formed.
pub(crate) fn hessenberg(h: &mut Dense, b: &mut Dense, c: &mut Dense) {
    let n = h.rows;
    let mut v = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        // Reflector that maps H[k+1.., k] onto a multiple of e1.
        let len = n - k - 1;
        let alpha = (k + 1..n).map(|i| h.at(i, k).powi(2)).sum::<f64>().sqrt();
        if alpha == 0.0 {
            continue;
        }
        let x0 = h.at(k + 1, k);
        for (l, i) in (k + 1..n).enumerate() {
            v[l] = h.at(i, k);
        }
        // Adding with the sign of x0 avoids cancellation in v[0].
        v[0] = x0 + alpha.copysign(x0);
        let vtv: f64 = v[..len].iter().map(|x| x * x).sum();
        if vtv == 0.0 {
            continue;
        }
        let beta = 2.0 / vtv;
        let v = &v[..len];

        // Left: rows k+1.. of H (columns k..) and of B.
        apply_left(h, k + 1, k, v, beta);
        apply_left(b, k + 1, 0, v, beta);
        // The reflector zeroes H[k+2.., k] in exact arithmetic; make it exact.
        *h.at_mut(k + 1, k) = -alpha.copysign(x0);
        for i in k + 2..n {
            *h.at_mut(i, k) = 0.0;
        }
        // Right: columns k+1.. of H (all rows) and of C.
        apply_right(h, k + 1, v, beta);
        apply_right(c, k + 1, v, beta);
    }
}

/// `M[r0.., c0..] ← (I − β v vᵀ) M[r0.., c0..]`.
fn apply_left(m: &mut Dense, r0: usize, c0: usize, v: &[f64], beta: f64) {
    for j in c0..m.cols {
        let s: f64 = v
            .iter()
            .enumerate()
            .map(|(l, vl)| vl * m.at(r0 + l, j))
            .sum();
        if s != 0.0 {
            let s = beta * s;
            for (l, vl) in v.iter().enumerate() {
                *m.at_mut(r0 + l, j) -= s * vl;
            }
        }
    }
}

/// `M[.., c0..] ← M[.., c0..] (I − β v vᵀ)`.
fn apply_right(m: &mut Dense, c0: usize, v: &[f64], beta: f64) {
    for i in 0..m.rows {
        let row = &mut m.data[i * m.cols + c0..i * m.cols + c0 + v.len()];
        let s: f64 = row.iter().zip(v).map(|(x, vl)| x * vl).sum();
        if s != 0.0 {
            let s = beta * s;
            for (x, vl) in row.iter_mut().zip(v) {
                *x -= s * vl;
            }
        }
    }
}

/// Solves `(s I − H) x = rhs` for upper Hessenberg `H` by Gaussian elimination with partial
/// pivoting, which on a Hessenberg matrix only ever compares and combines adjacent rows:
/// O(n²) work instead of the O(n³) of a general LU. `work` is scratch of length n².
///
/// Returns `None` when a pivot is at rounding level (`≤ n·ε·(‖H‖_F + |s|)`), i.e. `s` is an
/// eigenvalue of H to working precision.
pub(crate) fn hessenberg_solve(
    h: &Dense,
    h_norm: f64,
    s: c64,
    rhs: &mut [c64],
    work: &mut Vec<c64>,
) -> Option<()> {
    let n = h.rows;
    work.clear();
    work.resize(n * n, c64::new(0.0, 0.0));
    for i in 0..n {
        // Columns left of the subdiagonal are zero and never read.
        for j in i.saturating_sub(1)..n {
            work[i * n + j] = c64::new(-h.at(i, j), 0.0);
        }
        work[i * n + i] += s;
    }
    let tolerance = (n as f64) * f64::EPSILON * (h_norm + s.norm());
    for k in 0..n {
        if k + 1 < n {
            let below = work[(k + 1) * n + k];
            if below.norm() > work[k * n + k].norm() {
                for j in k..n {
                    work.swap(k * n + j, (k + 1) * n + j);
                }
                rhs.swap(k, k + 1);
            }
        }
        let pivot = work[k * n + k];
        // Written so that a NaN pivot also counts as singular.
        if !pivot.norm().is_finite() || pivot.norm() <= tolerance {
            return None;
        }
        if k + 1 < n {
            let factor = work[(k + 1) * n + k] / pivot;
            if factor != c64::new(0.0, 0.0) {
                for j in k + 1..n {
                    let upper = work[k * n + j];
                    work[(k + 1) * n + j] -= factor * upper;
                }
                let top = rhs[k];
                rhs[k + 1] -= factor * top;
            }
        }
    }
    for k in (0..n).rev() {
        let mut sum = rhs[k];
        for j in k + 1..n {
            sum -= work[k * n + j] * rhs[j];
        }
        rhs[k] = sum / work[k * n + k];
    }
    rhs.iter()
        .all(|x| x.re.is_finite() && x.im.is_finite())
        .then_some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pseudo_random(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn hessenberg_is_hessenberg_and_similar() {
        let n = 7;
        let mut seed = 3;
        let a = Dense {
            rows: n,
            cols: n,
            data: (0..n * n).map(|_| pseudo_random(&mut seed)).collect(),
        };
        let mut h = a.clone();
        // With B = I and C = I, the transformed matrices are Qᵀ and Q.
        let identity = |n: usize| Dense {
            rows: n,
            cols: n,
            data: (0..n * n)
                .map(|k| if k / n == k % n { 1.0 } else { 0.0 })
                .collect(),
        };
        let mut qt = identity(n);
        let mut q = identity(n);
        hessenberg(&mut h, &mut qt, &mut q);
        for i in 0..n {
            for j in 0..i.saturating_sub(1) {
                assert_eq!(h.at(i, j), 0.0);
            }
        }
        // Q H Qᵀ reproduces A.
        for i in 0..n {
            for j in 0..n {
                let mut sum = 0.0;
                for k in 0..n {
                    for l in 0..n {
                        sum += q.at(i, k) * h.at(k, l) * qt.at(l, j);
                    }
                }
                assert!((sum - a.at(i, j)).abs() < 1e-14, "{sum} vs {}", a.at(i, j));
            }
        }
    }

    #[test]
    fn hessenberg_solve_pivots_past_a_zero_diagonal() {
        // s = 0, H = [[0, 1, 2], [1, 0, 3], [0, 4, 5]]: the first pivot of −H is 0, so
        // only the row swap makes the elimination possible.
        let h = Dense {
            rows: 3,
            cols: 3,
            data: vec![0.0, 1.0, 2.0, 1.0, 0.0, 3.0, 0.0, 4.0, 5.0],
        };
        let x_true = [c64::new(1.0, -2.0), c64::new(0.5, 0.0), c64::new(-3.0, 1.0)];
        // rhs = −H x
        let mut rhs: Vec<c64> = (0..3)
            .map(|i| {
                (0..3)
                    .map(|j| x_true[j] * -h.at(i, j))
                    .fold(c64::new(0.0, 0.0), |a, b| a + b)
            })
            .collect();
        let mut work = Vec::new();
        hessenberg_solve(&h, h.norm(), c64::new(0.0, 0.0), &mut rhs, &mut work).unwrap();
        for (x, t) in rhs.iter().zip(&x_true) {
            assert!((x - t).norm() < 1e-14, "{x} vs {t}");
        }
        // At an eigenvalue the solve reports singularity: H' = [[1, 0], [0, 2]] at s = 2.
        let diag = Dense {
            rows: 2,
            cols: 2,
            data: vec![1.0, 0.0, 0.0, 2.0],
        };
        let mut rhs = vec![c64::new(1.0, 0.0); 2];
        assert!(
            hessenberg_solve(&diag, diag.norm(), c64::new(2.0, 0.0), &mut rhs, &mut work).is_none()
        );
    }

    #[test]
    fn balancing_evens_out_a_badly_scaled_matrix() {
        let mut a = Dense {
            rows: 2,
            cols: 2,
            data: vec![-1.0, 1e8, -1e-8, -2.0],
        };
        let before = a.norm();
        let d = balance(&mut a);
        assert!(a.norm() < 10.0 && before > 1e7, "{a:?}");
        // Exact similarity: A'[0][1] = A[0][1] d1 / d0.
        assert_eq!(a.at(0, 1), 1e8 * d[1] / d[0]);
        assert_eq!(a.at(0, 0), -1.0);
    }
}
