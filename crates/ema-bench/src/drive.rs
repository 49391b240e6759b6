//! The solver set-up of [`ema_system::run_scenario`], for any [`OdeSystem`].
//!
//! `run_scenario` builds an [`ema_system::Actuator`], a [`DormandPrince`] from
//! [`SimulationOptions`], the command's breakpoints and a uniform sampling grid, and shows
//! every sample to an observer that re-evaluates the actuator's signals. The functions here do
//! the same for a system of the caller's choice, so that the block-assembled actuator and the
//! monolithic twin are solved by exactly the same method with exactly the same stops.

use crate::monolithic::layout;
use ema_solver::integrate::{
    AdaptiveOptions, DormandPrince, Integrator, Observer, Problem, Sampling, Solution, SolverError,
};
use ema_solver::system::OdeSystem;
use ema_system::{Command, EmaError, Scenario, SimulationOptions};

/// The command, end time and metric grid of a scenario, as `run_scenario` sets them up
/// (the built-in profile for [`Scenario::Profile`]).
///
/// # Errors
/// [`EmaError`] when the built-in profile does not load.
pub fn scenario_setup(scenario: Scenario) -> Result<(Command, f64, f64), EmaError> {
    let setup = ema_system::scenario::scenario_setup(scenario, None)?;
    Ok((setup.command, setup.end_time, setup.sample_interval))
}

/// The adaptive options `run_scenario` derives from `options`.
pub fn adaptive_options(options: &SimulationOptions) -> AdaptiveOptions {
    options.adaptive_options()
}

/// Solves `system` from rest over `[0, end_time]` with `command`'s breakpoints, by the
/// Dormand–Prince of `options` (as `run_scenario` does), showing `observer` the `sampling`
/// times.
///
/// # Errors
/// [`SolverError`] from the options or the solve.
pub fn solve<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
    system: &S,
    command: &Command,
    end_time: f64,
    options: &AdaptiveOptions,
    sampling: &Sampling,
    observer: &mut O,
) -> Result<Solution, SolverError> {
    let breakpoints = command.breakpoints();
    let initial = vec![0.0; system.dimension()];
    let problem = Problem {
        start_time: 0.0,
        end_time,
        initial_state: &initial,
        breakpoints: &breakpoints,
    };
    DormandPrince::new(options.clone())?.solve(system, &problem, sampling, observer)
}

/// The profile metrics' core, accumulated from the samples: max and RMS of `x_cmd − xr`,
/// peak |i| and |ωm| (what `run_scenario`'s profile accumulator computes, without the extra
/// evaluation of the signals at each sample).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProfileSummary {
    /// max |x_cmd − xr|, m.
    pub max_error_m: f64,
    /// Sum of (x_cmd − xr)², m².
    pub sum_squared_error: f64,
    /// Number of samples.
    pub samples: usize,
    /// max |i|, A.
    pub peak_current_a: f64,
    /// max |ωm|, rad/s.
    pub peak_speed_rad_s: f64,
}

impl ProfileSummary {
    /// Adds the sample `state` at `time` of a run following `command`.
    pub fn add(&mut self, command: &Command, time: f64, state: &[f64]) {
        let (x_cmd, _) = command.value_and_rate(time);
        let rod = state.get(layout::ROD_POSITION).copied().unwrap_or(f64::NAN);
        let error = x_cmd - rod;
        self.max_error_m = self.max_error_m.max(error.abs());
        self.sum_squared_error += error * error;
        self.samples += 1;
        self.peak_current_a = self.peak_current_a.max(
            state
                .get(layout::CURRENT)
                .copied()
                .unwrap_or(f64::NAN)
                .abs(),
        );
        self.peak_speed_rad_s = self.peak_speed_rad_s.max(
            state
                .get(layout::MOTOR_SPEED)
                .copied()
                .unwrap_or(f64::NAN)
                .abs(),
        );
    }

    /// RMS of `x_cmd − xr`, m.
    pub fn rms_error_m(&self) -> f64 {
        (self.sum_squared_error / self.samples.max(1) as f64).sqrt()
    }
}
