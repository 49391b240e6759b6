//! The error norm the adaptive methods control, and Hairer's initial step from it.

use crate::system::OdeSystem;

/// Root mean square of `values[i] / (atol + rtol·|reference[i]|)`: the error norm both adaptive
/// methods control.
pub(super) fn weighted_rms(values: &[f64], reference: &[f64], relative: f64, absolute: f64) -> f64 {
    let sum: f64 = values
        .iter()
        .zip(reference)
        .map(|(&v, &r)| {
            let scaled = v / (absolute + relative * r.abs());
            scaled * scaled
        })
        .sum();
    (sum / values.len().max(1) as f64).sqrt()
}

/// Hairer's initial step (Solving ODEs I, II.4): a step for which an explicit Euler step would
/// have a local error of about 1 % of the tolerance, judged from the first derivative `slope`
/// at `(t, x)` and a second one estimated by one probe evaluation. `root` turns the curvature
/// estimate into a step for the method's error order (`v^(1/(q+1))`). `probe_state` and
/// `probe_slope` are scratch of the state's length.
#[allow(clippy::too_many_arguments)]
pub(super) fn hairer_initial_step<S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    (x, slope): (&[f64], &[f64]),
    (probe_state, probe_slope): (&mut [f64], &mut [f64]),
    room: f64,
    (relative, absolute, max_step): (f64, f64, f64),
    root: fn(f64) -> f64,
    evaluations: &mut usize,
) -> f64 {
    let state_size = weighted_rms(x, x, relative, absolute);
    let slope_size = weighted_rms(slope, x, relative, absolute);
    let mut h0 = if state_size < 1e-5 || slope_size < 1e-5 {
        1e-6
    } else {
        0.01 * state_size / slope_size
    };
    h0 = h0.min(max_step).min(room);

    for ((s, &xi), &f) in probe_state.iter_mut().zip(x).zip(slope) {
        *s = xi + h0 * f;
    }
    system.rhs(t + h0, probe_state, probe_slope);
    *evaluations += 1;
    for (d, &f) in probe_slope.iter_mut().zip(slope) {
        *d -= f;
    }
    let curvature = weighted_rms(probe_slope, x, relative, absolute) / h0;
    if !curvature.is_finite() {
        // The probe left the domain of the right-hand side: start cautiously and let the
        // controller (or the non-finite check) take over.
        return h0;
    }
    let size = curvature.max(slope_size);
    let h1 = if size <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        root(0.01 / size)
    };
    (100.0 * h0).min(h1).min(max_step)
}
