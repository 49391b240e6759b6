//! Every method on the `step` and `profile` scenarios at given tolerances: the metrics, the
//! solver statistics, the best-of-`repeat` wall time, and which method `auto` picks.
//!
//! Run: `cargo run --release -p ema-bench --example methods -- METHOD RTOL ATOL [REPEAT]
//! [PROFILE_SECONDS]` with METHOD one of `auto`, `adaptive`, `trbdf2`, `rosenbrock`, `rk4` or `ros2` (at 1 ms); e.g.
//! `methods trbdf2 1e-5 1e-8 5`; `methods ros2-sweep` runs ROS2 at 1 ms with several Jacobian
//! intervals. A PROFILE_SECONDS beyond 40 repeats the built-in profile
//! end to end that many seconds long (400 s: the long profile of docs/performance.md).
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use ema_solver::integrate::{Automatic, Problem};
use ema_system::sweep::{PointResult, row_metrics};
use ema_system::{
    Actuator, Command, EmaParameters, MethodChoice, NoTrace, ProfileTable, RunReport, Scenario,
    SimulationOptions, run_scenario,
};

/// The built-in profile repeated end to end up to `seconds`.
fn long_profile(seconds: f64) -> ProfileTable {
    let builtin = ProfileTable::builtin().unwrap();
    let (times, positions) = (builtin.times(), builtin.positions());
    let period = times[times.len() - 1] - times[0];
    let (mut t, mut x) = (Vec::new(), Vec::new());
    let mut offset = 0.0;
    while offset < seconds {
        for (&time, &position) in times.iter().zip(positions) {
            let shifted = time + offset;
            if t.last().is_none_or(|&last| shifted > last) && shifted <= seconds {
                t.push(shifted);
                x.push(position);
            }
        }
        offset += period;
    }
    ProfileTable::new(t, x).unwrap()
}

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    // `ros2-sweep`: ROS2 at 1 ms with a new Jacobian every 1, 5, 20, 100 steps or never.
    if arguments.first().map(String::as_str) == Some("ros2-sweep") {
        for interval in [Some(1), Some(5), Some(20), Some(100), None] {
            for scenario in [Scenario::Step, Scenario::Profile] {
                let started = std::time::Instant::now();
                let result = ros2_metrics(scenario, 1e-3, interval);
                println!(
                    "ros2 1 ms, Jacobian every {interval:?} steps, {scenario} ({:.1} ms): {result:?}",
                    started.elapsed().as_secs_f64() * 1e3
                );
            }
        }
        return;
    }
    let method = arguments
        .first()
        .map_or(Ok(MethodChoice::Auto), |name| name.parse::<MethodChoice>())
        .unwrap()
        .method(1e-3);
    let number = |index: usize, default: f64| {
        arguments
            .get(index)
            .map_or(default, |a| a.parse::<f64>().unwrap())
    };
    let options = SimulationOptions {
        method,
        relative_tolerance: number(1, 1e-5),
        absolute_tolerance: number(2, 1e-8),
        ..SimulationOptions::default()
    };
    let repeat = number(3, 1.0) as usize;
    let profile_seconds = number(4, 40.0);
    let parameters = EmaParameters::default();
    let table = (profile_seconds > 40.0).then(|| long_profile(profile_seconds));
    for scenario in [Scenario::Step, Scenario::Profile] {
        let runs: Result<Vec<RunReport>, _> = (0..repeat.max(1))
            .map(|_| {
                run_scenario(
                    &parameters,
                    scenario,
                    table.as_ref(),
                    &options,
                    &mut NoTrace,
                )
            })
            .collect();
        let best = match runs {
            Ok(runs) => runs
                .into_iter()
                .min_by(|a, b| a.wall_time_s.total_cmp(&b.wall_time_s))
                .unwrap(),
            Err(error) => {
                println!("== {scenario} {method:?}: {error}");
                continue;
            }
        };
        let setup = ema_system::scenario::scenario_setup(scenario, table.as_ref()).unwrap();
        let actuator = Actuator::new(&parameters, setup.command.clone()).unwrap();
        let initial = vec![0.0; 14];
        let breakpoints = match &setup.command {
            Command::Step { time, .. } => vec![*time],
            Command::Profile(_) => Vec::new(),
        };
        let choice = Automatic::choose(
            &actuator,
            &Problem {
                start_time: 0.0,
                end_time: setup.end_time,
                initial_state: &initial,
                breakpoints: &breakpoints,
            },
        )
        .unwrap();
        let s = best.statistics;
        println!(
            "== {scenario} ({} s) {method:?} rtol {:e} atol {:e}: {} steps ({} rejected), {} rhs, \
             {} Jacobians, {} factorisations, {:.3} ms; auto: stiff {} (rho {:.3e} 1/s, {:.0} \
             explicit steps)",
            setup.end_time,
            options.relative_tolerance,
            options.absolute_tolerance,
            s.accepted_steps,
            s.rejected_steps,
            s.rhs_evaluations,
            s.jacobian_evaluations,
            s.factorisations,
            best.wall_time_s * 1e3,
            choice.stiff,
            choice.spectral_radius,
            choice.explicit_steps,
        );
        for (name, value) in row_metrics(&PointResult::Run(best)) {
            if let Some(value) = value {
                println!("  {name:>18}: {value:.9e}");
            }
        }
    }
}

/// The fixed-step ROS2 at `step` with a new Jacobian every `interval` steps (`None`: frozen)
/// on `scenario`: its metrics, or the error that stopped it.
pub fn ros2_metrics(
    scenario: Scenario,
    step: f64,
    interval: Option<usize>,
) -> Result<(ema_system::Metrics, ema_solver::integrate::Statistics), String> {
    use ema_solver::integrate::{Integrator, LinearlyImplicit, LinearlyImplicitOptions, Sampling};
    use ema_system::scenario::{MetricAccumulator, scenario_setup};
    let setup = scenario_setup(scenario, None).map_err(|e| e.to_string())?;
    let actuator = Actuator::new(&EmaParameters::default(), setup.command.clone())
        .map_err(|e| e.to_string())?;
    let initial = vec![0.0; 14];
    let breakpoints = setup.command.discontinuities(false);
    let problem = Problem {
        start_time: 0.0,
        end_time: setup.end_time,
        initial_state: &initial,
        breakpoints: &breakpoints,
    };
    let solver = LinearlyImplicit::new(LinearlyImplicitOptions {
        step,
        jacobian_interval: interval,
        ..LinearlyImplicitOptions::default()
    })
    .map_err(|e| e.to_string())?;
    let states = ema_system::MetricNames::default()
        .resolve(actuator.model())
        .map_err(|e| e.to_string())?;
    let mut accumulator = MetricAccumulator::new(scenario, &setup.command, states);
    let solution = solver
        .solve(
            &actuator,
            &problem,
            &Sampling::Uniform {
                interval: setup.sample_interval,
            },
            &mut |t: f64, x: &[f64]| accumulator.add(t, x, setup.command.value_and_rate(t).0),
        )
        .map_err(|e| e.to_string())?;
    Ok((accumulator.finish(), solution.statistics))
}
