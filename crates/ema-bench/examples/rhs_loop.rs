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
//! (toggle on `rhs_loop::dyn_loop`), or `declared` for the actuator's model evaluated part by
//! part (`rhs_loop::declared_loop`); the second the number of calls (default 10 000). Each
//! loop is its own non-inlined function, so `--toggle-collect` counts exactly the calls (the
//! set-up solve to t = 12 s is not counted); divide the inclusive count by N for instructions
//! per call.
//!
//! `paired [ROUNDS [profile]]` times the two in alternation instead (with the step's command,
//! or the profile's): each round times 200 000 calls of
//! each, the order swapped every round, so that a change of the machine's load falls on both
//! sides of a ratio; it prints the median time per call of each and the median over rounds of
//! each round's ratio actuator/monolithic.
#![allow(clippy::unwrap_used)]

use ema_bench::monolithic::STATE_COUNT;
use ema_bench::{MonolithicEma, drive};
use ema_solver::integrate::Sampling;
use ema_solver::model::Model;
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

/// The reference model's declaration evaluated part by part (each part dispatched
/// dynamically, its handles read at run time), as a model without a compiled part list is.
#[inline(never)]
fn declared_loop(model: &Model, state: &[f64; STATE_COUNT], inputs: &[f64], n: usize) -> f64 {
    let mut derivative = [0.0; STATE_COUNT];
    let mut sum = 0.0;
    for _ in 0..n {
        model.derivatives(
            black_box(state),
            black_box(inputs),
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

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Nanoseconds per call of `calls` calls of `run`.
fn nanoseconds_per_call(calls: usize, run: impl FnOnce(usize) -> f64) -> f64 {
    let started = std::time::Instant::now();
    black_box(run(calls));
    started.elapsed().as_secs_f64() * 1e9 / calls as f64
}

fn paired(actuator: &Actuator, monolithic: &MonolithicEma, state: &[f64; STATE_COUNT]) {
    let rounds: usize = std::env::args()
        .nth(2)
        .and_then(|n| n.parse().ok())
        .unwrap_or(30);
    const CALLS: usize = 200_000;
    let (mut ours, mut theirs, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..rounds {
        let time_actuator = || nanoseconds_per_call(CALLS, |n| actuator_loop(actuator, state, n));
        let time_monolithic =
            || nanoseconds_per_call(CALLS, |n| monolithic_loop(monolithic, state, n));
        let (own, other) = if round % 2 == 0 {
            let own = time_actuator();
            (own, time_monolithic())
        } else {
            let other = time_monolithic();
            (time_actuator(), other)
        };
        ours.push(own);
        theirs.push(other);
        ratios.push(own / other);
    }
    println!(
        "actuator {:.1} ns, monolithic {:.1} ns per call (medians of {rounds} rounds); \
         median ratio {:.3}",
        median(ours),
        median(theirs),
        median(ratios)
    );
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "both".into());
    let n: usize = std::env::args()
        .nth(2)
        .and_then(|n| n.parse().ok())
        .unwrap_or(10_000);
    let parameters = EmaParameters::default();
    // `paired ROUNDS profile` follows the profile's command instead of the step's.
    let scenario = if std::env::args().nth(3).as_deref() == Some("profile") {
        Scenario::Profile
    } else {
        Scenario::Step
    };
    let command = drive::scenario_setup(scenario).unwrap().0;
    let state = mid_profile_state();
    let actuator = Actuator::new(&parameters, command.clone()).unwrap();
    let monolithic = MonolithicEma::new(&parameters, command).unwrap();
    if which == "paired" {
        paired(&actuator, &monolithic, &state);
        return;
    }
    let both = which == "both";
    if both || which == "actuator" {
        println!("actuator:   {:e}", actuator_loop(&actuator, &state, n));
    }
    if both || which == "monolithic" {
        println!("monolithic: {:e}", monolithic_loop(&monolithic, &state, n));
    }
    if which == "declared" {
        let inputs = actuator.inputs_at(MID_PROFILE_TIME);
        println!(
            "declared:   {:e}",
            declared_loop(actuator.model(), &state, &inputs, n)
        );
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
