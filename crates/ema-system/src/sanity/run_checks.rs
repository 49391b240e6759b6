//! What is refused before a run starts: a largest step that cannot finish, a fixed step that
//! cannot be stable, tolerances bounded by values their parameters refuse, and a plain run
//! that asks for the winding's heating.

use super::rk4_stability::{check_fixed_step_with, model_eigenvalues};
use crate::error::{EmaError, format_number};
use crate::parameters::EmaParameters;
use crate::scenario::{Method, ScenarioSetup, SimulationOptions};
use ema_solver::integrate::SolverError;
use ema_solver::model::Model;

/// Refuses a largest step that could never finish the run: a step below the round-off of the
/// time at the end of the run (there `t + h == t`, and the run would stall until the budget
/// is spent), or one that needs more than the step budget (`end_time / max_step` steps at
/// least): that is [`SolverError::StepBudgetExceeded`] at t = 0, as for a fixed step.
pub fn check_step_limits(options: &SimulationOptions, end_time: f64) -> Result<(), EmaError> {
    if matches!(options.method, Method::FixedStep(_)) || !options.max_step.is_finite() {
        return Ok(());
    }
    let max_step = options.max_step;
    let bad = |allowed: String| EmaError::InvalidOption {
        name: "max_step".into(),
        value: format!("{} s", format_number(max_step)),
        allowed,
    };
    let round_off = 4.0 * f64::EPSILON * end_time.abs();
    if max_step <= round_off {
        return Err(bad(format!(
            "> {} s: a smaller step is below the round-off of t = {} s, so the run could not \
             advance",
            format_number(round_off),
            format_number(end_time)
        )));
    }
    // Each step is at most `max_step`, so the run needs at least this many: when the budget
    // is smaller, refuse now (as for the fixed step) instead of after spending it.
    if end_time / max_step > options.max_steps as f64 {
        return Err(EmaError::Solver(SolverError::StepBudgetExceeded {
            time: 0.0,
            step: max_step,
            max_steps: options.max_steps,
        }));
    }
    Ok(())
}

/// Every check that can be made before a run of `model` starts: the largest step against
/// the run's length and the budget, and a fixed step against the fastest eigenvalue of its
/// closed loop.
pub fn check_before_model_run(
    model: &Model,
    setup: &ScenarioSetup,
    options: &SimulationOptions,
) -> Result<(), EmaError> {
    check_step_limits(options, setup.end_time)?;
    if let Method::FixedStep(step) = options.method
        && step.is_finite()
        && step > 0.0
    {
        check_fixed_step_with(&model_eigenvalues(model)?, step)?;
    }
    Ok(())
}

/// Refuses a tolerance whose draws are bounded (a uniform distribution, a truncated normal)
/// by a value its parameter refuses (a stiffness to 1e300 N/m, a negative mass): every
/// sample there would fail, so the study is refused before it runs, naming the bound. An
/// unbounded normal is not refused: its tails may fail a few samples, which say so.
pub fn check_tolerance_bounds(
    base: &EmaParameters,
    tolerances: &crate::monte_carlo::ToleranceSet,
) -> Result<(), EmaError> {
    check_tolerance_bounds_for(&crate::design::ParameterSets::single(*base), tolerances)
}

/// As [`check_tolerance_bounds`] for a design's parameter sets (scoped keys).
pub fn check_tolerance_bounds_for(
    base: &crate::design::ParameterSets,
    tolerances: &crate::monte_carlo::ToleranceSet,
) -> Result<(), EmaError> {
    use crate::monte_carlo::Distribution;
    for tolerance in tolerances.tolerances() {
        let (what, (lower, upper)) = match tolerance.distribution {
            Distribution::Uniform { lower, upper } => ("lower/upper", (lower, upper)),
            Distribution::Normal {
                truncation: Some(bounds),
                ..
            } => ("truncate", bounds),
            Distribution::Normal { .. } => continue,
        };
        for bound in [lower, upper] {
            let mut probe = base.clone();
            if let Err(error) = probe.set_number(&tolerance.key, bound) {
                return Err(EmaError::InvalidOption {
                    name: format!("tolerance of {}: {what}", tolerance.key),
                    value: crate::error::format_number(bound),
                    allowed: format!(
                        "values the parameter takes, since the draws reach it ({})",
                        error.root()
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Refuses what a plain scenario run cannot honour: `thermal.enabled`, since the plain
/// scenarios are the spec's model and the winding's thermal network (two more states, hours
/// of time constant, its ambient and insulation limits) runs in a mission run. Without this,
/// such a run would fail later as a divergence, blaming the parameters.
pub fn check_plain_run(parameters: &EmaParameters) -> Result<(), EmaError> {
    if parameters.thermal.enabled {
        return Err(EmaError::InvalidOption {
            name: "thermal.enabled".into(),
            value: "true".into(),
            allowed: "false in a plain scenario run: the winding's thermal network runs in a \
                      mission run (`ema simulate --thermal`, or \
                      `ema_system::mission::run_mission`)"
                .into(),
        });
    }
    Ok(())
}

/// [`check_before_model_run`] of the reference actuator on `parameters`.
pub fn check_before_run(
    parameters: &EmaParameters,
    setup: &ScenarioSetup,
    options: &SimulationOptions,
) -> Result<(), EmaError> {
    let (model, _) = crate::actuator::reference_model(parameters)?;
    check_before_model_run(&model, setup, options)
}
