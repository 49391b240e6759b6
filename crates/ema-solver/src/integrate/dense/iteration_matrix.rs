//! The iteration matrix `W = I − γ·h·J`: which solver factorises it (dense or sparse), and
//! the factors solved with.

use super::gauss_jordan::DenseInverse;
use crate::integrate::sparse::SparseLu;

/// How the implicit methods solve with the iteration matrix `W = I − γhJ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// The dense inverse for fewer than [`SPARSE_MIN_STATES`] states or when more than
    /// [`SPARSE_MAX_DENSITY`] of the first Jacobian's entries are non-zero; the sparse LU
    /// otherwise. [`Statistics::sparse_factorisations`](crate::integrate::Statistics) says which
    /// ran.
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
pub(crate) struct IterationMatrix {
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
    pub(crate) fn new(n: usize, choice: LinearSolver) -> Self {
        Self {
            n,
            choice,
            kind: Factors::Undecided,
        }
    }

    /// Factorises `I − scale·J` (`jacobian` column-major, n×n). `false` when it is singular
    /// to working precision or not finite.
    pub(crate) fn factorise(&mut self, jacobian: &[f64], scale: f64) -> bool {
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
    pub(crate) fn solve(&mut self, rhs: &[f64], out: &mut [f64]) {
        match &mut self.kind {
            Factors::Undecided => out.fill(f64::NAN),
            Factors::Dense(dense) => dense.solve(rhs, out),
            Factors::Sparse(sparse) => sparse.solve(rhs, out),
        }
    }

    /// Writes `W⁻¹·rhsₖ` into `outₖ` for the `rhs.len()/n` vectors `rhsₖ` laid one after the
    /// other (the sensitivities' right-hand sides): each entry as [`Self::solve`] gives it.
    pub(crate) fn solve_many(&mut self, rhs: &[f64], out: &mut [f64]) {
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
    pub(crate) fn is_sparse(&self) -> bool {
        matches!(self.kind, Factors::Sparse(_))
    }
}
