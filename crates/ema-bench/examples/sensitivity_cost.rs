//! The cost of the exact sensitivities: the calibration study's run over its trace at the
//! defaults, plain and with the sensitivities of its four keys.
//!
//! ```text
//! cargo build --release -p ema-bench --example sensitivity_cost
//! target/release/examples/sensitivity_cost paired 10
//! valgrind --tool=callgrind --toggle-collect='sensitivity_cost::plain_run' \
//!     target/release/examples/sensitivity_cost plain
//! valgrind --tool=callgrind --toggle-collect='sensitivity_cost::sensitivity_run' \
//!     target/release/examples/sensitivity_cost sensitivities
//! ```
//!
//! `paired ROUNDS` times the two in alternation (the order swapped every round, so that a
//! change of the machine's load falls on both sides of the ratio) and prints the median of
//! each and the median over rounds of each round's ratio; `plain` and `sensitivities` run one
//! of each in its own non-inlined function, for callgrind's instruction counts, which do not
//! depend on the load. The steps are the same in both (the sensitivities do not enter the step
//! control), so the ratio is the sensitivities' cost alone.
#![allow(clippy::unwrap_used)]

use ema_bench::calibration::StudyRuns;
use ema_system::calibration::Trace;
use ema_system::calibration::study::study_trace;
use std::hint::black_box;
use std::time::Instant;

#[inline(never)]
fn plain_run(runs: &StudyRuns, trace: &Trace) {
    black_box(runs.plain(trace).unwrap());
}

#[inline(never)]
fn sensitivity_run(runs: &StudyRuns, trace: &Trace) {
    black_box(runs.with_sensitivities(trace).unwrap());
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "paired".into());
    let study = study_trace(1).unwrap();
    let runs = StudyRuns::new(&study).unwrap();
    match mode.as_str() {
        "plain" => plain_run(&runs, &study.trace),
        "sensitivities" => sensitivity_run(&runs, &study.trace),
        _ => {
            let rounds: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
            let (mut plain, mut seeded, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
            for round in 0..rounds {
                let time = |f: &dyn Fn()| {
                    let started = Instant::now();
                    f();
                    started.elapsed().as_secs_f64()
                };
                let (a, b) = if round % 2 == 0 {
                    let a = time(&|| plain_run(&runs, &study.trace));
                    (a, time(&|| sensitivity_run(&runs, &study.trace)))
                } else {
                    let b = time(&|| sensitivity_run(&runs, &study.trace));
                    (time(&|| plain_run(&runs, &study.trace)), b)
                };
                plain.push(a);
                seeded.push(b);
                ratios.push(b / a);
            }
            let statistics = runs.with_sensitivities(&study.trace).unwrap().statistics;
            println!(
                "plain {:.4} s, with sensitivities {:.4} s (medians of {rounds}); median ratio \
                 {:.2}; {} steps, {} sensitivity evaluations",
                median(&mut plain),
                median(&mut seeded),
                median(&mut ratios),
                statistics.accepted_steps,
                statistics.sensitivity_evaluations
            );
        }
    }
}
