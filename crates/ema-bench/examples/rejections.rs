//! Why the default rejects steps: every attempted step of the three runs the controller is
//! judged on (the 40 s profile, the 1 mm step, and a 20 s hold after a 1 mm step at 0.2 mm
//! clearance), each rejection put down to a cause, over time.
//!
//! The causes, in the order they are tested:
//! * `newton`: the implicit stages were not solved (the Newton iteration failed or `W` was
//!   singular);
//! * `flank`: the contact crosses a flank of the clearance (`|δ| = α`) inside the attempted
//!   step: the contact force has a kink there, and a jump of `cc·δ'` where the damper engages;
//! * `friction`: the motor speed is inside the friction's regularisation band (`|ωm| < 10·ε`)
//!   at the step's start;
//! * `error`: any other error-test rejection.
//!
//! For each cause the state that dominated the error is counted too, and the rejections are
//! binned over time (ten bins over the run).
//!
//! Run: `cargo run --release -p ema-bench --example rejections [-- HOLD.csv]`; the hold run
//! is skipped without the file (a profile CSV `time_s,rod_position_command_mm`:
//! `0,0 / 0.1,0 / 0.1001,1 / 20,1`).
#![allow(clippy::unwrap_used, clippy::print_stdout, clippy::expect_used)]

use ema_solver::integrate::{Observer, StepOutcome};
use ema_solver::system::OdeSystem;
use ema_system::scenario::{scenario_setup, solve_scenario};
use ema_system::{Actuator, EmaParameters, ProfileTable, Scenario, SimulationOptions};
use std::collections::BTreeMap;

/// Every attempt and every shown state (grid points and step ends, in time order).
#[derive(Default)]
struct History {
    states: Vec<(f64, Vec<f64>)>,
    attempts: Vec<(f64, f64, StepOutcome)>,
}

impl Observer for History {
    fn observe(&mut self, time: f64, state: &[f64]) {
        self.states.push((time, state.to_vec()));
    }
    fn observe_step(&mut self, time: f64, state: &[f64]) {
        self.states.push((time, state.to_vec()));
    }
    fn observe_attempt(&mut self, time: f64, step: f64, outcome: StepOutcome) {
        self.attempts.push((time, step, outcome));
    }
}

/// Per cause: the count, the count per time bin, and the count per dominant state.
type Tally = (usize, Vec<usize>, BTreeMap<String, usize>);

/// The last shown state at or before `time`.
fn state_at(states: &[(f64, Vec<f64>)], time: f64) -> &[f64] {
    let index = states.partition_point(|(t, _)| *t <= time);
    &states[index.saturating_sub(1)].1
}

/// The first shown state at or after `time`.
fn state_after(states: &[(f64, Vec<f64>)], time: f64) -> &[f64] {
    let index = states.partition_point(|(t, _)| *t < time);
    &states[index.min(states.len() - 1)].1
}

fn report(
    label: &str,
    parameters: &EmaParameters,
    scenario: Scenario,
    profile: Option<&ProfileTable>,
) {
    let setup = scenario_setup(scenario, profile).unwrap();
    let actuator = Actuator::new(parameters, setup.command.clone()).unwrap();
    // As `run_scenario` runs it: the profile's nodes are jumps only with velocity feed-forward.
    let options = SimulationOptions {
        command_rate_used: parameters.controller.velocity_feedforward,
        ..SimulationOptions::default()
    };
    let mut history = History::default();
    let solution = solve_scenario(&actuator, &setup, &options, &mut history).unwrap();
    let s = solution.statistics;
    let attempts = s.accepted_steps + s.rejected_steps;
    println!(
        "{label}: {} accepted, {} rejected ({:.1} % of {attempts} attempts); {} rhs, {} \
         Jacobians, {} factorisations",
        s.accepted_steps,
        s.rejected_steps,
        100.0 * s.rejected_steps as f64 / attempts as f64,
        s.rhs_evaluations,
        s.jacobian_evaluations,
        s.factorisations,
    );

    let model = actuator.model();
    let deflection = model
        .signal_names()
        .iter()
        .position(|n| n == "contact_deflection")
        .expect("the reference model has a contact deflection");
    let speed = model
        .state_names()
        .iter()
        .position(|n| n == "motor_speed")
        .unwrap();
    let half_gap = 0.5 * parameters.prsm.clearance;
    let band = 10.0 * parameters.prsm.sign_regularization_speed;
    let region = |time: f64, state: &[f64]| {
        let delta = actuator.signals(time, state)[deflection];
        if delta > half_gap {
            1
        } else if delta < -half_gap {
            -1
        } else {
            0
        }
    };

    let bins = 10;
    let width = setup.end_time / bins as f64;
    let mut causes: BTreeMap<&str, Tally> = BTreeMap::new();
    for &(time, step, outcome) in &history.attempts {
        let (cause, dominant) = match outcome {
            StepOutcome::Accepted { .. } => continue,
            StepOutcome::NotSolved => ("newton", None),
            StepOutcome::Rejected { dominant, .. } => {
                let start = state_at(&history.states, time);
                let end = state_after(&history.states, time + step);
                let cause = if region(time, start) != region(time + step, end) {
                    "flank"
                } else if start[speed].abs() < band {
                    "friction"
                } else {
                    "error"
                };
                (cause, Some(dominant))
            }
        };
        let entry = causes
            .entry(cause)
            .or_insert_with(|| (0, vec![0; bins], BTreeMap::new()));
        entry.0 += 1;
        entry.1[((time / width) as usize).min(bins - 1)] += 1;
        if let Some(d) = dominant {
            *entry
                .2
                .entry(actuator.state_name(d).to_owned())
                .or_default() += 1;
        }
    }
    println!(
        "  {:<9} {:>6}   per {:.1} s bin from 0 s                          dominated by",
        "cause", "count", width
    );
    for (cause, (count, per_bin, dominant)) in &causes {
        let mut ranked: Vec<_> = dominant.iter().collect();
        ranked.sort_by_key(|(_, n)| std::cmp::Reverse(**n));
        let ranked: Vec<String> = ranked
            .iter()
            .take(3)
            .map(|(name, n)| format!("{name} {n}"))
            .collect();
        let bins: Vec<String> = per_bin.iter().map(|n| format!("{n:>5}")).collect();
        println!(
            "  {cause:<9} {count:>6}  {}   {}",
            bins.join(""),
            ranked.join(", ")
        );
    }
}

fn main() {
    let defaults = EmaParameters::default();
    report("profile", &defaults, Scenario::Profile, None);
    report("step", &defaults, Scenario::Step, None);
    if let Some(path) = std::env::args().nth(1) {
        let table = ProfileTable::from_path(std::path::Path::new(&path)).unwrap();
        let mut loose = defaults;
        loose.prsm.clearance = 2e-4;
        report(
            "hold, 0.2 mm clearance",
            &loose,
            Scenario::Profile,
            Some(&table),
        );
    }
}
