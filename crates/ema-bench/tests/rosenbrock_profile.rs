//! The EMA's `profile` and `step` scenarios solved by the Rosenbrock–W method (ROS34PW2) as
//! `ema_system::run_scenario` sets them up — the same `Actuator`, initial state, breakpoints,
//! metric grid (1 ms, 0.1 ms) and metrics — agree with Dormand–Prince at the default
//! tolerances (`SimulationOptions::default()`) to the project's convergence criterion, 0.5 %
//! on every metric; the profile costs a fraction of the evaluations; and the step loop
//! allocates nothing (a longer run makes no more allocations than a shorter one).
//!
//! The wall-clock comparison is `cargo run --release -p ema-bench --example
//! rosenbrock_profile`.
// The allocation count needs a counting `GlobalAlloc`, i.e. `unsafe impl` and calls to the
// `unsafe` methods of `System`; this test file (only) is allowed it, as `alloc_free.rs` is.
#![allow(unsafe_code)]
#![allow(clippy::unwrap_used)]

use ema_bench::drive;
use ema_solver::integrate::{
    DormandPrince, Integrator, Problem, Rosenbrock, RosenbrockOptions, Sampling, Statistics,
};
use ema_system::scenario::{RESIDUAL_WINDOW, SETTLING_BAND, STEP_AMPLITUDE, STEP_TIME};
use ema_system::{Actuator, Command, EmaParameters, Scenario, SimulationOptions, StateIndex};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The project's convergence criterion: every metric within 0.5 %.
const CRITERION: f64 = 5e-3;

/// The Rosenbrock options of this check: the loosest single setting found to meet the
/// criterion on both scenarios with margin (the profile alone meets it at rtol 1e-2). No
/// step limit: the profile's breakpoints, 10 ms apart, are the only bound. No new Jacobian at
/// the breakpoints: there the command's slope changes, not how the derivative depends on the
/// state.
fn ema_options() -> RosenbrockOptions {
    let simulation = drive::adaptive_options(&SimulationOptions::default());
    RosenbrockOptions {
        relative_tolerance: 3e-4,
        absolute_tolerance: 3e-7,
        max_step: f64::INFINITY,
        refresh_jacobian_at_breakpoints: false,
        ..RosenbrockOptions::from_adaptive(&simulation)
    }
}

/// The step metrics, sample by sample, as `run_scenario` computes them (its `StepAccumulator`,
/// which is private to `ema-system`).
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

    /// (name, value); `None` where `run_scenario` reports `None`.
    fn metrics(&self) -> Vec<(&'static str, Option<f64>)> {
        vec![
            (
                "overshoot_percent",
                Some((self.maximum - STEP_AMPLITUDE) / STEP_AMPLITUDE * 100.0),
            ),
            (
                "residual_p2p_m",
                Some((self.residual_max - self.residual_min).max(0.0)),
            ),
            (
                "rise_time_s",
                match (self.rise_start, self.rise_end) {
                    (Some(a), Some(b)) => Some(b - a),
                    _ => None,
                },
            ),
            (
                "settling_time_s",
                self.settled_since.map(|t| (t - STEP_TIME).max(0.0)),
            ),
        ]
    }
}

/// The profile metrics of `run_scenario`, from [`drive::ProfileSummary`].
fn profile_metrics(
    summary: &drive::ProfileSummary,
    command: &Command,
) -> Vec<(&'static str, Option<f64>)> {
    let (low, high) = command.range();
    vec![
        ("max_error_m", Some(summary.max_error_m)),
        ("relative_error", Some(summary.max_error_m / (high - low))),
        ("rms_error_m", Some(summary.rms_error_m())),
        ("peak_current_a", Some(summary.peak_current_a)),
        ("peak_speed_rad_s", Some(summary.peak_speed_rad_s)),
    ]
}

/// Solves `scenario` over `[0, end]` (its own end time when `None`) by `solver` as
/// `run_scenario` does; returns its metrics and statistics.
fn run<I: Integrator>(
    solver: &I,
    scenario: Scenario,
    end: Option<f64>,
) -> (Vec<(&'static str, Option<f64>)>, Statistics) {
    let (command, scenario_end, interval) = drive::scenario_setup(scenario).unwrap();
    let actuator = Actuator::new(&EmaParameters::default(), command.clone()).unwrap();
    let breakpoints = command.breakpoints();
    let initial = actuator.initial_state();
    let problem = Problem {
        start_time: 0.0,
        end_time: end.unwrap_or(scenario_end),
        initial_state: &initial,
        breakpoints: &breakpoints,
    };
    let sampling = Sampling::Uniform { interval };
    match scenario {
        Scenario::Profile => {
            let mut summary = drive::ProfileSummary::default();
            let solution = solver
                .solve(&actuator, &problem, &sampling, &mut |t: f64, x: &[f64]| {
                    summary.add(&command, t, x)
                })
                .unwrap();
            (profile_metrics(&summary, &command), solution.statistics)
        }
        Scenario::Step => {
            let mut summary = StepSummary::new();
            let solution = solver
                .solve(&actuator, &problem, &sampling, &mut |t: f64, x: &[f64]| {
                    summary.add(t, x)
                })
                .unwrap();
            (summary.metrics(), solution.statistics)
        }
    }
}

/// Solves `scenario` by both methods, checks every metric against the criterion, and returns
/// both statistics.
fn compare(scenario: Scenario) -> (Statistics, Statistics) {
    let dopri = DormandPrince::new(drive::adaptive_options(&SimulationOptions::default())).unwrap();
    let rosenbrock = Rosenbrock::new(ema_options()).unwrap();
    let (reference, dp) = run(&dopri, scenario, None);
    let (metrics, ros) = run(&rosenbrock, scenario, None);
    eprintln!("{scenario}: Dormand–Prince {dp:?}\n{scenario}: Rosenbrock {ros:?}");
    let mut failures = Vec::new();
    for ((name, value), (_, expected)) in metrics.iter().zip(&reference) {
        match (value, expected) {
            (Some(value), Some(expected)) => {
                let relative = (value - expected).abs() / expected.abs();
                eprintln!(
                    "  {name:<18} DP {expected:.8e}  ROS {value:.8e}  rel. diff {relative:.2e}"
                );
                // A NaN fails too.
                if relative.is_nan() || relative > CRITERION {
                    failures.push(format!("{name}: {value} vs {expected} ({relative:.2e})"));
                }
            }
            (None, None) => eprintln!("  {name:<18} None in both"),
            _ => failures.push(format!("{name}: {value:?} vs {expected:?}")),
        }
    }
    assert!(failures.is_empty(), "{scenario}: {failures:#?}");
    (dp, ros)
}

#[test]
fn profile_metrics_agree_with_dormand_prince_at_a_fraction_of_the_cost() {
    let (dp, ros) = compare(Scenario::Profile);
    // The explicit method is held at h ≈ 0.37 ms by the nut mode; the implicit one is not.
    assert!(
        5 * ros.rhs_evaluations < dp.rhs_evaluations,
        "{ros:?} vs {dp:?}"
    );
    assert!(
        4 * (ros.accepted_steps + ros.rejected_steps) < dp.accepted_steps,
        "{ros:?} vs {dp:?}"
    );
    // The Jacobian and its factorisations are reused across steps.
    assert!(
        ros.jacobian_evaluations * 10 < ros.accepted_steps,
        "{ros:?}"
    );
    assert!(ros.factorisations * 2 < ros.accepted_steps, "{ros:?}");
}

#[test]
fn step_metrics_agree_with_dormand_prince() {
    compare(Scenario::Step);
}

// ---------------------------------------------------------------------------------------------
// Allocations
// ---------------------------------------------------------------------------------------------

/// The system allocator, counting the allocations of each thread.
struct CountingAllocator;

thread_local! {
    /// Allocations made by this thread; `const`-initialised and without destructor, so reading
    /// it never allocates.
    static THREAD_ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with` cannot fail for a destructor-less const thread-local, but it never panics.
    let _ = THREAD_ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
}

fn thread_allocations() -> usize {
    THREAD_ALLOCATIONS.with(Cell::get)
}

// SAFETY: every method forwards its arguments unchanged to `System`, which implements
// `GlobalAlloc` correctly, so this allocator upholds exactly the contract `System` upholds.
// The only extra work is incrementing a thread-local `Cell<usize>`, which neither allocates,
// unwinds nor touches the memory being managed.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller's guarantees on `layout` are passed on unchanged.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: `ptr` was allocated by this allocator, i.e. by `System`, with `layout`; the
        // caller's guarantees on `new_size` are passed on unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by this allocator, i.e. by `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Allocations made by one Rosenbrock solve of the profile over `[0, end]`, set-up included,
/// with an observer that allocates nothing; and the solve's statistics.
fn allocations_of_a_solve(end: f64) -> (usize, Statistics) {
    let (command, _, interval) = drive::scenario_setup(Scenario::Profile).unwrap();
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
    let solver = Rosenbrock::new(ema_options()).unwrap();
    let mut peak = 0.0f64;
    let before = thread_allocations();
    let solution = solver
        .solve(&actuator, &problem, &sampling, &mut |_t: f64, x: &[f64]| {
            peak = peak.max(x[StateIndex::Current.index()].abs());
        })
        .unwrap();
    let allocations = thread_allocations() - before;
    assert!(peak > 0.0);
    (allocations, solution.statistics)
}

#[test]
fn the_step_loop_allocates_nothing() {
    // Positive control: the counter sees an allocation.
    let before = thread_allocations();
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(
        thread_allocations() > before,
        "the counter missed {probe:?}"
    );

    let (short, short_statistics) = allocations_of_a_solve(2.0);
    let (long, long_statistics) = allocations_of_a_solve(8.0);
    eprintln!(
        "allocations: {short} over 2 s ({short_statistics:?}), {long} over 8 s \
         ({long_statistics:?})"
    );
    assert!(long_statistics.accepted_steps > 2 * short_statistics.accepted_steps);
    assert!(long_statistics.jacobian_evaluations > short_statistics.jacobian_evaluations);
    assert!(long_statistics.factorisations > short_statistics.factorisations);
    // Only the set-up allocates (the buffers, a fixed number of them).
    assert_eq!(short, long);
    assert!(short < 40, "{short} allocations");
}
