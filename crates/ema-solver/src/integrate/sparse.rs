//! The iteration matrix `W = I − γ·h·J` of a large system whose states couple to few others,
//! factorised by faer's sparse LU (a fill-reducing column order, partial pivoting by rows).
//!
//! A model of many drive chains couples each chain's states to its own and to its surface's:
//! ten chains on five surfaces have 130 states and about 1 400 of 16 900 Jacobian entries
//! non-zero, and a dense factorisation spends `n³` on zeros. The structure is learned from the
//! Jacobians themselves, as the union of the entries ever seen non-zero (the diagonal always):
//! an entry that is zero at one state (a contact inside its clearance) and not at the next
//! extends the structure, and the symbolic analysis is redone, once. The numeric factors, the
//! symbolic analysis and the scratch are kept between factorisations, so a factorisation and a
//! solve allocate nothing once the structure has settled.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::lu::{LuRef, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// `W = I − scale·J` factorised as `P·W·Q = L·U` over the structure of the Jacobians seen.
pub(super) struct SparseLu {
    n: usize,
    /// Column `j`'s rows are `row_indices[column_starts[j]..column_starts[j + 1]]`, ascending.
    column_starts: Vec<usize>,
    row_indices: Vec<usize>,
    /// `W`'s entries in the structure's order.
    values: Vec<f64>,
    /// The analysis of the current structure (`None` until the first factorisation and after
    /// the structure grew).
    symbolic: Option<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    /// Scratch for a numeric factorisation and for a solve of one right-hand side.
    scratch: MemBuffer,
    /// Whether `numeric` holds the factors of the current `W`.
    factorised: bool,
}

impl core::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SparseLu")
            .field("n", &self.n)
            .field("entries", &self.row_indices.len())
            .field("analysed", &self.symbolic.is_some())
            .field("factorised", &self.factorised)
            .finish()
    }
}

impl Clone for SparseLu {
    /// A copy of the structure and the analysis; the factors are made again by the copy's
    /// first factorisation.
    fn clone(&self) -> Self {
        Self {
            n: self.n,
            column_starts: self.column_starts.clone(),
            row_indices: self.row_indices.clone(),
            values: self.values.clone(),
            symbolic: self.symbolic.clone(),
            numeric: NumericLu::new(),
            scratch: MemBuffer::new(StackReq::EMPTY),
            factorised: false,
        }
    }
}

impl SparseLu {
    /// An empty structure for `n` states: the first factorisation learns it.
    pub(super) fn new(n: usize) -> Self {
        Self {
            n,
            column_starts: vec![0; n + 1],
            row_indices: Vec::new(),
            values: Vec::new(),
            symbolic: None,
            numeric: NumericLu::new(),
            scratch: MemBuffer::new(StackReq::EMPTY),
            factorised: false,
        }
    }

    /// The fraction of `J`'s entries (column-major, n×n) that are non-zero or on the diagonal.
    pub(super) fn density(jacobian: &[f64], n: usize) -> f64 {
        if n == 0 {
            return 0.0;
        }
        let stored = jacobian
            .chunks_exact(n)
            .enumerate()
            .map(|(j, column)| {
                column
                    .iter()
                    .enumerate()
                    .filter(|&(i, &value)| i == j || value != 0.0)
                    .count()
            })
            .sum::<usize>();
        stored as f64 / (n * n) as f64
    }

    /// Factorises `I − scale·J` (`jacobian` column-major, n×n). `false` when `W` is not
    /// finite or singular to working precision.
    pub(super) fn factorise(&mut self, jacobian: &[f64], scale: f64) -> bool {
        self.factorised = false;
        let n = self.n;
        if n == 0 {
            self.factorised = true;
            return true;
        }
        if jacobian.len() != n * n {
            return false;
        }
        if !self.covers(jacobian) {
            self.learn(jacobian);
        }
        for (j, column) in jacobian.chunks_exact(n).enumerate() {
            let (start, end) = (self.column_starts[j], self.column_starts[j + 1]);
            for (value, &i) in self.values[start..end]
                .iter_mut()
                .zip(&self.row_indices[start..end])
            {
                *value = -scale * column[i] + if i == j { 1.0 } else { 0.0 };
            }
        }
        if !self.values.iter().all(|value| value.is_finite()) {
            return false;
        }
        if self.symbolic.is_none() && !self.analyse() {
            return false;
        }
        let Some(symbolic) = self.symbolic.as_ref() else {
            return false;
        };
        let structure = SymbolicSparseColMatRef::new_checked(
            n,
            n,
            &self.column_starts,
            None,
            &self.row_indices,
        );
        let matrix = SparseColMatRef::new(structure, &self.values);
        let factors = symbolic.factorize_numeric_lu(
            &mut self.numeric,
            matrix,
            Par::Seq,
            MemStack::new(&mut self.scratch),
            Default::default(),
        );
        if factors.is_err() {
            return false;
        }
        self.factorised = true;
        // A zero pivot that the structure did not foresee divides by zero rather than fail:
        // a solve of all ones finds it.
        let mut probe = vec![1.0; n];
        self.solve_in_place(&mut probe);
        self.factorised = probe.iter().all(|value| value.is_finite());
        self.factorised
    }

    /// Writes `W⁻¹·rhs` into `out`.
    pub(super) fn solve(&mut self, rhs: &[f64], out: &mut [f64]) {
        out.copy_from_slice(rhs);
        self.solve_in_place(out);
    }

    fn solve_in_place(&mut self, values: &mut [f64]) {
        let Some(symbolic) = self.symbolic.as_ref() else {
            values.fill(f64::NAN);
            return;
        };
        if !self.factorised || values.len() != self.n {
            values.fill(f64::NAN);
            return;
        }
        let n = self.n;
        let column = MatMut::from_column_major_slice_mut(values, n, 1);
        LuRef::new_unchecked(symbolic, &self.numeric).solve_in_place_with_conj(
            Conj::No,
            column,
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }

    /// Whether every non-zero entry of `jacobian` lies in the structure.
    fn covers(&self, jacobian: &[f64]) -> bool {
        let n = self.n;
        if self.symbolic.is_none() {
            return false;
        }
        jacobian.chunks_exact(n).enumerate().all(|(j, column)| {
            let rows = &self.row_indices[self.column_starts[j]..self.column_starts[j + 1]];
            // Both ascending: one merge pass over the column.
            let mut next = rows.iter().peekable();
            column.iter().enumerate().all(|(i, &value)| {
                while next.next_if(|&&row| row < i).is_some() {}
                value == 0.0 || next.peek().is_some_and(|&&row| row == i)
            })
        })
    }

    /// The structure becomes its union with `jacobian`'s non-zero entries and the diagonal;
    /// the analysis is to be redone.
    fn learn(&mut self, jacobian: &[f64]) {
        let n = self.n;
        let mut starts = Vec::with_capacity(n + 1);
        let mut rows = Vec::with_capacity(self.row_indices.len() + n);
        starts.push(0);
        for (j, column) in jacobian.chunks_exact(n).enumerate() {
            let known = &self.row_indices[self.column_starts[j]..self.column_starts[j + 1]];
            let mut known = known.iter().peekable();
            for (i, &value) in column.iter().enumerate() {
                let was_known = known.next_if(|&&row| row == i).is_some();
                if was_known || i == j || value != 0.0 {
                    rows.push(i);
                }
            }
            starts.push(rows.len());
        }
        self.values = vec![0.0; rows.len()];
        self.column_starts = starts;
        self.row_indices = rows;
        self.symbolic = None;
    }

    /// The symbolic analysis of the structure, and scratch for it.
    fn analyse(&mut self) -> bool {
        let n = self.n;
        let structure = SymbolicSparseColMatRef::new_checked(
            n,
            n,
            &self.column_starts,
            None,
            &self.row_indices,
        );
        let Ok(symbolic) =
            faer::sparse::linalg::lu::factorize_symbolic_lu(structure, LuSymbolicParams::default())
        else {
            return false;
        };
        let needed = StackReq::any_of(&[
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let Ok(scratch) = MemBuffer::try_new(needed) else {
            return false;
        };
        self.scratch = scratch;
        self.numeric = NumericLu::new();
        self.symbolic = Some(symbolic);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// A block-diagonal Jacobian with a coupling row and column, as chains on a surface.
    fn coupled_blocks(blocks: usize, size: usize, seed: &mut u64) -> (Vec<f64>, usize) {
        let mut random = || {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = blocks * size + 1;
        let mut jacobian = vec![0.0; n * n];
        for b in 0..blocks {
            for i in 0..size {
                for j in 0..size {
                    let (row, column) = (b * size + i, b * size + j);
                    jacobian[column * n + row] = random() * 50.0;
                }
            }
            // The shared state reads and is read by one state of each block.
            jacobian[(n - 1) * n + b * size] = random();
            jacobian[(b * size) * n + n - 1] = random();
        }
        (jacobian, n)
    }

    fn residual(jacobian: &[f64], n: usize, scale: f64, x: &[f64], rhs: &[f64]) -> f64 {
        (0..n)
            .map(|i| {
                let wx: f64 = (0..n)
                    .map(|j| {
                        let identity = if i == j { 1.0 } else { 0.0 };
                        (identity - scale * jacobian[j * n + i]) * x[j]
                    })
                    .sum();
                (wx - rhs[i]).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_sparse_lu_solves_as_the_dense_one_and_learns_a_growing_structure() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let (jacobian, n) = coupled_blocks(6, 5, &mut seed);
        let scale = 0.7;
        let mut sparse = SparseLu::new(n);
        assert!(sparse.factorise(&jacobian, scale));
        let density = SparseLu::density(&jacobian, n);
        assert!(density < 0.25, "{density}");
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = vec![0.0; n];
        sparse.solve(&rhs, &mut x);
        assert!(residual(&jacobian, n, scale, &x, &rhs) < 1e-11);
        let w = DMatrix::from_fn(n, n, |i, j| {
            f64::from(u8::from(i == j)) - scale * jacobian[j * n + i]
        });
        let dense = w.lu().solve(&DVector::from_column_slice(&rhs));
        let dense = dense.unwrap_or_else(|| DVector::zeros(n));
        for (got, want) in x.iter().zip(dense.iter()) {
            assert!((got - want).abs() < 1e-10 * want.abs().max(1.0));
        }

        // An entry outside the structure: learned, and the solve still exact; the old entries
        // stay in the structure when they fall to zero.
        let mut grown = jacobian.clone();
        grown[3 * n + (n - 2)] = 4.0;
        grown[0] = 0.0;
        assert!(!sparse.covers(&grown));
        assert!(sparse.factorise(&grown, scale));
        assert!(sparse.covers(&grown) && sparse.covers(&jacobian));
        sparse.solve(&rhs, &mut x);
        assert!(residual(&grown, n, scale, &x, &rhs) < 1e-11);

        // Singular: W = I − J = 0 for J = I; and a NaN in J.
        let identity: Vec<f64> = (0..n * n)
            .map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 })
            .collect();
        assert!(!sparse.factorise(&identity, 1.0));
        sparse.solve(&rhs, &mut x);
        assert!(x.iter().all(|value| value.is_nan()));
        let mut nan = jacobian;
        nan[1] = f64::NAN;
        assert!(!sparse.factorise(&nan, scale));
    }
}
