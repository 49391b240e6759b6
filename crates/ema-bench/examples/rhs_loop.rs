//! Calls `rhs` N times on the block-assembled `Actuator` and on the `MonolithicEma`, at the
//! benchmark's mid-profile state (t = 12 s of the default profile run) with the step command:
//! a small binary for callgrind's instruction counts, which do not depend on the load.
//!
//! ```text
//! cargo build --release -p ema-bench --example rhs_loop
//! valgrind --tool=callgrind --toggle-collect='rhs_loop::actuator_loop' \
//!     target/release/examples/rhs_loop actuator 10000
//! valgrind --tool=callgrind --toggle-collect='rhs_loop::monolithic_loop' \
//!     target/release/examples/rhs_loop monolithic 10000
//! ```
//!
//! The first argument picks the system: `actuator`, `monolithic`, `both` (the default), or
//! `dyn-actuator` / `dyn-monolithic` to call it through `&dyn OdeSystem` as the integrators do
//! (toggle on `rhs_loop::dyn_loop`); the second the number of calls (default 10 000). Each
//! loop is its own non-inlined function, so `--toggle-collect` counts exactly the calls (the
//! set-up solve to t = 12 s is not counted); divide the inclusive count by N for instructions
//! per call.
#![allow(clippy::unwrap_used)]

use ema_bench::monolithic::STATE_COUNT;
use ema_bench::{MonolithicEma, drive};
use ema_solver::integrate::Sampling;
use ema_solver::system::OdeSystem;
use ema_system::{Actuator, EmaParameters, Scenario, SimulationOptions};

use std::hint::black_box;

/// Time of the representative state, s (as in `benches/ema.rs`).
const MID_PROFILE_TIME: f64 = 12.0;

/// The state of the default profile run at [`MID_PROFILE_TIME`].
fn mid_profile_state() -> [f64; STATE_COUNT] {
    let (command, _, _) = drive::scenario_setup(Scenario::Profile).unwrap();
    let actuator = Actuator::new(&EmaParameters::default(), command.clone()).unwrap();
    let mut state = [0.0; STATE_COUNT];
    drive::solve(
        &actuator,
        &command,
        MID_PROFILE_TIME,
        &drive::adaptive_options(&SimulationOptions::default()),
        &Sampling::Times(vec![MID_PROFILE_TIME]),
        &mut |_t: f64, x: &[f64]| state.copy_from_slice(x),
    )
    .unwrap();
    state
}

#[inline(never)]
fn actuator_loop(system: &Actuator, state: &[f64; STATE_COUNT], n: usize) -> f64 {
    let mut derivative = [0.0; STATE_COUNT];
    let mut sum = 0.0;
    for _ in 0..n {
        system.rhs(
            black_box(MID_PROFILE_TIME),
            black_box(state),
            black_box(&mut derivative),
        );
        sum += derivative[2];
    }
    sum
}

#[inline(never)]
fn monolithic_loop(system: &MonolithicEma, state: &[f64; STATE_COUNT], n: usize) -> f64 {
    let mut derivative = [0.0; STATE_COUNT];
    let mut sum = 0.0;
    for _ in 0..n {
        system.rhs(
            black_box(MID_PROFILE_TIME),
            black_box(state),
            black_box(&mut derivative),
        );
        sum += derivative[2];
    }
    sum
}

/// Through `&dyn OdeSystem`, as the integrators call it (never inlined into the loop).
#[inline(never)]
fn dyn_loop(system: &dyn OdeSystem, state: &[f64; STATE_COUNT], n: usize) -> f64 {
    let mut derivative = [0.0; STATE_COUNT];
    let mut sum = 0.0;
    for _ in 0..n {
        system.rhs(
            black_box(MID_PROFILE_TIME),
            black_box(state),
            black_box(&mut derivative),
        );
        sum += derivative[2];
    }
    sum
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "both".into());
    let n: usize = std::env::args()
        .nth(2)
        .and_then(|n| n.parse().ok())
        .unwrap_or(10_000);
    let parameters = EmaParameters::default();
    let command = drive::scenario_setup(Scenario::Step).unwrap().0;
    let state = mid_profile_state();
    let actuator = Actuator::new(&parameters, command.clone()).unwrap();
    let monolithic = MonolithicEma::new(&parameters, command).unwrap();
    let both = which == "both";
    if both || which == "actuator" {
        println!("actuator:   {:e}", actuator_loop(&actuator, &state, n));
    }
    if both || which == "monolithic" {
        println!("monolithic: {:e}", monolithic_loop(&monolithic, &state, n));
    }
    if which == "dyn-actuator" {
        println!(
            "actuator (dyn):   {:e}",
            dyn_loop(black_box(&actuator), &state, n)
        );
    }
    if which == "dyn-monolithic" {
        println!(
            "monolithic (dyn): {:e}",
            dyn_loop(black_box(&monolithic), &state, n)
        );
    }
}
