//! RK4's stability limit: the largest fixed step at which every linear mode of the closed loop
//! stays bounded, and the refusal of a fixed step beyond it.

use crate::error::{EmaError, format_number};
use crate::linear::LinearOptions;
use crate::parameters::EmaParameters;
use ema_solver::c64;
use ema_solver::linear::modal_analysis;
use ema_solver::model::Model;

/// `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`, the stability function of the classical RK4: a linear
/// mode `λ` stepped with `h` is multiplied by `R(hλ)` each step.
pub fn rk4_amplification(z: c64) -> c64 {
    let one = c64::new(1.0, 0.0);
    one + z * (one + z * (c64::new(0.5, 0.0) + z * (c64::new(1.0 / 6.0, 0.0) + z / 24.0)))
}

/// The fastest decaying eigenvalue, in the sense of RK4's stability, of the linearised closed
/// loop of `parameters` at rest, with the gear losses and the regularised friction kept (they
/// add the stiffest terms of the nonlinear model) and the contact closed.
fn closed_loop_eigenvalues(parameters: &EmaParameters) -> Result<Vec<c64>, EmaError> {
    let (model, _) = crate::actuator::reference_model(parameters)?;
    model_eigenvalues(&model)
}

/// The eigenvalues of `model` linearised at rest with the gear losses and the regularised
/// friction kept and the contact closed (see [`closed_loop_eigenvalues`]).
pub(super) fn model_eigenvalues(model: &Model) -> Result<Vec<c64>, EmaError> {
    let options = LinearOptions {
        ideal_gear: false,
        remove_friction: false,
        ..LinearOptions::default()
    };
    let model = crate::analysis::state_space(model, &options, None, &[])?;
    let analysis = modal_analysis(&model, &[])?;
    Ok(analysis
        .modes
        .iter()
        .map(|mode| mode.eigenvalue)
        .chain(
            analysis
                .real_poles
                .iter()
                .map(|p| c64::new(p.eigenvalue, 0.0)),
        )
        .collect())
}

/// Largest step for which RK4 is stable on the decaying eigenvalue `lambda` (`|R(hλ)| ≤ 1`),
/// found by bisection along the ray `hλ` from the origin, s; `None` when it does not decay.
fn rk4_step_limit_for(lambda: c64) -> Option<f64> {
    if lambda.re.is_nan() || lambda.re >= 0.0 || !lambda.norm().is_finite() {
        return None;
    }
    // |R| > 1 beyond |z| = 3 on every ray into the left half-plane (the region's farthest
    // point, on the real axis, is at 2.785).
    let mut stable = 0.0;
    let mut unstable = 3.0 / lambda.norm();
    for _ in 0..60 {
        let h = 0.5 * (stable + unstable);
        if rk4_amplification(lambda * h).norm() <= 1.0 {
            stable = h;
        } else {
            unstable = h;
        }
    }
    Some(stable)
}

/// The eigenvalue of `eigenvalues` that limits RK4's stable step most, with that limit, s;
/// `None` when no eigenvalue decays (stability sets no limit).
fn rk4_limiting_eigenvalue(eigenvalues: &[c64]) -> Option<(c64, f64)> {
    eigenvalues
        .iter()
        .filter_map(|&lambda| rk4_step_limit_for(lambda).map(|limit| (lambda, limit)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Largest step for which RK4 is stable on every decaying eigenvalue of `eigenvalues`
/// (`|R(hλ)| ≤ 1`), s; `None` when no eigenvalue decays (no limit from stability).
pub fn rk4_stable_step_limit(eigenvalues: &[c64]) -> Option<f64> {
    rk4_limiting_eigenvalue(eigenvalues).map(|(_, limit)| limit)
}

/// Refuses a fixed step that RK4 cannot keep stable on this actuator: one beyond the largest
/// stable step of some decaying eigenvalue λ of the linearised closed loop (`|R(hλ)| > 1`).
/// Such a run grows geometrically from the first step and ends in currents of 1e11 A or a
/// non-finite state. Unstable eigenvalues of the model itself (Re λ > 0) are not the step's
/// fault and are left to the run.
pub fn check_fixed_step(parameters: &EmaParameters, step: f64) -> Result<(), EmaError> {
    check_fixed_step_with(&closed_loop_eigenvalues(parameters)?, step)
}

/// [`check_fixed_step`] against the eigenvalues `eigenvalues`.
pub(super) fn check_fixed_step_with(eigenvalues: &[c64], step: f64) -> Result<(), EmaError> {
    let Some((lambda, limit)) = rk4_limiting_eigenvalue(eigenvalues) else {
        return Ok(());
    };
    let amplification = rk4_amplification(lambda * step).norm();
    if step <= limit || amplification <= 1.0 {
        return Ok(());
    }
    Err(EmaError::InvalidOption {
        name: "fixed_step".into(),
        value: format!("{} s", format_number(step)),
        allowed: format!(
            "at most {} s: the classical RK4 is unstable beyond it on this system (its \
             eigenvalue λ = {}{}{}i 1/s, {} Hz, grows by |R(hλ)| = {} per step at this step); \
             use a smaller step or an adaptive method (rosenbrock for stiff systems)",
            format_number(limit),
            format_number(lambda.re),
            if lambda.im < 0.0 { " − " } else { " + " },
            format_number(lambda.im.abs()),
            format_number(lambda.norm() / std::f64::consts::TAU),
            format_number(amplification)
        ),
    })
}
