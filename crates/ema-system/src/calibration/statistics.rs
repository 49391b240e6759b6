//! What the data say about the fitted parameters: standard errors and 95 % intervals from the
//! Fisher information, the correlation matrix, and which parameters the data do not inform.
//!
//! With the weighted residuals `r = √W·(y(p) − y_measured)` and their Jacobian `J = ∂r/∂p` at
//! the estimate (exact, from the sensitivities), the covariance of the estimate is
//! `s²·(JᵀJ)⁻¹` with the residual variance `s² = rᵀr/(N − P)` (N residuals, P parameters);
//! each interval is `p ± t₀.₉₇₅,N−P·σ`. The inverse is taken on `JᵀJ` scaled to a unit
//! diagonal, so that parameters of very different magnitudes (a stiffness of 1e7 N/m beside a
//! friction coefficient of 0.1) do not spoil it; a parameter whose column of `J` vanishes, or
//! that the others make indistinguishable (the scaled matrix singular to working precision),
//! is not informed: its error is infinite and the warning names it.

use nalgebra::{DMatrix, DVector};

/// Below this fraction of the largest scaled column norm a column of `J` is taken to vanish.
const UNINFORMED_COLUMN: f64 = 1e-8;
/// Above this condition number of the scaled `JᵀJ` the parameters are not separable.
const SINGULAR_CONDITION: f64 = 1e12;
/// The correlation above which a pair is named.
pub const CORRELATION_WARNING: f64 = 0.95;

/// The statistics of one estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateStatistics {
    /// Per parameter: standard error (infinite where not informed).
    pub std_errors: Vec<f64>,
    /// Per parameter: the half width of the 95 % interval (`t·σ`).
    pub ci95_half_widths: Vec<f64>,
    /// The correlation matrix, row by row (NaN where a parameter is not informed).
    pub correlation: Vec<Vec<f64>>,
    /// The residual variance `s²` of the weighted residuals.
    pub residual_variance: f64,
    /// Parameters the data do not inform (their indices).
    pub uninformed: Vec<usize>,
    /// Pairs with `|ρ| > 0.95`: `(i, j, ρ)`, `i < j`.
    pub correlated: Vec<(usize, usize, f64)>,
}

/// The statistics of an estimate from the weighted residuals `residuals` (N) and their
/// Jacobian `jacobian` (N×P, `∂r/∂p`, column by column) at it; `scales` (P) are the
/// parameters' magnitudes, by which a column is judged to vanish (`|p|·∂r/∂p`, the effect of
/// a relative change, is comparable between a stiffness and a friction coefficient where
/// `∂r/∂p` is not).
pub fn estimate_statistics(
    residuals: &[f64],
    jacobian: &[Vec<f64>],
    scales: &[f64],
) -> EstimateStatistics {
    let p = jacobian.len();
    let n = residuals.len();
    let dof = n.saturating_sub(p).max(1);
    let residual_variance = residuals.iter().map(|r| r * r).sum::<f64>() / dof as f64;
    let norms: Vec<f64> = jacobian
        .iter()
        .map(|column| column.iter().map(|v| v * v).sum::<f64>().sqrt())
        .collect();
    let effects: Vec<f64> = norms
        .iter()
        .enumerate()
        .map(|(j, norm)| norm * scales.get(j).map_or(1.0, |s| s.abs()))
        .collect();
    let largest = effects.iter().copied().fold(0.0, f64::max);
    let mut uninformed: Vec<usize> = (0..p)
        .filter(|&j| effects[j] <= UNINFORMED_COLUMN * largest || !effects[j].is_finite())
        .collect();
    let informed: Vec<usize> = (0..p).filter(|j| !uninformed.contains(j)).collect();
    // JᵀJ of the informed columns, scaled to a unit diagonal.
    let k = informed.len();
    let mut fisher = DMatrix::<f64>::zeros(k, k);
    for (a, &i) in informed.iter().enumerate() {
        for (b, &j) in informed.iter().enumerate().skip(a) {
            let dot: f64 = jacobian[i]
                .iter()
                .zip(&jacobian[j])
                .map(|(x, y)| x * y)
                .sum::<f64>()
                / (norms[i] * norms[j]);
            fisher[(a, b)] = dot;
            fisher[(b, a)] = dot;
        }
    }
    let mut covariance_scaled = None;
    if k > 0 {
        let eigen = fisher.clone().symmetric_eigen();
        let (low, high) = eigen
            .eigenvalues
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
                (lo.min(e), hi.max(e))
            });
        if low > 0.0 && high / low < SINGULAR_CONDITION {
            covariance_scaled = fisher.clone().try_inverse();
        } else {
            // The direction of the smallest eigenvalue names who cannot be told apart.
            let smallest = eigen
                .eigenvalues
                .iter()
                .enumerate()
                .min_by(|x, y| x.1.total_cmp(y.1))
                .map(|(i, _)| i)
                .unwrap_or(0);
            let vector: DVector<f64> = eigen.eigenvectors.column(smallest).into();
            for (a, &i) in informed.iter().enumerate() {
                if vector[a].abs() > 0.1 {
                    uninformed.push(i);
                }
            }
            uninformed.sort_unstable();
        }
    }
    let t = student_t_975(dof as f64);
    let mut std_errors = vec![f64::INFINITY; p];
    let mut correlation = vec![vec![f64::NAN; p]; p];
    let mut correlated = Vec::new();
    if let Some(inverse) = covariance_scaled {
        for (a, &i) in informed.iter().enumerate() {
            std_errors[i] = (residual_variance * inverse[(a, a)]).sqrt() / norms[i];
            for (b, &j) in informed.iter().enumerate() {
                let rho = inverse[(a, b)] / (inverse[(a, a)] * inverse[(b, b)]).sqrt();
                correlation[i][j] = rho;
                if i < j && rho.abs() > CORRELATION_WARNING {
                    correlated.push((i, j, rho));
                }
            }
        }
    }
    let ci95_half_widths = std_errors.iter().map(|s| t * s).collect();
    EstimateStatistics {
        std_errors,
        ci95_half_widths,
        correlation,
        residual_variance,
        uninformed,
        correlated,
    }
}

/// The standard normal quantile at `p` in (0, 1) (Acklam's rational approximation: relative
/// error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    let tail = |q: f64| {
        let r = (-2.0 * q.ln()).sqrt();
        (((((C[0] * r + C[1]) * r + C[2]) * r + C[3]) * r + C[4]) * r + C[5])
            / ((((D[0] * r + D[1]) * r + D[2]) * r + D[3]) * r + 1.0)
    };
    if p < 0.02425 {
        tail(p)
    } else if p > 1.0 - 0.02425 {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The 97.5 % quantile of Student's t with `dof` degrees of freedom (the Cornish–Fisher
/// expansion about the normal quantile, to the fourth order in 1/dof: 3e-4 low at 5 degrees
/// of freedom, 1e-5 at 10, 1e-7 from 30 on; a trace's thousands of residuals make it the
/// normal's).
pub fn student_t_975(dof: f64) -> f64 {
    let z = normal_quantile(0.975);
    let z3 = z.powi(3);
    let z5 = z.powi(5);
    let z7 = z.powi(7);
    let z9 = z.powi(9);
    z + (z3 + z) / (4.0 * dof)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * dof.powi(3))
        + (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z) / (92160.0 * dof.powi(4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_the_tables() {
        // Within Acklam's bound of 1.15e-9 relative.
        assert!((normal_quantile(0.975) / 1.959_963_984_540_054 - 1.0).abs() < 1.15e-9);
        assert!((normal_quantile(0.5)).abs() < 1e-12);
        assert!((normal_quantile(0.001) / -3.090_232_306_167_813 - 1.0).abs() < 1.15e-9);
        // Student's t, 97.5 %, against its exact values, within the expansion's stated error.
        for (dof, exact, error) in [
            (5.0, 2.570_581_836, 3e-4),
            (10.0, 2.228_138_852, 1e-5),
            (30.0, 2.042_272_456, 1e-7),
            (100.0, 1.983_971_519, 1e-7),
        ] {
            let t = student_t_975(dof);
            assert!((t - exact).abs() < error, "{dof}: {t}");
        }
    }

    /// A straight line `y = a + b·x` fitted to exact data plus known residuals: the textbook's
    /// standard errors `σ_b = s/√Σ(x − x̄)²`, `σ_a = s·√(1/N + x̄²/Σ(x − x̄)²)`.
    #[test]
    fn a_straight_line_has_the_textbook_errors() {
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let residuals: Vec<f64> = (0..20)
            .map(|i| if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let jacobian = vec![vec![1.0; 20], x.clone()];
        let stats = estimate_statistics(&residuals, &jacobian, &[1.0, 1.0]);
        let s2 = 20.0 * 0.01 / 18.0;
        let mean = 9.5;
        let sxx: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
        assert!((stats.residual_variance - s2).abs() < 1e-15);
        let sigma_b = (s2 / sxx).sqrt();
        let sigma_a = (s2 * (1.0 / 20.0 + mean * mean / sxx)).sqrt();
        assert!((stats.std_errors[1] / sigma_b - 1.0).abs() < 1e-12);
        assert!((stats.std_errors[0] / sigma_a - 1.0).abs() < 1e-12);
        let rho = -mean / (mean * mean + sxx / 20.0).sqrt();
        assert!((stats.correlation[0][1] - rho).abs() < 1e-12);
        assert!(stats.uninformed.is_empty());
    }

    #[test]
    fn a_vanishing_column_and_a_duplicate_one_are_named() {
        let residuals = vec![0.1, -0.1, 0.2, -0.2];
        let zero = estimate_statistics(
            &residuals,
            &[vec![1.0, 2.0, 3.0, 4.0], vec![0.0; 4]],
            &[1.0, 1.0],
        );
        assert_eq!(zero.uninformed, vec![1]);
        assert!(zero.std_errors[1].is_infinite() && zero.std_errors[0].is_finite());
        let twins = estimate_statistics(
            &residuals,
            &[vec![1.0, 2.0, 3.0, 4.0], vec![2.0, 4.0, 6.0, 8.0]],
            &[1.0, 1.0],
        );
        assert_eq!(twins.uninformed, vec![0, 1]);
        let close = estimate_statistics(
            &residuals,
            &[vec![1.0, 2.0, 3.0, 4.0], vec![1.0, 2.0, 3.0, 4.1]],
            &[1.0, 1.0],
        );
        assert_eq!(close.correlated.len(), 1);
        // A stiffness of 1e7 N/m: its ∂r/∂p is 1e-9 of a friction coefficient's, its effect
        // per relative change the same; it is informed, with the error of the rescaled key.
        let stiff = estimate_statistics(
            &residuals,
            &[vec![1.0, 2.0, 3.0, 4.0], vec![1e-9, -2e-9, 1e-9, 0.0]],
            &[1.0, 1e9],
        );
        assert!(stiff.uninformed.is_empty(), "{stiff:?}");
        let unit = estimate_statistics(
            &residuals,
            &[vec![1.0, 2.0, 3.0, 4.0], vec![1.0, -2.0, 1.0, 0.0]],
            &[1.0, 1.0],
        );
        assert!((stiff.std_errors[1] / (1e9 * unit.std_errors[1]) - 1.0).abs() < 1e-12);
        assert!(close.correlated[0].2.abs() > 0.95);
    }
}
