//! How a scenario is solved: from rest over its span, with its breakpoints, by the chosen
//! method, its metric grid shown to an observer.

use super::options::{Method, SimulationOptions};
use super::setup::ScenarioSetup;
use crate::error::EmaError;
use ema_solver::integrate::{
    Automatic, DormandPrince, FixedStepOptions, Integrator, LinearlyImplicit,
    LinearlyImplicitOptions, Observer, Problem, Rk4, Rosenbrock, RosenbrockOptions, Sampling,
    Solution, SolverError, TrBdf2, TrBdf2Options,
};
use ema_solver::system::OdeSystem;

/// Solves `system` from rest over the setup's span, with the command's breakpoints, by the
/// method of `options`, showing `observer` the setup's uniform metric grid. [`run_declared`]
/// does this for any declared model; any other system (a reference implementation) is
/// solved exactly the same way, its metrics read by [`MetricNames`].
///
/// [`run_declared`]: super::run_declared
/// [`MetricNames`]: super::MetricNames
pub fn solve_scenario<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    system: &S,
    setup: &ScenarioSetup,
    options: &SimulationOptions,
    observer: &mut O,
) -> Result<Solution, EmaError> {
    solve_scenario_with_breakpoints(system, setup, &[], options, observer)
}

/// [`solve_scenario`] with the instants `extra_breakpoints` (s; a fault's onset) where the
/// right-hand side also jumps, besides the command's.
pub fn solve_scenario_with_breakpoints<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    system: &S,
    setup: &ScenarioSetup,
    extra_breakpoints: &[f64],
    options: &SimulationOptions,
    observer: &mut O,
) -> Result<Solution, EmaError> {
    let initial = vec![0.0; system.dimension()];
    let span = (0.0, setup.end_time);
    solve_scenario_span(
        system,
        setup,
        span,
        &initial,
        extra_breakpoints,
        options,
        observer,
    )
}

/// [`solve_scenario_with_breakpoints`] over `(start_time, end_time)` from `initial` (a run
/// resumed at an instant where its driver changes an input, such as a sensor's sample).
pub fn solve_scenario_span<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    system: &S,
    setup: &ScenarioSetup,
    (start_time, end_time): (f64, f64),
    initial: &[f64],
    extra_breakpoints: &[f64],
    options: &SimulationOptions,
    observer: &mut O,
) -> Result<Solution, EmaError> {
    if let Method::FixedStep(step) | Method::LinearlyImplicit(step) = options.method {
        // The fixed-step methods' step count is known: refuse at once rather than after
        // spending the whole budget.
        let needed = ((end_time - start_time) / step).ceil();
        if step.is_finite() && step > 0.0 && needed > options.max_steps as f64 {
            return Err(EmaError::Solver(SolverError::StepBudgetExceeded {
                time: start_time,
                step,
                max_steps: options.max_steps,
            }));
        }
    }
    let mut breakpoints = setup.command.discontinuities(options.command_rate_used);
    if !extra_breakpoints.is_empty() {
        breakpoints.extend(
            extra_breakpoints
                .iter()
                .filter(|&&t| t > start_time && t < end_time),
        );
        breakpoints.sort_by(f64::total_cmp);
        breakpoints.dedup();
    }
    let problem = Problem {
        start_time,
        end_time,
        initial_state: initial,
        breakpoints: &breakpoints,
    };
    // The grid for every metric, and every accepted step's end for the maxima (spec §6: a
    // peak between two grid points is not missed). An observer that ignores step ends sees
    // the grid alone.
    let sampling = Sampling::UniformAndSteps {
        interval: setup.sample_interval,
    };
    let adaptive = options.adaptive_options();
    Ok(match options.method {
        Method::Auto => Automatic::with_linear_solver(adaptive, options.linear_solver)?
            .solve(system, &problem, &sampling, observer)?,
        Method::Adaptive => {
            DormandPrince::new(adaptive)?.solve(system, &problem, &sampling, observer)?
        }
        Method::FixedStep(step) => Rk4::new(FixedStepOptions {
            step,
            max_steps: options.max_steps,
            wall_clock_limit_s: options.wall_clock_limit_s,
        })?
        .solve(system, &problem, &sampling, observer)?,
        Method::LinearlyImplicit(step) => LinearlyImplicit::new(LinearlyImplicitOptions {
            step,
            max_steps: options.max_steps,
            wall_clock_limit_s: options.wall_clock_limit_s,
            // A Jacobian kept for 5 or more 1 ms steps lets the EMA diverge (the contact and
            // the friction band change it): a new one every step.
            jacobian_interval: Some(1),
        })?
        .solve(system, &problem, &sampling, observer)?,
        Method::Rosenbrock => Rosenbrock::new(RosenbrockOptions {
            // The scenarios' breakpoints are the command's nodes: the command enters the
            // right-hand side additively, so ∂f/∂x does not change there and the Jacobian is
            // kept across them.
            refresh_jacobian_at_breakpoints: false,
            linear_solver: options.linear_solver,
            ..RosenbrockOptions::from_adaptive(&adaptive)
        })?
        .solve(system, &problem, &sampling, observer)?,
        Method::TrBdf2 => TrBdf2::new(TrBdf2Options {
            linear_solver: options.linear_solver,
            ..TrBdf2Options::from_adaptive(&adaptive)
        })?
        .solve(system, &problem, &sampling, observer)?,
    })
}
