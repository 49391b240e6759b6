//! The step-size history of the 40 s profile: `t, h` of every accepted step to a CSV file,
//! for the stiff methods before (ROS34PW2 stopping at each of the 4001 profile nodes) and
//! after (the default: TR-BDF2 stepping across the nodes, which are kinks of the command when
//! velocity feed-forward is off), with a summary of where the steps go.
//!
//! Run: `cargo run --release -p ema-bench --example step_sizes -- OUT_DIR`; writes
//! `OUT_DIR/steps_before.csv` and `OUT_DIR/steps_after.csv`.
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use ema_solver::integrate::{
    Integrator, Observer, Problem, Rosenbrock, RosenbrockOptions, Sampling,
};
use ema_solver::integrate::{TrBdf2, TrBdf2Options};
use ema_system::scenario::scenario_setup;
use ema_system::{Actuator, EmaParameters, Scenario, SimulationOptions};
use std::io::Write;

/// Records the end of every accepted step.
struct StepEnds(Vec<f64>);

impl Observer for StepEnds {
    fn observe(&mut self, _time: f64, _state: &[f64]) {}
    fn observe_step(&mut self, time: f64, _state: &[f64]) {
        self.0.push(time);
    }
}

fn history<I: Integrator>(solver: &I, breakpoints: &[f64]) -> Vec<f64> {
    let setup = scenario_setup(Scenario::Profile, None).unwrap();
    let actuator = Actuator::new(&EmaParameters::default(), setup.command).unwrap();
    let initial = vec![0.0; 14];
    let problem = Problem {
        start_time: 0.0,
        end_time: setup.end_time,
        initial_state: &initial,
        breakpoints,
    };
    let mut ends = StepEnds(vec![0.0]);
    // A grid coarser than any step, so that nearly every step end is a step sample.
    solver
        .solve(
            &actuator,
            &problem,
            &Sampling::UniformAndSteps { interval: 40.0 },
            &mut ends,
        )
        .unwrap();
    ends.0
}

fn write(path: &std::path::Path, ends: &[f64]) {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(file, "t_s,h_s").unwrap();
    for pair in ends.windows(2) {
        writeln!(file, "{:.9},{:.6e}", pair[1], pair[1] - pair[0]).unwrap();
    }
}

fn summary(label: &str, ends: &[f64]) {
    let steps: Vec<(f64, f64)> = ends.windows(2).map(|w| (w[1], w[1] - w[0])).collect();
    let tail = steps.iter().filter(|(t, _)| *t > 37.0).count();
    let smallest = steps.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    let median = {
        let mut h: Vec<f64> = steps.iter().map(|s| s.1).collect();
        h.sort_by(f64::total_cmp);
        h[h.len() / 2]
    };
    println!(
        "{label}: {} steps, {tail} of them in 37–40 s; median h {median:.3e} s, smallest {smallest:.3e} s",
        steps.len()
    );
}

fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let setup = scenario_setup(Scenario::Profile, None).unwrap();
    let nodes = setup.command.breakpoints();
    let defaults = SimulationOptions::default();
    let adaptive = defaults.adaptive_options();
    let rosenbrock = Rosenbrock::new(RosenbrockOptions {
        refresh_jacobian_at_breakpoints: false,
        ..RosenbrockOptions::from_adaptive(&SimulationOptions::rosenbrock().adaptive_options())
    })
    .unwrap();
    let before = history(&rosenbrock, &nodes);
    let trbdf2 = TrBdf2::new(TrBdf2Options::from_adaptive(&adaptive)).unwrap();
    let after = history(&trbdf2, &setup.command.discontinuities(false));
    let stopping = history(&trbdf2, &nodes);
    write(&out.join("steps_before.csv"), &before);
    write(&out.join("steps_after.csv"), &after);
    summary("before: ROS34PW2, a stop at every node", &before);
    summary("TR-BDF2, a stop at every node", &stopping);
    summary("after: TR-BDF2 (default), across the kinks", &after);
}
