//! The EMA's `profile` and `step` scenarios solved by the Rosenbrock–W method
//! ([`Rosenbrock`], ROS34PW2) and by Dormand–Prince at the default tolerances, exactly as
//! `ema_system::run_scenario` sets them up (the same actuator, initial state, breakpoints and
//! metric grid, the same metrics); prints every metric of both, their relative difference, the
//! solver statistics and the best-of-N wall time of each.
//!
//! Run: `cargo run --release -p ema-bench --example rosenbrock_profile [key=value ...]`. Keys:
//! `rtol`, `atol` (Rosenbrock tolerances; default 3e-4, 3e-7 as in
//! `tests/rosenbrock_profile.rs`), `max_step` (s, default ∞), `bp` (1: a new Jacobian after
//! each breakpoint; default 0), `age` (Jacobian refresh after that many accepted steps),
//! `ratio` (factorisation hysteresis), `repeat` (timing runs, best of; default 5),
//! `reference` (0: skip Dormand–Prince) and `scenario` (`profile`, `step` or `both`, the
//! default).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use ema_bench::drive;
use ema_solver::integrate::{
    DormandPrince, Integrator, Problem, Rosenbrock, RosenbrockOptions, Sampling, Statistics,
};
use ema_system::scenario::{RESIDUAL_WINDOW, SETTLING_BAND, STEP_AMPLITUDE, STEP_TIME};
use ema_system::{Actuator, Command, EmaParameters, Scenario, SimulationOptions, StateIndex};
use std::time::Instant;

/// The step metrics, sample by sample, as `run_scenario` computes them.
struct StepSummary {
    maximum: f64,
    residual_min: f64,
    residual_max: f64,
    previous: Option<(f64, f64)>,
    rise_start: Option<f64>,
    rise_end: Option<f64>,
    settled_since: Option<f64>,
}

impl StepSummary {
    fn new() -> Self {
        Self {
            maximum: f64::NEG_INFINITY,
            residual_min: f64::INFINITY,
            residual_max: f64::NEG_INFINITY,
            previous: None,
            rise_start: None,
            rise_end: None,
            settled_since: None,
        }
    }

    fn add(&mut self, time: f64, state: &[f64]) {
        let surface = state[StateIndex::SurfacePosition.index()];
        self.maximum = self.maximum.max(surface);
        if time >= RESIDUAL_WINDOW.0 - 1e-12 && time <= RESIDUAL_WINDOW.1 + 1e-12 {
            self.residual_min = self.residual_min.min(surface);
            self.residual_max = self.residual_max.max(surface);
        }
        if let Some((t0, x0)) = self.previous {
            let crossing = |level: f64| -> Option<f64> {
                (x0 < level && surface >= level)
                    .then(|| t0 + (level - x0) / (surface - x0) * (time - t0))
            };
            if self.rise_start.is_none() {
                self.rise_start = crossing(0.1 * STEP_AMPLITUDE);
            }
            if self.rise_end.is_none() {
                self.rise_end = crossing(0.9 * STEP_AMPLITUDE);
            }
        }
        let inside = (surface - STEP_AMPLITUDE).abs() <= SETTLING_BAND * STEP_AMPLITUDE;
        if !inside {
            self.settled_since = None;
        } else if self.settled_since.is_none() {
            self.settled_since = Some(time);
        }
        self.previous = Some((time, surface));
    }

    fn metrics(&self) -> Vec<(&'static str, f64)> {
        vec![
            (
                "overshoot_percent",
                (self.maximum - STEP_AMPLITUDE) / STEP_AMPLITUDE * 100.0,
            ),
            (
                "residual_p2p_m",
                (self.residual_max - self.residual_min).max(0.0),
            ),
            (
                "rise_time_s",
                match (self.rise_start, self.rise_end) {
                    (Some(a), Some(b)) => b - a,
                    _ => f64::NAN,
                },
            ),
            (
                "settling_time_s",
                self.settled_since
                    .map_or(f64::NAN, |t| (t - STEP_TIME).max(0.0)),
            ),
        ]
    }
}

/// The profile metrics of `run_scenario`, from [`drive::ProfileSummary`].
fn profile_metrics(summary: &drive::ProfileSummary, command: &Command) -> Vec<(&'static str, f64)> {
    let (low, high) = command.range();
    vec![
        ("max_error_m", summary.max_error_m),
        ("relative_error", summary.max_error_m / (high - low)),
        ("rms_error_m", summary.rms_error_m()),
        ("peak_current_a", summary.peak_current_a),
        ("peak_speed_rad_s", summary.peak_speed_rad_s),
    ]
}

/// Metrics, statistics and wall time of one solve.
type Run = (Vec<(&'static str, f64)>, Statistics, f64);

/// One solve of `scenario` by `solver`.
fn run<I: Integrator>(solver: &I, scenario: Scenario) -> Run {
    let (command, end, interval) = drive::scenario_setup(scenario).unwrap();
    let actuator = Actuator::new(&EmaParameters::default(), command.clone()).unwrap();
    let breakpoints = command.breakpoints();
    let initial = actuator.initial_state();
    let problem = Problem {
        start_time: 0.0,
        end_time: end,
        initial_state: &initial,
        breakpoints: &breakpoints,
    };
    let sampling = Sampling::Uniform { interval };
    match scenario {
        Scenario::Profile => {
            let mut summary = drive::ProfileSummary::default();
            let started = Instant::now();
            let solution = solver
                .solve(&actuator, &problem, &sampling, &mut |t: f64, x: &[f64]| {
                    summary.add(&command, t, x)
                })
                .unwrap();
            let wall = started.elapsed().as_secs_f64();
            (
                profile_metrics(&summary, &command),
                solution.statistics,
                wall,
            )
        }
        Scenario::Step => {
            let mut summary = StepSummary::new();
            let started = Instant::now();
            let solution = solver
                .solve(&actuator, &problem, &sampling, &mut |t: f64, x: &[f64]| {
                    summary.add(t, x)
                })
                .unwrap();
            let wall = started.elapsed().as_secs_f64();
            (summary.metrics(), solution.statistics, wall)
        }
    }
}

fn main() {
    let mut arguments = std::collections::HashMap::new();
    for argument in std::env::args().skip(1) {
        if let Some((key, value)) = argument.split_once('=') {
            arguments.insert(key.to_string(), value.to_string());
        }
    }
    let number = |key: &str, default: f64| -> f64 {
        arguments
            .get(key)
            .map_or(default, |v| v.parse().expect("a number"))
    };
    let defaults = drive::adaptive_options(&SimulationOptions::default());
    let mut options = RosenbrockOptions::from_adaptive(&defaults);
    // The defaults are those of `tests/rosenbrock_profile.rs`.
    options.relative_tolerance = number("rtol", 3e-4);
    options.absolute_tolerance = number("atol", 3e-7);
    options.jacobian_max_age = number("age", options.jacobian_max_age as f64) as usize;
    options.refresh_jacobian_at_breakpoints = number("bp", 0.0) != 0.0;
    options.refactor_ratio = number("ratio", options.refactor_ratio);
    options.max_step = number("max_step", f64::INFINITY);
    let repeat = number("repeat", 5.0) as usize;
    let scenarios = match arguments.get("scenario").map(String::as_str) {
        Some("profile") => vec![Scenario::Profile],
        Some("step") => vec![Scenario::Step],
        _ => vec![Scenario::Profile, Scenario::Step],
    };
    println!(
        "Rosenbrock (ROS34PW2): rtol {:e}, atol {:e}, Jacobian age {}, refresh at breakpoints \
         {}, refactor ratio {}; Dormand–Prince: SimulationOptions::default() (rtol {:e}, atol \
         {:e}); best of {repeat}",
        options.relative_tolerance,
        options.absolute_tolerance,
        options.jacobian_max_age,
        options.refresh_jacobian_at_breakpoints,
        options.refactor_ratio,
        defaults.relative_tolerance,
        defaults.absolute_tolerance,
    );
    let rosenbrock = Rosenbrock::new(options).unwrap();
    let dopri = DormandPrince::new(defaults).unwrap();
    let with_reference = number("reference", 1.0) != 0.0;
    for scenario in scenarios {
        let (_, end, _) = drive::scenario_setup(scenario).unwrap();
        // Best wall time of `repeat` runs of each, interleaved so that a change of the
        // machine's load affects both alike.
        let mut runs: Vec<(&str, Option<Run>)> = Vec::new();
        if with_reference {
            runs.push(("Dormand–Prince", None));
        }
        runs.push(("Rosenbrock", None));
        for _ in 0..repeat.max(1) {
            for (name, best) in &mut runs {
                let run = if *name == "Rosenbrock" {
                    run(&rosenbrock, scenario)
                } else {
                    run(&dopri, scenario)
                };
                if best.as_ref().is_none_or(|b| run.2 < b.2) {
                    *best = Some(run);
                }
            }
        }
        let runs: Vec<(&str, Run)> = runs
            .into_iter()
            .map(|(name, best)| (name, best.expect("at least one run")))
            .collect();
        println!("\n{scenario} ({end} s simulated)");
        for (name, (_, stats, wall)) in &runs {
            println!(
                "  {name:<15} {:>7} accepted, {:>6} rejected, {:>7} rhs, {:>5} Jacobians, {:>5} \
                 factorisations; wall {:>7.2} ms = {:>6.0}x real time",
                stats.accepted_steps,
                stats.rejected_steps,
                stats.rhs_evaluations,
                stats.jacobian_evaluations,
                stats.factorisations,
                1e3 * wall,
                end / wall
            );
        }
        let [(_, (reference, _, reference_wall)), (_, (metrics, _, wall))] = runs.as_slice() else {
            continue;
        };
        println!("  speed-up {:.2}x", reference_wall / wall);
        let mut worst: f64 = 0.0;
        for ((name, value), (_, reference)) in metrics.iter().zip(reference) {
            let relative = (value - reference).abs() / reference.abs();
            worst = worst.max(relative);
            println!(
                "  {name:<18} DP {reference:>14.8e}  ROS {value:>14.8e}  rel. diff {relative:.2e}"
            );
        }
        println!("  worst relative difference {worst:.2e}");
    }
}
