//! Jacobian and factorisation reuse of the implicit methods on the actuator's 40 s profile.
//!
//! Each method is run twice on the same problem: with its reuse policy (the options the
//! scenarios use) and with reuse switched off (a Jacobian for every accepted step, a
//! factorisation for every change of the step). Reuse must change the answer by no more than
//! the accuracy rule allows (0.1 % on the profile's max error, docs/performance.md), and it
//! must save what it is for. Measured (printed with `--nocapture`): TR-BDF2 takes one
//! Jacobian per 9.5 accepted steps and one factorisation per 9 attempts; ROS34PW2 one Jacobian
//! per 10 accepted steps and, as its 20 % hysteresis refactorises on most changes of the
//! step, one factorisation per 3.4 attempts. The bounds below are those figures with a margin
//! of about two, so that a policy that silently stops reusing fails.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use ema_solver::integrate::{
    Integrator, Problem, Rosenbrock, RosenbrockOptions, Sampling, Statistics, TrBdf2, TrBdf2Options,
};
use ema_system::scenario::scenario_setup;
use ema_system::{Actuator, EmaParameters, Scenario, SimulationOptions};

/// The rod-position state's name (the metric the accuracy rule is stated for).
const ROD_POSITION: &str = "rod_position";

/// Runs `integrator` over the profile from rest; the statistics and the max tracking error
/// on the 1 ms grid, m.
fn profile_run(integrator: &impl Integrator) -> (Statistics, f64) {
    let setup = scenario_setup(Scenario::Profile, None).unwrap();
    let actuator = Actuator::new(&EmaParameters::default(), setup.command.clone()).unwrap();
    let rod = actuator
        .model()
        .state_names()
        .iter()
        .position(|name| name == ROD_POSITION)
        .unwrap();
    let initial = actuator.initial_state();
    let problem = Problem {
        start_time: 0.0,
        end_time: setup.end_time,
        initial_state: &initial,
        breakpoints: &setup.command.discontinuities(false),
    };
    let mut max_error = 0.0_f64;
    let mut observer = |time: f64, state: &[f64]| {
        let command = setup.command.value_and_rate(time).0;
        max_error = max_error.max((command - state[rod]).abs());
    };
    let solution = integrator
        .solve(
            &actuator,
            &problem,
            &Sampling::Uniform {
                interval: setup.sample_interval,
            },
            &mut observer,
        )
        .unwrap();
    (solution.statistics, max_error)
}

/// Reuse keeps the answer (the accuracy rule) and saves Jacobians and factorisations.
fn check_reuse(
    name: &str,
    attempts_per_factorisation: usize,
    reused: (Statistics, f64),
    fresh: (Statistics, f64),
) {
    let ((with, error_with), (without, error_without)) = (reused, fresh);
    let attempts = |s: &Statistics| s.accepted_steps + s.rejected_steps;
    eprintln!("{name}: with reuse {with:?}, max error {error_with:e}");
    eprintln!("{name}: without reuse {without:?}, max error {error_without:e}");
    let difference = (error_with - error_without).abs() / error_without;
    assert!(
        difference < 1e-3,
        "{name}: max error {error_with:e} with reuse, {error_without:e} without"
    );
    // Without reuse, every accepted step took its own Jacobian.
    assert!(
        without.jacobian_evaluations >= without.accepted_steps,
        "{name} without reuse: {without:?}"
    );
    assert!(
        with.jacobian_evaluations * 5 < with.accepted_steps,
        "{name} with reuse: {with:?}"
    );
    assert!(
        with.factorisations * attempts_per_factorisation < attempts(&with),
        "{name} with reuse: {with:?}"
    );
    assert!(
        with.factorisations * 2 < without.factorisations,
        "{name}: {with:?} against {without:?}"
    );
}

#[test]
fn tr_bdf2_reuses_its_jacobian_and_factorisation_on_the_profile() {
    let adaptive = SimulationOptions::default().adaptive_options();
    let policy = TrBdf2Options::from_adaptive(&adaptive);
    let none = TrBdf2Options {
        jacobian_max_age: 1,
        refactor_ratio: 1.0,
        ..policy.clone()
    };
    check_reuse(
        "TR-BDF2",
        4,
        profile_run(&TrBdf2::new(policy).unwrap()),
        profile_run(&TrBdf2::new(none).unwrap()),
    );
}

#[test]
fn ros34pw2_reuses_its_jacobian_and_factorisation_on_the_profile() {
    let adaptive = SimulationOptions::rosenbrock().adaptive_options();
    // As the scenarios run it: the profile's nodes change the command, not ∂f/∂x.
    let policy = RosenbrockOptions {
        refresh_jacobian_at_breakpoints: false,
        ..RosenbrockOptions::from_adaptive(&adaptive)
    };
    let none = RosenbrockOptions {
        jacobian_max_age: 1,
        refactor_ratio: 1.0,
        refresh_jacobian_at_breakpoints: true,
        ..policy.clone()
    };
    check_reuse(
        "ROS34PW2",
        2,
        profile_run(&Rosenbrock::new(policy).unwrap()),
        profile_run(&Rosenbrock::new(none).unwrap()),
    );
}
