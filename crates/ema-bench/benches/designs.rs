//! Criterion benchmarks of declared designs against the number of drive chains.
//!
//! * `design_rhs/*`: one right-hand side, through `&dyn OdeSystem` with the step's command, at
//!   the state each design reaches 12 s into the command profile: the reference, a user's
//!   surface damper on it, and fleets of 2, 4 and 10 chains in pairs on shared surfaces;
//! * `design_step/*`: the 1 mm step scenario by TR-BDF2 on fleets of 2, 3, 4 and 10 chains
//!   (26, 40, 52 and 130 states), with the iteration matrix dense and sparse, each pair in
//!   one group so that their ratio is measured in one run.
//!
//! `model_rhs` (an example) counts the same calls' instructions under callgrind.
#![allow(clippy::unwrap_used, missing_docs)]

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use ema_bench::designs::{MID_PROFILE_TIME as TIME, at_mid_profile, fleet, with_surface_damper};
use ema_solver::integrate::LinearSolver;
use ema_solver::system::OdeSystem;
use ema_system::design::{BuildOptions, Design};
use ema_system::scenario::{run_declared, scenario_setup};
use ema_system::stimulus::InputBindings;
use ema_system::{EmaParameters, Method, NoTrace, Scenario, SimulationOptions};
use std::hint::black_box;
use std::time::Duration;

fn bench_rhs(c: &mut Criterion) {
    let p = EmaParameters::default();
    let mut group = c.benchmark_group("design_rhs");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for (name, design) in [
        ("reference", Design::reference(&p)),
        ("damper", with_surface_damper(&p, 2e4)),
        ("fleet2", fleet(2)),
        ("fleet4", fleet(4)),
        ("fleet10", fleet(10)),
    ] {
        let declared = design.build(&BuildOptions::default()).unwrap();
        let (system, state) = at_mid_profile(&declared).unwrap();
        let system: &dyn OdeSystem = &system;
        let mut derivative = vec![0.0; state.len()];
        group.bench_function(name, |b| {
            b.iter(|| system.rhs(black_box(TIME), black_box(&state), &mut derivative))
        });
    }
    group.finish();
}

fn bench_step(c: &mut Criterion) {
    let setup = scenario_setup(Scenario::Step, None).unwrap();
    let mut group = c.benchmark_group("design_step");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for chains in [2, 3, 4, 10] {
        let declared = fleet(chains).build(&BuildOptions::default()).unwrap();
        for (solver, linear_solver) in [
            ("dense", LinearSolver::Dense),
            ("sparse", LinearSolver::Sparse),
        ] {
            let options = SimulationOptions {
                method: Method::TrBdf2,
                linear_solver,
                ..SimulationOptions::default()
            };
            group.bench_function(format!("fleet{chains}/{solver}"), |b| {
                b.iter(|| {
                    run_declared(
                        &declared,
                        Scenario::Step,
                        &setup,
                        &options,
                        &InputBindings::standard(),
                        &mut NoTrace,
                    )
                    .unwrap()
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_rhs, bench_step);
criterion_main!(benches);
