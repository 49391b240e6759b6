//! diffsol's TR-BDF2, ESDIRK34 and BDF on the monolithic model at given tolerances: the metrics
//! and what each run cost, to choose the tolerances at which each meets the accuracy rule of
//! docs/performance.md (profile max error, step overshoot and residual within 0.1 % of
//! converged).
//!
//! Run: `cargo run --release -p ema-bench --example peers -- RTOL ATOL [PEER [SCENARIO]]` with
//! PEER one of
//! `diffsol_trbdf2`, `diffsol_esdirk34`, `diffsol_bdf` (all by default) and SCENARIO `step` or
//! `profile` (both by default), e.g. `peers 1e-3 1e-6 diffsol_trbdf2 profile` under callgrind.
#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs, dead_code)]

#[path = "../benches/peers/diffsol.rs"]
mod diffsol_peer;

use diffsol_peer::{Peer, run};
use ema_system::Scenario;
use ema_system::sweep::{PointResult, row_metrics};

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let rtol: f64 = arguments.first().map_or(1e-4, |a| a.parse().unwrap());
    let atol: f64 = arguments.get(1).map_or(1e-7, |a| a.parse().unwrap());
    let only = arguments.get(2).cloned();
    let only_scenario = arguments.get(3).cloned();
    for peer in Peer::ALL {
        if only.as_deref().is_some_and(|name| name != peer.name()) {
            continue;
        }
        for scenario in [Scenario::Step, Scenario::Profile] {
            if only_scenario
                .as_deref()
                .is_some_and(|name| name != scenario.to_string())
            {
                continue;
            }
            let started = std::time::Instant::now();
            let result = run(peer, scenario, rtol, atol);
            let wall = started.elapsed().as_secs_f64();
            println!(
                "== {} {scenario} rtol {rtol:e} atol {atol:e}: {} steps, {} error-test failures, \
                 {} Newton iterations, {} LU setups, {} rhs ({} J·v), {:.3} ms",
                peer.name(),
                result.steps,
                result.error_test_failures,
                result.newton_iterations,
                result.linear_solver_setups,
                result.rhs_evaluations,
                result.jacobian_vector_products,
                wall * 1e3
            );
            let report = ema_system::RunReport {
                metrics: result.metrics,
                statistics: ema_solver::integrate::Statistics::default(),
                wall_time_s: wall,
            };
            for (name, value) in row_metrics(&PointResult::Run(report)) {
                if let Some(value) = value {
                    println!("  {name:>18}: {value:.9e}");
                }
            }
        }
    }
}
