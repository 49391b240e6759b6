//! Runs the `profile` scenario once (40 s simulated) through `run_scenario`, or with
//! `monolithic` as the first argument the same solve on [`MonolithicEma`] (`actuator-solve`:
//! that solve on the actuator, as the bench's `scenario/profile_dopri_*` pair), and prints the
//! solver statistics and the wall time: a small binary for `perf record` or callgrind. A
//! second argument repeats the run that many times (for more profiler samples); a third, `step`,
//! runs the step scenario instead, and a fourth names the method (`trbdf2`, `adaptive`,
//! `rosenbrock`; the automatic default otherwise).
#![allow(clippy::unwrap_used)]

use ema_bench::{MonolithicEma, drive};
use ema_solver::integrate::Sampling;
use ema_solver::system::OdeSystem;
use ema_system::solver_choice::DEFAULT_FIXED_STEP;
use ema_system::{
    Actuator, EmaParameters, MethodChoice, NoTrace, Scenario, SimulationOptions, run_scenario,
};
use std::time::Instant;

fn main() {
    let parameters = EmaParameters::default();
    let method = std::env::args()
        .nth(4)
        .map_or(Ok(MethodChoice::Auto), |name| name.parse::<MethodChoice>())
        .unwrap()
        .method(DEFAULT_FIXED_STEP);
    let options = SimulationOptions {
        method,
        ..SimulationOptions::default()
    };
    let scenario = match std::env::args().nth(3).as_deref() {
        Some("step") => Scenario::Step,
        _ => Scenario::Profile,
    };
    let which = std::env::args().nth(1).unwrap_or_default();
    let repeat: usize = std::env::args()
        .nth(2)
        .and_then(|n| n.parse().ok())
        .unwrap_or(1);
    for _ in 0..repeat {
        run_once(&which, scenario, &parameters, &options);
    }
}

fn run_once(
    which: &str,
    scenario: Scenario,
    parameters: &EmaParameters,
    options: &SimulationOptions,
) {
    let started = Instant::now();
    if which == "monolithic" || which == "actuator-solve" {
        let (command, end, interval) = drive::scenario_setup(scenario).unwrap();
        let monolithic = MonolithicEma::new(parameters, command.clone()).unwrap();
        let actuator = Actuator::new(parameters, command.clone()).unwrap();
        let system: &dyn OdeSystem = if which == "monolithic" {
            &monolithic
        } else {
            &actuator
        };
        let mut summary = drive::ProfileSummary::default();
        let solution = drive::solve(
            system,
            &command,
            end,
            &drive::adaptive_options(options),
            &Sampling::Uniform { interval },
            &mut |t: f64, x: &[f64]| summary.add(&command, t, x),
        )
        .unwrap();
        let wall = started.elapsed().as_secs_f64();
        println!(
            "{which}: {:?} wall {wall:.4} s, max error {:.4e} m",
            solution.statistics, summary.max_error_m
        );
    } else {
        let report = run_scenario(parameters, scenario, None, options, &mut NoTrace).unwrap();
        let wall = started.elapsed().as_secs_f64();
        println!(
            "actuator: {:?} wall {wall:.4} s (solve {:.4} s), {:?}",
            report.statistics, report.wall_time_s, report.metrics
        );
    }
}
