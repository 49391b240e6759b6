//! Criterion benchmarks of one EMA simulation.
//!
//! * `rhs/*`: one right-hand-side evaluation at a representative mid-profile state (t = 12 s of
//!   the default run: rod at +24.9 mm on its way down at 22 mm/s, ωm = −232 rad/s,
//!   i = −23.8 A, contact closed), block-assembled `Actuator` vs hand-written
//!   `MonolithicEma`, each with the profile command and with a step command (which isolates
//!   the cost of the profile's table look-up), and the look-up alone;
//! * `scenario/step`: the `step` scenario with the default options via `run_scenario`;
//! * `scenario/profile_*`: the 40 s `profile` scenario via `run_scenario` (with Dormand–Prince
//!   and with Rosenbrock, `scenario/*_rosenbrock`), and the same profile
//!   solved by the same Dormand–Prince (same options, breakpoints and 1 ms sampling) on the
//!   `Actuator` and on the `MonolithicEma` with a light observer (the profile metrics from the
//!   state, no re-evaluation of the signals), so that the block/monolithic ratio of a whole
//!   run is measured like for like;
//! * `jacobian/*`: the profile by Rosenbrock with the model's exact Jacobian (dual numbers)
//!   against the same solve with the Jacobian by finite differences (the system hides its
//!   Jacobian), and one exact Jacobian against one by forward differences;
//! * `solvers/{step,profile}/*`: every method through `run_scenario` at its converged
//!   tolerances in one group (the default, DOPRI5, ROS34PW2, TR-BDF2, ROS2 at 1 ms), and
//!   diffsol's TR-BDF2, ESDIRK34 and BDF on the monolithic model (`peers/diffsol.rs`);
//! * `rk4_step/*`: one `Rk4Stepper::step` of 1e-4 s;
//! * `linear/modes`: both eigen-analyses with participation (what `ema modes` computes);
//!   `linear/bode_1000`: linearisation and a 1000-point frequency response;
//! * `sweep/clearance_64_threads_{1,2}`: a 64-run clearance sweep of the `step` scenario on one
//!   and on two worker threads.
//!
//! Sample counts and times are small so that `cargo bench -p ema-bench` takes a few minutes on
//! two cores.
#![allow(clippy::unwrap_used, missing_docs, dead_code)]

#[path = "peers/diffsol.rs"]
mod diffsol_peer;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use ema_bench::monolithic::STATE_COUNT;
use ema_bench::{MonolithicEma, drive};
use ema_solver::integrate::{Rk4Stepper, Sampling};
use ema_solver::system::OdeSystem;
use ema_system::{
    Actuator, Command, EmaParameters, NoTrace, Scenario, SimulationOptions, run_scenario,
};

use std::hint::black_box;
use std::time::Duration;

/// Time of the representative state, s.
const MID_PROFILE_TIME: f64 = 12.0;

fn profile_command() -> (Command, f64, f64) {
    drive::scenario_setup(Scenario::Profile).unwrap()
}

/// The state of the default profile run at [`MID_PROFILE_TIME`].
fn mid_profile_state() -> [f64; STATE_COUNT] {
    let (command, _, _) = profile_command();
    let actuator = Actuator::new(&EmaParameters::default(), command.clone()).unwrap();
    let mut state = [0.0; STATE_COUNT];
    drive::solve(
        &actuator,
        &command,
        MID_PROFILE_TIME,
        &drive::adaptive_options(&SimulationOptions::dormand_prince()),
        &Sampling::Times(vec![MID_PROFILE_TIME]),
        &mut |_t: f64, x: &[f64]| state.copy_from_slice(x),
    )
    .unwrap();
    state
}

fn step_command() -> Command {
    drive::scenario_setup(Scenario::Step).unwrap().0
}

fn bench_rhs(c: &mut Criterion) {
    let parameters = EmaParameters::default();
    let (profile, _, _) = profile_command();
    let state = mid_profile_state();
    let mut group = c.benchmark_group("rhs");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for (name, command) in [
        ("profile_cmd", profile.clone()),
        ("step_cmd", step_command()),
    ] {
        let actuator = Actuator::new(&parameters, command.clone()).unwrap();
        let monolithic = MonolithicEma::new(&parameters, command).unwrap();
        let mut derivative = [0.0; STATE_COUNT];
        group.bench_function(format!("actuator/{name}"), |b| {
            b.iter(|| {
                actuator.rhs(
                    black_box(MID_PROFILE_TIME),
                    black_box(&state),
                    black_box(&mut derivative),
                )
            })
        });
        group.bench_function(format!("monolithic/{name}"), |b| {
            b.iter(|| {
                monolithic.rhs(
                    black_box(MID_PROFILE_TIME),
                    black_box(&state),
                    black_box(&mut derivative),
                )
            })
        });
    }
    group.bench_function("profile_table_lookup", |b| {
        b.iter(|| profile.value_and_rate(black_box(MID_PROFILE_TIME)))
    });
    group.finish();
}

fn bench_scenarios(c: &mut Criterion) {
    let parameters = EmaParameters::default();
    let options = SimulationOptions::default();
    let mut group = c.benchmark_group("scenario");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    group.bench_function("step", |b| {
        b.iter(|| {
            run_scenario(
                black_box(&parameters),
                Scenario::Step,
                None,
                &options,
                &mut NoTrace,
            )
            .unwrap()
        })
    });
    group.bench_function("profile_run_scenario", |b| {
        b.iter(|| {
            run_scenario(
                black_box(&parameters),
                Scenario::Profile,
                None,
                &options,
                &mut NoTrace,
            )
            .unwrap()
        })
    });
    let rosenbrock = SimulationOptions::rosenbrock();
    group.bench_function("profile_run_scenario_rosenbrock", |b| {
        b.iter(|| {
            run_scenario(
                black_box(&parameters),
                Scenario::Profile,
                None,
                &rosenbrock,
                &mut NoTrace,
            )
            .unwrap()
        })
    });
    group.bench_function("step_rosenbrock", |b| {
        b.iter(|| {
            run_scenario(
                black_box(&parameters),
                Scenario::Step,
                None,
                &rosenbrock,
                &mut NoTrace,
            )
            .unwrap()
        })
    });
    let (command, end, interval) = profile_command();
    let adaptive = drive::adaptive_options(&SimulationOptions::dormand_prince());
    let sampling = Sampling::Uniform { interval };
    let actuator = Actuator::new(&parameters, command.clone()).unwrap();
    let monolithic = MonolithicEma::new(&parameters, command.clone()).unwrap();
    group.bench_function("profile_dopri_actuator", |b| {
        b.iter(|| {
            let mut summary = drive::ProfileSummary::default();
            drive::solve(
                black_box(&actuator),
                &command,
                end,
                &adaptive,
                &sampling,
                &mut |t: f64, x: &[f64]| summary.add(&command, t, x),
            )
            .unwrap();
            summary
        })
    });
    group.bench_function("profile_dopri_monolithic", |b| {
        b.iter(|| {
            let mut summary = drive::ProfileSummary::default();
            drive::solve(
                black_box(&monolithic),
                &command,
                end,
                &adaptive,
                &sampling,
                &mut |t: f64, x: &[f64]| summary.add(&command, t, x),
            )
            .unwrap();
            summary
        })
    });
    group.finish();
}

/// Every method on both scenarios through `run_scenario`, each at its converged tolerances, in
/// one group so that one run prints the ratios: the default (automatic: TR-BDF2 here),
/// Dormand–Prince, ROS34PW2, TR-BDF2 named, and the fixed-step ROS2 at the profile's 1 ms grid.
fn bench_solvers(c: &mut Criterion) {
    use ema_system::Method;
    let parameters = EmaParameters::default();
    let mut group = c.benchmark_group("solvers");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    let ros2 = SimulationOptions {
        method: Method::LinearlyImplicit(1e-3),
        ..SimulationOptions::default()
    };
    for (name, options, scenarios) in [
        (
            "default",
            SimulationOptions::default(),
            &[Scenario::Step, Scenario::Profile][..],
        ),
        (
            "dopri5",
            SimulationOptions::dormand_prince(),
            &[Scenario::Step, Scenario::Profile],
        ),
        (
            "ros34pw2",
            SimulationOptions::rosenbrock(),
            &[Scenario::Step, Scenario::Profile],
        ),
        (
            "trbdf2",
            SimulationOptions::trbdf2(),
            &[Scenario::Step, Scenario::Profile],
        ),
        ("ros2_1ms", ros2, &[Scenario::Profile]),
    ] {
        for &scenario in scenarios {
            group.bench_function(format!("{scenario}/{name}"), |b| {
                b.iter(|| {
                    run_scenario(
                        black_box(&parameters),
                        scenario,
                        None,
                        &options,
                        &mut NoTrace,
                    )
                    .unwrap()
                })
            });
        }
    }
    // diffsol's methods, each at the loosest tolerances (of the decades tried) at which it
    // meets the accuracy rule (docs/performance.md).
    for peer in diffsol_peer::Peer::ALL {
        for scenario in [Scenario::Step, Scenario::Profile] {
            let (rtol, atol) = diffsol_peer::tolerances(peer);
            group.bench_function(format!("{scenario}/{}", peer.name()), |b| {
                b.iter(|| diffsol_peer::run(peer, black_box(scenario), rtol, atol))
            });
        }
    }
    group.finish();
}

fn bench_rk4(c: &mut Criterion) {
    let parameters = EmaParameters::default();
    let (command, _, _) = profile_command();
    let start = mid_profile_state();
    let actuator = Actuator::new(&parameters, command.clone()).unwrap();
    let monolithic = MonolithicEma::new(&parameters, command).unwrap();
    let mut group = c.benchmark_group("rk4_step");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let h = 1e-4;
    let mut stepper = Rk4Stepper::new(STATE_COUNT);
    group.bench_function("actuator", |b| {
        b.iter(|| {
            let mut state = start;
            stepper.step(&actuator, black_box(MID_PROFILE_TIME), h, &mut state);
            state
        })
    });
    group.bench_function("monolithic", |b| {
        b.iter(|| {
            let mut state = start;
            stepper.step(&monolithic, black_box(MID_PROFILE_TIME), h, &mut state);
            state
        })
    });
    group.finish();
}

fn bench_linear(c: &mut Criterion) {
    use ema_solver::linear::log_space;
    use ema_system::linear::{LinearOptions, frequency_response, modes};
    let parameters = EmaParameters::default();
    let options = LinearOptions::default();
    let mut group = c.benchmark_group("linear");
    group.bench_function("modes", |b| {
        b.iter(|| modes(black_box(&parameters), &options).unwrap())
    });
    let frequencies = log_space(0.1, 100.0, 1000).unwrap();
    group.bench_function("bode_1000", |b| {
        b.iter(|| {
            frequency_response(
                black_box(&parameters),
                &options,
                "position_command",
                "rod_position",
                &frequencies,
                (0.1, 100.0),
            )
            .unwrap()
        })
    });
    group.finish();
}

fn bench_sweep(c: &mut Criterion) {
    use ema_system::sweep::{SweepAxis, SweepOptions, SweepScenario, run_sweep};
    let axis = SweepAxis::parse("prsm.clearance", "lin:2e-6:5e-5:64").unwrap();
    let mut group = c.benchmark_group("sweep");
    group
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for threads in [1, 2] {
        let options = SweepOptions {
            threads: Some(threads),
            ..SweepOptions::default()
        };
        group.bench_function(format!("clearance_64_threads_{threads}"), |b| {
            b.iter(|| {
                run_sweep(
                    &EmaParameters::default(),
                    std::slice::from_ref(&axis),
                    SweepScenario::Step,
                    &options,
                    &|_, _| {},
                )
                .unwrap()
            })
        });
    }
    group.finish();
}

/// The actuator with its Jacobian hidden: the stiff method then takes finite differences.
struct FiniteDifferences<'a>(&'a Actuator);

impl OdeSystem for FiniteDifferences<'_> {
    fn dimension(&self) -> usize {
        self.0.dimension()
    }
    fn state_name(&self, index: usize) -> &str {
        self.0.state_name(index)
    }
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]) {
        self.0.rhs(time, state, derivative)
    }
}

fn bench_jacobian(c: &mut Criterion) {
    let parameters = EmaParameters::default();
    let setup = ema_system::scenario::scenario_setup(Scenario::Profile, None).unwrap();
    let actuator = Actuator::new(&parameters, setup.command.clone()).unwrap();
    let hidden = FiniteDifferences(&actuator);
    let rosenbrock = SimulationOptions::rosenbrock();
    let mut group = c.benchmark_group("jacobian");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    let solve = |system: &dyn OdeSystem| {
        ema_system::scenario::solve_scenario(
            system,
            &setup,
            &rosenbrock,
            &mut |_: f64, _: &[f64]| {},
        )
        .unwrap()
        .statistics
    };
    for (name, system) in [
        ("profile_rosenbrock_exact", &actuator as &dyn OdeSystem),
        (
            "profile_rosenbrock_finite_differences",
            &hidden as &dyn OdeSystem,
        ),
    ] {
        let statistics = solve(system);
        eprintln!(
            "{name}: {} steps, {} rejected, {} rhs evaluations, {} Jacobians, {} factorisations",
            statistics.accepted_steps,
            statistics.rejected_steps,
            statistics.rhs_evaluations,
            statistics.jacobian_evaluations,
            statistics.factorisations
        );
        group.bench_function(name, |b| b.iter(|| solve(black_box(system))));
    }
    let state = mid_profile_state();
    let mut jacobian = vec![0.0; STATE_COUNT * STATE_COUNT];
    group.bench_function("one_exact", |b| {
        b.iter(|| {
            actuator.jacobian(
                black_box(MID_PROFILE_TIME),
                black_box(&state),
                &mut jacobian,
            )
        })
    });
    group.bench_function("one_forward_difference", |b| {
        let mut f0 = [0.0; STATE_COUNT];
        let mut f1 = [0.0; STATE_COUNT];
        b.iter(|| {
            actuator.rhs(MID_PROFILE_TIME, &state, &mut f0);
            let mut x = state;
            for j in 0..STATE_COUNT {
                let h = 1.5e-8 * x[j].abs().max(1.0);
                x[j] += h;
                actuator.rhs(MID_PROFILE_TIME, &x, &mut f1);
                x[j] = state[j];
                for i in 0..STATE_COUNT {
                    jacobian[i * STATE_COUNT + j] = (f1[i] - f0[i]) / h;
                }
            }
            black_box(&jacobian);
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_rhs,
    bench_solvers,
    bench_scenarios,
    bench_jacobian,
    bench_rk4,
    bench_linear,
    bench_sweep
);
criterion_main!(benches);
