//! The `profile` and `step` scenarios by Dormand–Prince and by Rosenbrock (ROS34PW2), each at
//! its converged default tolerances: every metric of both, their relative difference, the
//! solver statistics and the best-of-5 wall time.
//!
//! Run: `cargo run --release -p ema-bench --example rosenbrock_profile [rtol [atol]]` (the
//! optional arguments replace Rosenbrock's tolerances, to explore how loose they can go).
#![allow(clippy::unwrap_used)]

use ema_system::sweep::{PointResult, row_metrics};
use ema_system::{EmaParameters, NoTrace, RunReport, Scenario, SimulationOptions, run_scenario};

/// The best of five runs (the metrics are the same every time).
fn best_of_five(scenario: Scenario, options: &SimulationOptions) -> RunReport {
    let parameters = EmaParameters::default();
    (0..5)
        .map(|_| run_scenario(&parameters, scenario, None, options, &mut NoTrace).unwrap())
        .min_by(|a, b| a.wall_time_s.total_cmp(&b.wall_time_s))
        .unwrap()
}

fn main() {
    let arguments: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let mut rosenbrock = SimulationOptions::rosenbrock();
    if let Some(rtol) = arguments.first() {
        rosenbrock.relative_tolerance = *rtol;
    }
    if let Some(atol) = arguments.get(1) {
        rosenbrock.absolute_tolerance = *atol;
    }
    for scenario in [Scenario::Profile, Scenario::Step] {
        let explicit = best_of_five(scenario, &SimulationOptions::default());
        let implicit = best_of_five(scenario, &rosenbrock);
        println!("== {scenario}");
        let a = row_metrics(&PointResult::Run(explicit));
        let b = row_metrics(&PointResult::Run(implicit));
        for ((name, x), (_, y)) in a.iter().zip(&b) {
            if let (Some(x), Some(y)) = (x, y) {
                println!(
                    "  {name:>18}: {x:>14.6e} {y:>14.6e}  ({:.2e} relative)",
                    ((x - y) / x).abs()
                );
            }
        }
        for (label, run) in [("dormand-prince", explicit), ("rosenbrock", implicit)] {
            let s = run.statistics;
            println!(
                "  {label:>14}: {} steps ({} rejected), {} rhs, {} Jacobians, {} factorisations, \
                 {:.2} ms",
                s.accepted_steps,
                s.rejected_steps,
                s.rhs_evaluations,
                s.jacobian_evaluations,
                s.factorisations,
                run.wall_time_s * 1e3
            );
        }
    }
}
