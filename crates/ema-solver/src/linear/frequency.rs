//! Frequency response `G(jω) = C (jωI − A)⁻¹ B + D`, Bode data, static gain and bandwidth.

use std::f64::consts::{PI, SQRT_2};

use faer::{Mat, c64};

use super::dense::{Dense, balance, hessenberg, hessenberg_solve};
use super::error::{LinearError, SignalKind};
use super::state_space::StateSpace;

/// A model prepared for evaluating its transfer functions at many points.
///
/// Preparation (once, O(n³)): A is balanced, `A' = T⁻¹ A T` with T a diagonal of powers of
/// two, then reduced by Householder reflections to upper Hessenberg form `H = Qᵀ A' Q`;
/// the same transformations are applied to B and C, giving `B̃ = Qᵀ T⁻¹ B` and
/// `C̃ = C T Q`. Since similarity leaves transfer functions unchanged,
///
/// ```text
/// G(s) = C̃ (sI − H)⁻¹ B̃ + D
/// ```
///
/// and each evaluation (O(n²)) is one Gaussian elimination with partial pivoting on the
/// Hessenberg matrix `sI − H`, which has a single subdiagonal: pivoting only ever compares
/// two adjacent rows. This is the method of Laub (1981), "Efficient multivariable frequency
/// response computations", IEEE TAC 26(2): per frequency it costs O(n²) instead of the
/// O(n³) of a complex LU of `jωI − A`, with the same backward stability.
#[derive(Clone, Debug)]
pub struct TransferEvaluator {
    h: Dense,
    h_norm: f64,
    b: Dense,
    c: Dense,
    d: Dense,
}

impl TransferEvaluator {
    /// Balances and reduces `ss` (checked for consistent sizes and finite entries).
    pub fn new(ss: &StateSpace) -> Result<Self, LinearError> {
        ss.validate_finite()?;
        let mut h = Dense::from_mat(&ss.a);
        let mut b = Dense::from_mat(&ss.b);
        let mut c = Dense::from_mat(&ss.c);
        let t = balance(&mut h);
        for (i, ti) in t.iter().enumerate() {
            for j in 0..b.cols {
                *b.at_mut(i, j) /= ti;
            }
            for k in 0..c.rows {
                *c.at_mut(k, i) *= ti;
            }
        }
        hessenberg(&mut h, &mut b, &mut c);
        let h_norm = h.norm();
        Ok(Self {
            h,
            h_norm,
            b,
            c,
            d: Dense::from_mat(&ss.d),
        })
    }

    /// Number of states.
    pub fn state_count(&self) -> usize {
        self.h.rows
    }

    /// Number of inputs.
    pub fn input_count(&self) -> usize {
        self.b.cols
    }

    /// Number of outputs.
    pub fn output_count(&self) -> usize {
        self.c.rows
    }

    /// `G(s)` from `input` to `output` at the complex point `s`.
    ///
    /// Errors if an index is out of range, or if `sI − A` is singular to working precision
    /// (`s` is an eigenvalue of A).
    pub fn transfer(&self, input: usize, output: usize, s: c64) -> Result<c64, LinearError> {
        self.check_indices(input, output)?;
        let mut scratch = Scratch::default();
        self.transfer_with(input, output, s, &mut scratch)
    }

    /// `G(j 2π f)` from `input` to `output`, `f` in hertz.
    pub fn at_hz(&self, input: usize, output: usize, freq_hz: f64) -> Result<c64, LinearError> {
        check_frequency(freq_hz)?;
        self.transfer(input, output, c64::new(0.0, 2.0 * PI * freq_hz))
    }

    pub(crate) fn check_indices(&self, input: usize, output: usize) -> Result<(), LinearError> {
        if input >= self.input_count() {
            return Err(LinearError::IndexOutOfRange {
                kind: SignalKind::Input,
                index: input,
                count: self.input_count(),
            });
        }
        if output >= self.output_count() {
            return Err(LinearError::IndexOutOfRange {
                kind: SignalKind::Output,
                index: output,
                count: self.output_count(),
            });
        }
        Ok(())
    }

    /// The evaluation proper; indices already checked, buffers reused across calls.
    pub(crate) fn transfer_with(
        &self,
        input: usize,
        output: usize,
        s: c64,
        scratch: &mut Scratch,
    ) -> Result<c64, LinearError> {
        let n = self.state_count();
        scratch.x.clear();
        scratch
            .x
            .extend((0..n).map(|i| c64::new(self.b.at(i, input), 0.0)));
        if hessenberg_solve(&self.h, self.h_norm, s, &mut scratch.x, &mut scratch.work).is_none() {
            return Err(LinearError::SingularMatrix {
                what: format!(
                    "sI − A at s = {} {:+} j rad/s (an eigenvalue of A lies there)",
                    s.re, s.im
                ),
            });
        }
        let mut g = c64::new(self.d.at(output, input), 0.0);
        for (k, xk) in scratch.x.iter().enumerate() {
            g += *xk * self.c.at(output, k);
        }
        Ok(g)
    }
}

/// Reusable buffers for [`TransferEvaluator`] evaluations.
#[derive(Default)]
pub(crate) struct Scratch {
    x: Vec<c64>,
    work: Vec<c64>,
}

/// Highest frequency analysed, Hz: 1 THz, three decades above the stiffest contact on the
/// lightest mass the parameters allow; beyond it the analysis has nothing physical to say,
/// and near 1e308 Hz `2πf` itself overflows.
pub const MAX_FREQUENCY_HZ: f64 = 1e12;

fn check_frequency(freq_hz: f64) -> Result<(), LinearError> {
    if freq_hz.is_finite() && (0.0..=MAX_FREQUENCY_HZ).contains(&freq_hz) {
        Ok(())
    } else {
        Err(LinearError::InvalidFrequency { freq_hz })
    }
}

/// `G(j 2π f) = C (j2πf I − A)⁻¹ B + D` from `input` to `output` at each frequency (Hz).
///
/// Uses [`TransferEvaluator`]: one O(n³) Hessenberg reduction, then O(n²) per frequency.
/// Errors on an index out of range, a negative or non-finite frequency, or a frequency at
/// which `jωI − A` is singular (an undamped mode or an integrator at f = 0).
pub fn frequency_response(
    ss: &StateSpace,
    input: usize,
    output: usize,
    frequencies_hz: &[f64],
) -> Result<Vec<c64>, LinearError> {
    let evaluator = TransferEvaluator::new(ss)?;
    evaluator.check_indices(input, output)?;
    let mut scratch = Scratch::default();
    frequencies_hz
        .iter()
        .map(|&f| {
            check_frequency(f)?;
            evaluator.transfer_with(input, output, c64::new(0.0, 2.0 * PI * f), &mut scratch)
        })
        .collect()
}

/// One point of a Bode plot.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BodePoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// `|G|`, in the output's unit per input unit.
    pub magnitude: f64,
    /// `20·log10 |G|`, dB (−∞ where G is exactly zero).
    pub magnitude_db: f64,
    /// `∠G` in degrees, unwrapped continuously along the grid.
    pub phase_deg: f64,
}

/// Phase of `g` in degrees, in (−180, 180].
pub(crate) fn principal_phase_deg(g: c64) -> f64 {
    let p = g.im.atan2(g.re).to_degrees();
    if p <= -180.0 { p + 360.0 } else { p }
}

/// `raw` shifted by a multiple of 360° to lie within 180° of `previous`.
pub(crate) fn unwrap_towards(previous: f64, raw: f64) -> f64 {
    raw + 360.0 * ((previous - raw) / 360.0).round()
}

/// Bode data of `G` from `input` to `output` at `frequencies_hz` (in the order given).
///
/// The first phase is the principal value in (−180°, 180°]; each later one is shifted by a
/// multiple of 360° to lie within 180° of its predecessor, so the phase is continuous along
/// the grid (a third-order lag reads −270° at high frequency, not +90°). This assumes the grid
/// is fine enough that the true phase moves less than 180° between neighbours — true of any
/// log grid with a few points per decade unless a mode is nearly undamped.
pub fn bode(
    ss: &StateSpace,
    input: usize,
    output: usize,
    frequencies_hz: &[f64],
) -> Result<Vec<BodePoint>, LinearError> {
    let response = frequency_response(ss, input, output, frequencies_hz)?;
    let mut previous: Option<f64> = None;
    Ok(frequencies_hz
        .iter()
        .zip(response)
        .map(|(&freq_hz, g)| {
            let raw = principal_phase_deg(g);
            let phase_deg = previous.map_or(raw, |p| unwrap_towards(p, raw));
            previous = Some(phase_deg);
            let magnitude = g.norm();
            BodePoint {
                freq_hz,
                magnitude,
                magnitude_db: 20.0 * magnitude.log10(),
                phase_deg,
            }
        })
        .collect())
}

/// `points` frequencies spaced evenly in logarithm from `f_min` to `f_max` (both included
/// exactly). Needs finite `0 < f_min < f_max` and `points ≥ 2`.
pub fn log_space(f_min: f64, f_max: f64, points: usize) -> Result<Vec<f64>, LinearError> {
    check_range(f_min, f_max)?;
    if points < 2 {
        return Err(LinearError::InvalidPointCount { points });
    }
    let (l0, l1) = (f_min.ln(), f_max.ln());
    let last = points - 1;
    Ok((0..points)
        .map(|k| match k {
            0 => f_min,
            k if k == last => f_max,
            k => (l0 + (l1 - l0) * (k as f64) / (last as f64)).exp(),
        })
        .collect())
}

pub(crate) fn check_range(f_min: f64, f_max: f64) -> Result<(), LinearError> {
    if f_min.is_finite() && f_max <= MAX_FREQUENCY_HZ && f_min > 0.0 && f_min < f_max {
        Ok(())
    } else {
        Err(LinearError::InvalidFrequencyRange { f_min, f_max })
    }
}

/// A log grid over `[f_min, f_max]` with at least `per_decade` points per decade (≥ 2 points).
pub(crate) fn dense_grid(f_min: f64, f_max: f64, per_decade: f64) -> Result<Vec<f64>, LinearError> {
    check_range(f_min, f_max)?;
    let decades = (f_max / f_min).log10();
    // The range was checked, so `decades` is finite and positive; cap the size for absurd
    // ranges (1e-300 .. 1e300 Hz) rather than allocate without bound.
    let points = ((decades * per_decade).ceil() as usize).clamp(1, 1_000_000) + 1;
    log_space(f_min, f_max, points)
}

/// The static (DC) gain matrix `G(0) = D − C A⁻¹ B` (outputs × inputs).
///
/// Errors with [`LinearError::SingularMatrix`] when A is singular to working precision (an
/// integrator, a rigid-body mode), where the DC gain is infinite or undefined.
pub fn static_gain(ss: &StateSpace) -> Result<Mat<f64>, LinearError> {
    let evaluator = TransferEvaluator::new(ss)?;
    let (m, p) = (evaluator.input_count(), evaluator.output_count());
    let mut gain = Mat::zeros(p, m);
    let mut scratch = Scratch::default();
    for j in 0..m {
        for i in 0..p {
            let g = evaluator
                .transfer_with(j, i, c64::new(0.0, 0.0), &mut scratch)
                .map_err(|_| LinearError::SingularMatrix {
                    what: "A, for the static gain D − C A⁻¹ B (A has an eigenvalue at 0)"
                        .to_owned(),
                })?;
            gain[(i, j)] = g.re;
        }
    }
    Ok(gain)
}

/// Grid density for searches (bandwidth, margins): fine enough that no crossing of a
/// reasonably damped system is missed between neighbours, cheap at O(n²) a point.
pub(crate) const SEARCH_POINTS_PER_DECADE: f64 = 200.0;

/// Bisection iterations on log f; 200 halvings exhaust f64 long before they run out.
pub(crate) const BISECTION_ITERATIONS: usize = 200;

/// The −3 dB bandwidth of `G` from `input` to `output`: the lowest frequency in
/// `[f_min, f_max]` at which `|G|` falls to `|G(0)|/√2`.
///
/// `|G(0)|` is the static gain `|D − C A⁻¹ B|`; if A is singular (an integrator) the
/// reference is `|G(f_min)|` instead. The crossing is located on a log grid
/// (200 points per decade) and refined by bisection in log f to full precision.
///
/// Returns `None` if `|G|` does not cross the level from above within the range — it stays
/// above (bandwidth beyond `f_max`), it is already below at `f_min`, or the reference is zero.
pub fn bandwidth_hz(
    ss: &StateSpace,
    input: usize,
    output: usize,
    f_min: f64,
    f_max: f64,
) -> Result<Option<f64>, LinearError> {
    let evaluator = TransferEvaluator::new(ss)?;
    evaluator.check_indices(input, output)?;
    let grid = dense_grid(f_min, f_max, SEARCH_POINTS_PER_DECADE)?;
    let mut scratch = Scratch::default();
    let static_response = evaluator.transfer_with(input, output, c64::new(0.0, 0.0), &mut scratch);
    let mut magnitude = |f: f64| -> Result<f64, LinearError> {
        evaluator
            .transfer_with(input, output, c64::new(0.0, 2.0 * PI * f), &mut scratch)
            .map(|g| g.norm())
    };
    let reference = match static_response {
        Ok(g) => g.norm(),
        Err(LinearError::SingularMatrix { .. }) => magnitude(f_min)?,
        Err(other) => return Err(other),
    };
    let level = reference / SQRT_2;
    if level == 0.0 {
        return Ok(None);
    }
    let mut previous = (f_min, magnitude(f_min)?);
    if previous.1 <= level {
        return Ok(None);
    }
    for &f in grid.iter().skip(1) {
        let current = magnitude(f)?;
        if current <= level {
            // |G(lo)| > level ≥ |G(hi)|: bisect in log f.
            let (mut lo, mut hi) = (previous.0, f);
            for _ in 0..BISECTION_ITERATIONS {
                let mid = (lo * hi).sqrt();
                if mid <= lo || mid >= hi {
                    break;
                }
                if magnitude(mid)? > level {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Ok(Some(0.5 * (lo + hi)));
        }
        previous = (f, current);
    }
    Ok(None)
}

/// `G(0)` from `input` to `output`: the one entry of [`static_gain`].
pub fn dc_gain(ss: &StateSpace, input: usize, output: usize) -> Result<f64, LinearError> {
    let evaluator = TransferEvaluator::new(ss)?;
    evaluator.check_indices(input, output)?;
    evaluator
        .transfer(input, output, c64::new(0.0, 0.0))
        .map(|g| g.re)
        .map_err(|_| LinearError::SingularMatrix {
            what: "A, for the static gain D − C A⁻¹ B (A has an eigenvalue at 0)".to_owned(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwrapping_picks_the_nearest_branch() {
        assert_eq!(unwrap_towards(-170.0, 170.0), -190.0);
        assert_eq!(unwrap_towards(-350.0, 5.0), -355.0);
        assert_eq!(principal_phase_deg(c64::new(-1.0, -0.0)), 180.0);
    }

    #[test]
    fn log_space_hits_both_ends_and_rejects_bad_ranges() {
        let g = log_space(0.1, 1000.0, 5).unwrap();
        assert_eq!(g.first(), Some(&0.1));
        assert_eq!(g.last(), Some(&1000.0));
        assert!((g[2] - 10.0).abs() < 1e-12);
        assert!(matches!(
            log_space(0.0, 1.0, 5),
            Err(LinearError::InvalidFrequencyRange { .. })
        ));
        assert!(matches!(
            log_space(2.0, 1.0, 5),
            Err(LinearError::InvalidFrequencyRange { .. })
        ));
        assert!(matches!(
            log_space(1.0, 2.0, 1),
            Err(LinearError::InvalidPointCount { points: 1 })
        ));
    }
}
