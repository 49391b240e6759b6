//! Physical sanity of a run: what is refused before it starts (a fixed step that cannot be
//! stable, a largest step that cannot finish), what stops it as *diverged* (a state far beyond
//! any plausible bound), and which results are not results (non-finite metrics).
//!
//! The bounds are looked up by state name
//! ([`OdeSystem::state_name`](ema_solver::system::OdeSystem::state_name)), not by position, so that
//! they follow the model's layout whatever it becomes; a state whose name has no bound is not
//! checked.
//!
//! One file per concept: `bounds` (the states' bounds), `divergence` (the watch that stops a
//! run beyond them), `rk4_stability` (the largest stable fixed step), `run_checks` (what is
//! refused before a run) and `results` (which metrics are not results).

mod bounds;
mod divergence;
mod results;
mod rk4_stability;
mod run_checks;

pub use bounds::{
    DIVERGENCE_FACTOR, MIN_POSITION_SCALE_M, StateBound, model_state_bounds, state_bounds,
};
pub use divergence::{Divergence, DivergenceWatch};
pub use results::{check_metrics, relative_error_undefined_reason};
pub use rk4_stability::{check_fixed_step, rk4_amplification, rk4_stable_step_limit};
pub use run_checks::{
    check_before_model_run, check_before_run, check_plain_run, check_step_limits,
    check_tolerance_bounds, check_tolerance_bounds_for,
};

pub use crate::error::is_round_off_stall;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::Actuator;
    use crate::command::Command;
    use crate::error::EmaError;
    use crate::parameters::EmaParameters;
    use crate::scenario::{Method, Metrics, SimulationOptions};
    use ema_solver::c64;
    use ema_solver::integrate::{Observer, SolverError};
    use ema_solver::system::OdeSystem;

    #[test]
    fn rk4_stability_limit_on_the_real_and_imaginary_axes() {
        // Known boundary points of RK4's stability region: −2.785293563 on the real axis and
        // ±2√2 on the imaginary axis.
        let real = rk4_stable_step_limit(&[c64::new(-1.0, 0.0)]).unwrap();
        assert!((real - 2.785_293_563).abs() < 1e-8, "{real}");
        // A lightly damped pair just left of the imaginary axis: close to 2√2/|λ|.
        let lambda = c64::new(-1e-9, 1000.0);
        let limit = rk4_stable_step_limit(&[lambda]).unwrap();
        assert!((limit * 1000.0 - 2.0 * 2f64.sqrt()).abs() < 1e-3, "{limit}");
        // The tightest eigenvalue decides; growing ones do not count.
        let both = rk4_stable_step_limit(&[c64::new(-1.0, 0.0), c64::new(-10.0, 0.0)]).unwrap();
        assert!((both - 0.278_529_356_3).abs() < 1e-9);
        assert_eq!(rk4_stable_step_limit(&[c64::new(5.0, 1.0)]), None);
    }

    #[test]
    fn the_default_fixed_step_passes_and_a_large_one_is_refused() {
        let parameters = EmaParameters::default();
        check_fixed_step(&parameters, 1e-4).unwrap();
        let err = check_fixed_step(&parameters, 3.0).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("fixed_step") && text.contains("unstable"),
            "{text}"
        );
    }

    #[test]
    fn a_largest_step_that_cannot_finish_is_refused() {
        let mut options = SimulationOptions {
            max_step: 1e-300,
            ..SimulationOptions::default()
        };
        let err = check_step_limits(&options, 2.0).unwrap_err();
        assert!(err.to_string().contains("round-off"), "{err}");
        options.max_step = 1e-9;
        let err = check_step_limits(&options, 2.0).unwrap_err();
        assert!(
            matches!(
                err.solver_error(),
                Some(SolverError::StepBudgetExceeded { time, .. }) if *time == 0.0
            ),
            "{err}"
        );
        // 2 s / 1e-7 s = 2e7 steps: within the default budget of 5e7.
        options.max_step = 1e-7;
        check_step_limits(&options, 2.0).unwrap();
        options.max_step = f64::INFINITY;
        check_step_limits(&options, 2.0).unwrap();
    }

    #[test]
    fn bounds_follow_the_state_names_and_catch_a_runaway_state() {
        let parameters = EmaParameters::default();
        let command = Command::Step {
            time: 0.1,
            amplitude: 1e-3,
        };
        let actuator = Actuator::new(&parameters, command.clone()).unwrap();
        let bounds = state_bounds(&actuator, &parameters, &command);
        let names: Vec<&str> = bounds.iter().map(|b| b.name.as_str()).collect();
        for name in [
            "motor_current",
            "motor_speed",
            "motor_angle",
            "rod_position",
        ] {
            assert!(names.contains(&name), "{name} has no bound: {names:?}");
        }
        let current = bounds.iter().find(|b| b.name == "motor_current").unwrap();
        let limit = parameters.controller.current_limit;
        assert!(current.bound >= DIVERGENCE_FACTOR * limit);

        let mut seen = 0;
        let mut watch = DivergenceWatch::new(bounds.clone(), |_: f64, _: &[f64]| seen += 1);
        let mut state = vec![0.0; actuator.dimension()];
        watch.observe(0.0, &state);
        state[current.index] = 0.5 * current.bound;
        watch.observe(0.1, &state);
        assert!(watch.divergence().is_none());
        state[current.index] = -2.0 * current.bound;
        watch.observe(0.2, &state);
        let divergence = watch.divergence().unwrap().clone();
        assert_eq!(divergence.bound.name, "motor_current");
        assert_eq!(divergence.time, 0.2);
        let err = watch.verdict(Ok(())).unwrap_err();
        assert!(err.to_string().contains("diverged"), "{err}");
        assert!(err.to_string().contains("`motor_current`"), "{err}");
        assert_eq!(seen, 3);
    }

    #[test]
    fn a_run_past_the_step_limit_is_stopped_as_diverged_naming_the_state() {
        // RK4 at 1 ms, beyond the 0.3 ms limit: without the watch the solver stops on a
        // non-finite motor speed at t ≈ 0.235 s; the watch names the first state that
        // leaves its bound, earlier.
        let parameters = EmaParameters::default();
        let setup = crate::scenario::scenario_setup(crate::scenario::Scenario::Step, None).unwrap();
        let actuator = Actuator::new(&parameters, setup.command.clone()).unwrap();
        let options = SimulationOptions {
            method: Method::FixedStep(1e-3),
            ..SimulationOptions::default()
        };
        assert!(check_before_run(&parameters, &setup, &options).is_err());
        let bounds = state_bounds(&actuator, &parameters, &setup.command);
        let mut watch = DivergenceWatch::new(bounds, |_: f64, _: &[f64]| {});
        let solved = crate::scenario::solve_scenario(&actuator, &setup, &options, &mut watch);
        let err = watch.verdict(solved).unwrap_err();
        let EmaError::Diverged {
            state, time, value, ..
        } = &err
        else {
            panic!("{err}");
        };
        assert!(*time < 0.235, "{err}");
        assert!(!state.is_empty() && value.abs() > 0.0, "{err}");
        assert!(err.to_string().contains("smaller step"), "{err}");
    }

    #[test]
    fn undefined_and_non_finite_metrics() {
        let profile = |relative_error: f64, rms_error_m: f64| {
            Metrics::Profile(crate::scenario::ProfileMetrics {
                max_error_m: 1e-3,
                relative_error,
                rms_error_m,
                peak_current_a: 1.0,
                peak_speed_rad_s: 1.0,
            })
        };
        let constant = profile(f64::NAN, 1e-4);
        assert!(relative_error_undefined_reason(&constant).is_some());
        check_metrics(&constant).unwrap();
        let err = check_metrics(&profile(0.1, f64::INFINITY)).unwrap_err();
        assert!(err.to_string().contains("rms_error_m"), "{err}");
        assert!(relative_error_undefined_reason(&profile(0.1, 1e-4)).is_none());
    }
}
