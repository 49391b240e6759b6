//! The linear algebra of the implicit methods: the Jacobian (exact from
//! [`OdeSystem::jacobian`] or by forward differences) and the iteration matrix
//! `W = I − γ·h·J`, inverted in place by Gauss–Jordan elimination with partial pivoting, or
//! for a large system with few couplings factorised by a sparse LU (the `sparse` module).
//!
//! One file per concept: `options` (the implicit methods' options and the macros that
//! declare them), `jacobian`, `iteration_matrix` (the solver choice and the factors) and
//! `gauss_jordan` (the dense inverse).

mod gauss_jordan;
mod iteration_matrix;
mod jacobian;
pub(super) mod options;

pub(crate) use iteration_matrix::IterationMatrix;
pub use iteration_matrix::{LinearSolver, SPARSE_MAX_DENSITY, SPARSE_MIN_STATES};
pub(crate) use jacobian::JacobianWork;
pub(crate) use options::{implicit_method, implicit_options};

#[cfg(test)]
mod tests {
    use super::gauss_jordan::DenseInverse;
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
