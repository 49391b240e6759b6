//! The default against diffsol's implicit methods on the monolithic model with its
//! hand-written analytic Jacobian, each at the loosest tolerances (of the decades tried) at
//! which it meets the accuracy rule: warm (every solver once per round, in alternation, in
//! one process; medians) and cold (the first solve of a fresh process: this program runs
//! itself once per solver and round, in alternation; medians). It prints, per scenario, each
//! solver's median wall time, its ratio to the default's, and what its run cost.
//!
//! Run: `cargo run --release -p ema-bench --example race -- [ROUNDS]` (21 by default).
#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs, dead_code)]

#[path = "../benches/peers/diffsol.rs"]
mod diffsol_peer;

use diffsol_peer::{Peer, run, tolerances};
use ema_system::{EmaParameters, Metrics, NoTrace, Scenario, SimulationOptions, run_scenario};
use std::time::Instant;

/// The solvers raced: the default, then the peers.
const SOLVERS: [&str; 4] = [
    "ema_default",
    "diffsol_trbdf2",
    "diffsol_esdirk34",
    "diffsol_bdf",
];

/// One solve of `solver` on `scenario`: its wall time, s, and a line of what it cost.
fn solve(solver: &str, scenario: Scenario) -> (f64, String) {
    let started = Instant::now();
    if solver == "ema_default" {
        let report = run_scenario(
            &EmaParameters::default(),
            scenario,
            None,
            &SimulationOptions::default(),
            &mut NoTrace,
        )
        .unwrap();
        let wall = started.elapsed().as_secs_f64();
        let s = report.statistics;
        (
            wall,
            format!(
                "{} steps, {} rejected, {} rhs, {} Jacobians, {} factorisations; {}",
                s.accepted_steps,
                s.rejected_steps,
                s.rhs_evaluations,
                s.jacobian_evaluations,
                s.factorisations,
                rule_b(&report.metrics)
            ),
        )
    } else {
        let peer = Peer::ALL.into_iter().find(|p| p.name() == solver).unwrap();
        let (rtol, atol) = tolerances(peer);
        let result = run(peer, scenario, rtol, atol);
        let wall = started.elapsed().as_secs_f64();
        (
            wall,
            format!(
                "rtol {rtol:e}: {} steps, {} rejected (error test), {} rhs, {} J·v ({} \
                 Jacobians of 14), {} factorisations (LU setups); {}",
                result.steps,
                result.error_test_failures,
                result.rhs_evaluations,
                result.jacobian_vector_products,
                result.jacobian_vector_products / 14,
                result.linear_solver_setups,
                rule_b(&result.metrics)
            ),
        )
    }
}

/// The metrics of the accuracy rule.
fn rule_b(metrics: &Metrics) -> String {
    match metrics {
        Metrics::Step(m) => format!(
            "overshoot {:.5} %, residual {:.6e} m",
            m.overshoot_percent, m.residual_p2p_m
        ),
        Metrics::Profile(m) => format!("max error {:.6e} m", m.max_error_m),
    }
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn scenario_named(name: &str) -> Scenario {
    match name {
        "step" => Scenario::Step,
        _ => Scenario::Profile,
    }
}

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    if arguments.first().map(String::as_str) == Some("once") {
        // A fresh process: one solve, its wall time on stdout.
        let (wall, _) = solve(&arguments[1], scenario_named(&arguments[2]));
        println!("{wall:e}");
        return;
    }
    let rounds: usize = arguments.first().map_or(21, |a| a.parse().unwrap());
    let me = std::env::current_exe().unwrap();
    for scenario in [Scenario::Profile, Scenario::Step] {
        let mut warm = vec![Vec::new(); SOLVERS.len()];
        let mut cold = vec![Vec::new(); SOLVERS.len()];
        let mut costs = vec![String::new(); SOLVERS.len()];
        for _ in 0..rounds {
            for (i, solver) in SOLVERS.iter().enumerate() {
                let output = std::process::Command::new(&me)
                    .args(["once", solver, &scenario.to_string()])
                    .output()
                    .unwrap();
                let text = String::from_utf8(output.stdout).unwrap();
                cold[i].push(text.trim().parse::<f64>().unwrap());
            }
            for (i, solver) in SOLVERS.iter().enumerate() {
                let (wall, cost) = solve(solver, scenario);
                warm[i].push(wall);
                costs[i] = cost;
            }
        }
        let (warm, cold): (Vec<f64>, Vec<f64>) = (
            warm.into_iter().map(median).collect(),
            cold.into_iter().map(median).collect(),
        );
        println!("{scenario}: medians of {rounds} rounds, ms (ratio = peer / default)");
        for (i, solver) in SOLVERS.iter().enumerate() {
            println!(
                "  {solver:<17} warm {:>8.3} ({:>5.2}×)  cold {:>8.3} ({:>5.2}×)  {}",
                1e3 * warm[i],
                warm[i] / warm[0],
                1e3 * cold[i],
                cold[i] / cold[0],
                costs[i]
            );
        }
        let best = |times: &[f64]| times[1..].iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "  the best peer against the default: warm {:.2}×, cold {:.2}×",
            best(&warm) / warm[0],
            best(&cold) / cold[0]
        );
        if scenario == Scenario::Profile {
            println!(
                "  the default's real-time factor: {:.0}× (warm), {:.0}× (cold)",
                40.0 / warm[0],
                40.0 / cold[0]
            );
        }
    }
}
