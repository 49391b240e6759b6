//! Gain and phase margins of a loop transfer function closed with unity negative feedback.

use std::f64::consts::PI;

use faer::c64;

use super::error::LinearError;
use super::frequency::{
    BISECTION_ITERATIONS, SEARCH_POINTS_PER_DECADE, Scratch, TransferEvaluator, dense_grid,
    principal_phase_deg, unwrap_towards,
};
use super::modes::modal_analysis;
use super::state_space::StateSpace;

/// Classical stability margins of a loop `L(s)` closed as `y = L (r − y)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StabilityMargins {
    /// `−20·log10 |L|` at the phase crossover, dB: how much the loop gain may rise before the
    /// closed loop goes unstable (negative: it must *fall*). `None` without a phase crossover.
    pub gain_margin_db: Option<f64>,
    /// `180° + ∠L` at the gain crossover, wrapped into (−180°, 180°]: how much extra phase lag
    /// the loop tolerates. `None` without a gain crossover.
    pub phase_margin_deg: Option<f64>,
    /// Gain-crossover frequency (`|L| = 1`) of the reported phase margin, Hz.
    pub crossover_hz: Option<f64>,
    /// Phase-crossover frequency (`∠L = −180° mod 360°`) of the reported gain margin, Hz.
    pub phase_crossover_hz: Option<f64>,
}

/// Whether the loop closed with unity negative feedback is stable, and which poles are not.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopStability {
    /// The closed loop's eigenvalues with a positive real part, fastest growth first (one per
    /// complex pair, its `Im λ > 0` member). Empty when the closed loop is stable.
    pub unstable_poles: Vec<c64>,
}

impl LoopStability {
    /// Whether the closed loop is stable: only then are its margins a distance to
    /// instability. For an unstable closed loop, margins computed from the open loop's
    /// crossings are numbers without that meaning.
    pub fn is_stable(&self) -> bool {
        self.unstable_poles.is_empty()
    }
}

/// The poles of the loop `L` from `input` to `output` of `open_loop` closed with unity
/// negative feedback, `u = r − y`: with `y = C_o x + D_oi u`, the closed loop's state matrix
/// is `A − B_i (1 + D_oi)⁻¹ C_o`. Errors when `1 + D_oi = 0` (the loop is algebraic and has no
/// closed-loop state model), on bad indices and on non-finite entries.
pub fn closed_loop_stability(
    open_loop: &StateSpace,
    input: usize,
    output: usize,
) -> Result<LoopStability, LinearError> {
    open_loop.validate_finite()?;
    TransferEvaluator::new(open_loop)?.check_indices(input, output)?;
    let n = open_loop.state_count();
    let denominator = 1.0 + open_loop.d[(output, input)];
    if denominator == 0.0 {
        return Err(LinearError::SingularMatrix {
            what: "1 + D of the loop (the feedback loop is algebraic)".to_owned(),
        });
    }
    let a = faer::Mat::from_fn(n, n, |i, j| {
        open_loop.a[(i, j)] - open_loop.b[(i, input)] * open_loop.c[(output, j)] / denominator
    });
    let closed = StateSpace::new(
        a,
        faer::Mat::zeros(n, 0),
        faer::Mat::zeros(0, n),
        faer::Mat::zeros(0, 0),
        open_loop.state_names.clone(),
        Vec::new(),
        Vec::new(),
    )?;
    Ok(LoopStability {
        unstable_poles: modal_analysis(&closed, &[])?.unstable_eigenvalues(),
    })
}

/// Gain and phase margins of the open loop `L` from `input` to `output` of `open_loop`,
/// searched over `[f_min, f_max]` Hz, for unity *negative* feedback.
///
/// * Gain crossover: `|L(jω)| = 1`; phase margin `PM = 180° + ∠L(jω)`, with ∠L unwrapped
///   along the grid from its principal value at `f_min`, then wrapped into (−180°, 180°].
/// * Phase crossover: `∠L(jω) = −180° + k·360°` (unwrapped phase); gain margin
///   `GM = −20·log10 |L(jω)|`.
///
/// The crossings are bracketed on a log grid of 200 points per decade, subdivided wherever
/// neighbouring points differ by more than 20° in phase or a factor e^0.5 in magnitude (so
/// that lightly damped modes are resolved and the phase unwraps correctly through them), and
/// each is refined by bisection in log f (on `ln|L|` for gain crossovers, on the unwrapped phase for phase
/// crossovers) to full precision. With several crossings the margin smallest in magnitude —
/// the one closest to instability — is reported, with its frequency. A crossing that merely
/// touches the level without passing through it is not counted.
///
/// Margins only describe stability if the closed loop is known to be stable by other means
/// ([`closed_loop_stability`], or a stable open loop and a Nyquist argument); they do not
/// count encirclements. On an unstable closed loop they are not meaningful: check first.
pub fn stability_margins(
    open_loop: &StateSpace,
    input: usize,
    output: usize,
    f_min: f64,
    f_max: f64,
) -> Result<StabilityMargins, LinearError> {
    let evaluator = TransferEvaluator::new(open_loop)?;
    evaluator.check_indices(input, output)?;
    let grid = dense_grid(f_min, f_max, SEARCH_POINTS_PER_DECADE)?;
    let mut scratch = Scratch::default();
    let mut loop_at = |f: f64| -> Result<c64, LinearError> {
        evaluator.transfer_with(input, output, c64::new(0.0, 2.0 * PI * f), &mut scratch)
    };

    // Samples: (f, ln|L|, unwrapped phase in degrees). Between two grid points whose phase
    // or magnitude differ by more than a small step the interval is halved (in log f) until
    // they do not: a mode with ζ ≈ 0.002 turns the phase by 180° within one 1.2 % grid step,
    // and unwrapping, as well as the straight-line phase guess used by the bisection, needs
    // neighbours that are close.
    let mut samples: Vec<(f64, f64, f64)> = Vec::with_capacity(grid.len());
    for &f in &grid {
        let l = loop_at(f)?;
        if samples.is_empty() {
            samples.push((f, l.norm().ln(), principal_phase_deg(l)));
            continue;
        }
        let mut pending = vec![(f, l, 0usize)];
        while let Some((f_hi, l_hi, depth)) = pending.pop() {
            let Some(&(f_lo, m_lo, p_lo)) = samples.last() else {
                break;
            };
            let p_hi = unwrap_towards(p_lo, principal_phase_deg(l_hi));
            let m_hi = l_hi.norm().ln();
            // NaN (both magnitudes zero) compares false: not steep, nothing to resolve.
            let steep = (p_hi - p_lo).abs() > MAX_PHASE_STEP_DEG
                || (m_hi - m_lo).abs() > MAX_LOG_MAGNITUDE_STEP;
            if steep && depth < MAX_REFINEMENT_DEPTH && samples.len() < MAX_SAMPLES {
                let mid = (f_lo * f_hi).sqrt();
                pending.push((f_hi, l_hi, depth + 1));
                pending.push((mid, loop_at(mid)?, depth + 1));
            } else {
                samples.push((f_hi, m_hi, p_hi));
            }
        }
    }

    let mut best_pm: Option<(f64, f64)> = None;
    let mut best_gm: Option<(f64, f64)> = None;
    for pair in samples.windows(2) {
        let [(f0, m0, p0), (f1, m1, p1)] = [pair[0], pair[1]];

        // Gain crossover: ln|L| changes sign.
        if (m0 > 0.0) != (m1 > 0.0) {
            let above_at_lo = m0 > 0.0;
            let f = bisect(f0, f1, |f| {
                Ok((loop_at(f)?.norm().ln() > 0.0) == above_at_lo)
            })?;
            let l = loop_at(f)?;
            let phase = unwrap_towards(interpolate(f0, p0, f1, p1, f), principal_phase_deg(l));
            let pm = wrap_180(180.0 + phase);
            if best_pm.is_none_or(|(best, _)| pm.abs() < best.abs()) {
                best_pm = Some((pm, f));
            }
        }

        // Phase crossover: the unwrapped phase passes −180° + k·360° for some integer k.
        let (lo, hi) = (p0.min(p1), p0.max(p1));
        let k_first = ((lo + 180.0) / 360.0).ceil() as i64;
        let k_last = ((hi + 180.0) / 360.0).floor() as i64;
        for k in k_first..=k_last {
            let target = -180.0 + 360.0 * (k as f64);
            if (p0 > target) == (p1 > target) {
                continue;
            }
            let above_at_lo = p0 > target;
            // Each bisection midpoint's phase is unwrapped towards the straight line between
            // the bracket ends, which the grid keeps within a few degrees of the truth.
            let f = bisect(f0, f1, |f| {
                let raw = principal_phase_deg(loop_at(f)?);
                let phase = unwrap_towards(interpolate(f0, p0, f1, p1, f), raw);
                Ok((phase > target) == above_at_lo)
            })?;
            let gm = -20.0 * loop_at(f)?.norm().log10();
            if best_gm.is_none_or(|(best, _)| gm.abs() < best.abs()) {
                best_gm = Some((gm, f));
            }
        }
    }

    Ok(StabilityMargins {
        gain_margin_db: best_gm.map(|(gm, _)| gm),
        phase_margin_deg: best_pm.map(|(pm, _)| pm),
        crossover_hz: best_pm.map(|(_, f)| f),
        phase_crossover_hz: best_gm.map(|(_, f)| f),
    })
}

/// Largest phase change between neighbouring samples before the interval is halved, degrees.
const MAX_PHASE_STEP_DEG: f64 = 20.0;
/// Largest change of `ln|L|` between neighbouring samples before the interval is halved.
const MAX_LOG_MAGNITUDE_STEP: f64 = 0.5;
/// Halvings of one grid interval at most (2⁻⁴⁰ of a 1.2 % step: far below any physical width).
const MAX_REFINEMENT_DEPTH: usize = 40;
/// Bound on the total number of samples, so that a pathological loop cannot exhaust memory.
const MAX_SAMPLES: usize = 1_000_000;

/// Bisection in log f on `[lo, hi]` for the point where `same_side_as_lo` turns false.
fn bisect(
    mut lo: f64,
    mut hi: f64,
    mut same_side_as_lo: impl FnMut(f64) -> Result<bool, LinearError>,
) -> Result<f64, LinearError> {
    for _ in 0..BISECTION_ITERATIONS {
        let mid = (lo * hi).sqrt();
        if mid <= lo || mid >= hi {
            break;
        }
        if same_side_as_lo(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Linear interpolation of the phase in log f between two grid samples.
fn interpolate(f0: f64, p0: f64, f1: f64, p1: f64, f: f64) -> f64 {
    let t = (f / f0).ln() / (f1 / f0).ln();
    p0 + t * (p1 - p0)
}

/// An angle in degrees mapped into (−180, 180].
fn wrap_180(angle: f64) -> f64 {
    let wrapped = angle - 360.0 * (angle / 360.0).round();
    if wrapped <= -180.0 {
        wrapped + 360.0
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping() {
        assert_eq!(wrap_180(190.0), -170.0);
        assert_eq!(wrap_180(-180.0), 180.0);
        assert_eq!(wrap_180(45.0), 45.0);
        assert_eq!(wrap_180(-400.0), -40.0);
    }

    /// `L(s) = K/(s − 1)`: one state, `ẋ = x + K u`, `y = x`. Closed with unity negative
    /// feedback its pole is `1 − K`: unstable for K < 1, stable for K > 1.
    fn unstable_plant(gain: f64) -> StateSpace {
        StateSpace::new(
            faer::Mat::from_fn(1, 1, |_, _| 1.0),
            faer::Mat::from_fn(1, 1, |_, _| gain),
            faer::Mat::from_fn(1, 1, |_, _| 1.0),
            faer::Mat::zeros(1, 1),
            vec!["x".into()],
            vec!["u".into()],
            vec!["y".into()],
        )
        .unwrap()
    }

    #[test]
    fn the_closed_loop_pole_is_one_minus_the_gain() {
        let weak = closed_loop_stability(&unstable_plant(0.5), 0, 0).unwrap();
        assert!(!weak.is_stable());
        assert_eq!(weak.unstable_poles.len(), 1);
        assert!((weak.unstable_poles[0].re - 0.5).abs() < 1e-12);
        let strong = closed_loop_stability(&unstable_plant(3.0), 0, 0).unwrap();
        assert!(strong.is_stable(), "{:?}", strong.unstable_poles);
        assert!(closed_loop_stability(&unstable_plant(3.0), 1, 0).is_err());
    }

    #[test]
    fn feedthrough_of_minus_one_is_an_algebraic_loop() {
        let mut plant = unstable_plant(1.0);
        plant.d[(0, 0)] = -1.0;
        assert!(matches!(
            closed_loop_stability(&plant, 0, 0),
            Err(LinearError::SingularMatrix { .. })
        ));
    }
}
