//! Calls the right-hand side of a design N times, as the integrators call it (through
//! `&dyn OdeSystem`, inputs from the step's command), at the state the design reaches 12 s
//! into the command profile (as `rhs_loop` does for the reference): a small binary for
//! callgrind's instruction counts.
//!
//! ```text
//! cargo build --release -p ema-bench --example model_rhs
//! valgrind --tool=callgrind --toggle-collect='model_rhs::rhs_loop' \
//!     target/release/examples/model_rhs pair 10000
//! ```
//!
//! The first argument picks the design: `reference`, `pair`, `damper` (the reference with a
//! user's surface damper), `thermal` (the reference with its winding's heating), or
//! `fleetN` (N chains in pairs on N/2 surfaces); `jacobian` in front (`jacobian pair`) calls the
//! exact Jacobian instead, and `step METHOD` in front (`step trbdf2 fleet10`) runs the 1 mm
//! step scenario N times with that method (`rosenbrock`, `trbdf2`, `adaptive`) and prints its
//! statistics (toggle on `model_rhs::step_runs`); a third argument after N (`dense`,
//! `sparse`, `automatic`) picks the implicit methods' linear solver. Each loop is its own non-inlined function,
//! so `--toggle-collect` counts exactly the calls; divide by N. It prints the evaluation path
//! the design took.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_bench::designs::{MID_PROFILE_TIME as TIME, at_mid_profile, fleet, with_surface_damper};
use ema_solver::integrate::LinearSolver;
use ema_solver::system::OdeSystem;
use ema_system::EmaParameters;
use ema_system::design::{BuildOptions, Design};
use ema_system::stimulus::InputBindings;
use std::hint::black_box;

#[inline(never)]
fn rhs_loop(system: &dyn OdeSystem, state: &[f64], n: usize) -> f64 {
    let mut derivative = vec![0.0; state.len()];
    let mut sum = 0.0;
    for _ in 0..n {
        system.rhs(
            black_box(TIME),
            black_box(state),
            black_box(&mut derivative),
        );
        sum += derivative[2];
    }
    sum
}

#[inline(never)]
fn jacobian_loop(system: &dyn OdeSystem, state: &[f64], n: usize) -> f64 {
    let mut jacobian = vec![0.0; state.len() * state.len()];
    let mut sum = 0.0;
    for _ in 0..n {
        system.jacobian(black_box(TIME), black_box(state), black_box(&mut jacobian));
        sum += jacobian[2];
    }
    sum
}

#[inline(never)]
fn step_runs(
    declared: &ema_system::DeclaredModel,
    options: &ema_system::SimulationOptions,
    n: usize,
) -> ema_solver::integrate::Statistics {
    let setup = ema_system::scenario::scenario_setup(ema_system::Scenario::Step, None).unwrap();
    let mut statistics = ema_solver::integrate::Statistics::default();
    for _ in 0..n {
        statistics = ema_system::scenario::run_declared(
            declared,
            ema_system::Scenario::Step,
            &setup,
            options,
            &InputBindings::standard(),
            &mut ema_system::NoTrace,
        )
        .unwrap()
        .report
        .statistics;
    }
    statistics
}

fn design(name: &str) -> Design {
    let p = EmaParameters::default();
    match name {
        "reference" => Design::reference(&p),
        "pair" => fleet(2),
        "damper" => with_surface_damper(&p, 2e4),
        "thermal" => {
            let mut p = p;
            p.thermal.enabled = true;
            Design::reference(&p)
        }
        other => match other.strip_prefix("fleet").and_then(|n| n.parse().ok()) {
            Some(chains) => fleet(chains),
            None => panic!("unknown design `{other}`"),
        },
    }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let jacobian = args.first().is_some_and(|a| a == "jacobian");
    if jacobian {
        args.remove(0);
    }
    let method = if args.first().is_some_and(|a| a == "step") {
        args.remove(0);
        Some(args.remove(0))
    } else {
        None
    };
    let name = args.first().cloned().unwrap_or_else(|| "pair".into());
    let n: usize = args.get(1).and_then(|n| n.parse().ok()).unwrap_or(10_000);
    let declared = design(&name).build(&BuildOptions::default()).unwrap();
    if let Some(method) = method {
        let options = ema_system::SimulationOptions {
            method: method
                .parse::<ema_system::MethodChoice>()
                .unwrap()
                .method(ema_system::solver_choice::DEFAULT_FIXED_STEP),
            linear_solver: match args.get(2).map_or("automatic", String::as_str) {
                "dense" => LinearSolver::Dense,
                "sparse" => LinearSolver::Sparse,
                "automatic" => LinearSolver::Automatic,
                other => panic!("unknown linear solver `{other}`"),
            },
            ..ema_system::SimulationOptions::default()
        };
        let s = step_runs(&declared, &options, n);
        println!(
            "{name}: {} states, {method}: {} steps, {} rejected, {} rhs, {} Jacobians, {} \
             factorisations ({} sparse)",
            declared.model.state_count(),
            s.accepted_steps,
            s.rejected_steps,
            s.rhs_evaluations,
            s.jacobian_evaluations,
            s.factorisations,
            s.sparse_factorisations
        );
        return;
    }
    let (system, state) = at_mid_profile(&declared).unwrap();
    println!(
        "{name}: {} states, path {} ({})",
        system.dimension(),
        system.evaluator().path(),
        system.evaluator().path_reason()
    );
    let sum = if jacobian {
        jacobian_loop(&system, &state, n)
    } else {
        rhs_loop(&system, &state, n)
    };
    println!("{sum:e}");
}
