//! The step-size history of the 40 s profile and what limits the step: `t, h` of every
//! accepted step to a CSV file, and, for the end of the profile (37–40 s: the command back to
//! zero, the load reversing through the clearance, the motor speed in the friction band),
//! which states dominate the error of the rejected and of the error-limited accepted steps,
//! how many attempts the implicit stages failed to solve, and how many Jacobians the region
//! cost.
//!
//! Run: `cargo run --release -p ema-bench --example step_sizes -- OUT_DIR`; writes
//! `OUT_DIR/steps_rosenbrock_nodes.csv` (ROS34PW2 stopping at each of the 4001 profile nodes)
//! and `OUT_DIR/steps_default.csv` (the default, TR-BDF2 across the nodes, which are kinks of
//! the command when velocity feed-forward is off).
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use ema_solver::integrate::{
    Integrator, Observer, Problem, Rosenbrock, RosenbrockOptions, Sampling, Statistics,
    StepOutcome, TrBdf2, TrBdf2Options,
};
use ema_solver::system::OdeSystem;
use ema_system::scenario::scenario_setup;
use ema_system::{Actuator, EmaParameters, Scenario, SimulationOptions};
use std::collections::BTreeMap;
use std::io::Write;

/// Where the end-of-profile region starts, s.
const TAIL_START: f64 = 37.0;

/// Records every attempt and the end of every accepted step.
#[derive(Default)]
struct History {
    ends: Vec<f64>,
    attempts: Vec<(f64, f64, StepOutcome)>,
}

impl Observer for History {
    fn observe(&mut self, _time: f64, _state: &[f64]) {}
    fn observe_step(&mut self, time: f64, _state: &[f64]) {
        self.ends.push(time);
    }
    fn observe_attempt(&mut self, time: f64, step: f64, outcome: StepOutcome) {
        self.attempts.push((time, step, outcome));
    }
}

fn run<I: Integrator>(solver: &I, breakpoints: &[f64], end_time: f64) -> (History, Statistics) {
    let setup = scenario_setup(Scenario::Profile, None).unwrap();
    let actuator = Actuator::new(&EmaParameters::default(), setup.command).unwrap();
    let initial = vec![0.0; 14];
    let problem = Problem {
        start_time: 0.0,
        end_time,
        initial_state: &initial,
        breakpoints,
    };
    let mut history = History {
        ends: vec![0.0],
        ..History::default()
    };
    // A grid coarser than any step, so that nearly every step end is a step sample.
    let solution = solver
        .solve(
            &actuator,
            &problem,
            &Sampling::UniformAndSteps { interval: 40.0 },
            &mut history,
        )
        .unwrap();
    (history, solution.statistics)
}

fn write(path: &std::path::Path, ends: &[f64]) {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(file, "t_s,h_s").unwrap();
    for pair in ends.windows(2) {
        writeln!(file, "{:.9},{:.6e}", pair[1], pair[1] - pair[0]).unwrap();
    }
}

fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Prints where the steps go and, for the tail, what limits them.
fn summary<I: Integrator>(label: &str, solver: &I, breakpoints: &[f64]) -> Vec<f64> {
    let (history, statistics) = run(solver, breakpoints, 40.0);
    let (_, before_tail) = run(solver, breakpoints, TAIL_START);
    let steps: Vec<(f64, f64)> = history
        .ends
        .windows(2)
        .map(|w| (w[1], w[1] - w[0]))
        .collect();
    let tail: Vec<f64> = steps
        .iter()
        .filter(|(t, _)| *t > TAIL_START)
        .map(|s| s.1)
        .collect();
    let smallest = tail.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "{label}: {} steps ({} rejected), {} rhs, {} Jacobians, {} factorisations; median h \
         {:.3e} s",
        statistics.accepted_steps,
        statistics.rejected_steps,
        statistics.rhs_evaluations,
        statistics.jacobian_evaluations,
        statistics.factorisations,
        median(steps.iter().map(|s| s.1).collect()),
    );
    for (from, to) in [
        (0.0, 10.0),
        (10.0, 20.0),
        (20.0, 30.0),
        (30.0, 37.0),
        (37.0, 40.0),
    ] {
        let inside: Vec<f64> = steps
            .iter()
            .filter(|(t, _)| *t > from && *t <= to)
            .map(|s| s.1)
            .collect();
        println!(
            "  {from:>4}–{to:<4} s: {:>6} steps, median h {:.3e} s",
            inside.len(),
            median(inside.clone()),
        );
    }
    let names = Actuator::new(
        &EmaParameters::default(),
        scenario_setup(Scenario::Profile, None).unwrap().command,
    )
    .unwrap();
    let mut rejected: BTreeMap<&str, usize> = BTreeMap::new();
    let mut limiting: BTreeMap<&str, usize> = BTreeMap::new();
    let mut not_solved = 0;
    for &(time, _, outcome) in history.attempts.iter().filter(|a| a.0 >= TAIL_START) {
        let _ = time;
        match outcome {
            StepOutcome::Rejected { dominant, .. } => {
                *rejected.entry(names.state_name(dominant)).or_default() += 1;
            }
            // An accepted error above 0.3 is what the controller answers by not growing.
            StepOutcome::Accepted { error, dominant } if error > 0.3 => {
                *limiting.entry(names.state_name(dominant)).or_default() += 1;
            }
            StepOutcome::Accepted { .. } => {}
            StepOutcome::NotSolved => not_solved += 1,
        }
    }
    println!(
        "  tail ({TAIL_START}–40 s): {} steps, median h {:.3e} s, smallest {smallest:.3e} s; {} \
         error rejections, {not_solved} attempts not solved; {} Jacobians, {} factorisations, \
         {} rhs in the tail",
        tail.len(),
        median(tail.clone()),
        rejected.values().sum::<usize>(),
        statistics.jacobian_evaluations - before_tail.jacobian_evaluations,
        statistics.factorisations - before_tail.factorisations,
        statistics.rhs_evaluations - before_tail.rhs_evaluations,
    );
    let ranked = |map: &BTreeMap<&str, usize>| {
        let mut list: Vec<(&str, usize)> = map.iter().map(|(k, v)| (*k, *v)).collect();
        list.sort_by_key(|entry| std::cmp::Reverse(entry.1));
        list.iter()
            .take(4)
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("  tail rejections dominated by: {}", ranked(&rejected));
    println!(
        "  tail accepted steps with error > 0.3 dominated by: {}",
        ranked(&limiting)
    );
    history.ends
}

fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let setup = scenario_setup(Scenario::Profile, None).unwrap();
    let nodes = setup.command.breakpoints();
    let adaptive = SimulationOptions::default().adaptive_options();
    let rosenbrock = Rosenbrock::new(RosenbrockOptions {
        refresh_jacobian_at_breakpoints: false,
        ..RosenbrockOptions::from_adaptive(&SimulationOptions::rosenbrock().adaptive_options())
    })
    .unwrap();
    let stopping = summary("ROS34PW2, a stop at every node", &rosenbrock, &nodes);
    let trbdf2 = TrBdf2::new(TrBdf2Options::from_adaptive(&adaptive)).unwrap();
    let default = summary(
        "TR-BDF2 (default), across the kinks",
        &trbdf2,
        &setup.command.discontinuities(false),
    );
    write(&out.join("steps_rosenbrock_nodes.csv"), &stopping);
    write(&out.join("steps_default.csv"), &default);
}
