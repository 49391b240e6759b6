//! The default tolerances give converged metrics: tightening rtol and atol tenfold changes no
//! reported metric by more than 0.5 %.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_system::{EmaParameters, Metrics, NoTrace, Scenario, SimulationOptions, run_scenario};

fn metrics(
    parameters: &EmaParameters,
    scenario: Scenario,
    defaults: SimulationOptions,
    tighten: f64,
) -> Vec<(&'static str, f64)> {
    let options = SimulationOptions {
        relative_tolerance: defaults.relative_tolerance / tighten,
        absolute_tolerance: defaults.absolute_tolerance / tighten,
        ..defaults
    };
    match run_scenario(parameters, scenario, None, &options, &mut NoTrace)
        .unwrap()
        .metrics
    {
        Metrics::Step(m) => vec![
            ("overshoot_percent", m.overshoot_percent),
            ("residual_p2p_m", m.residual_p2p_m),
            ("rise_time_s", m.rise_time_s.unwrap_or(f64::NAN)),
            ("settling_time_s", m.settling_time_s.unwrap_or(f64::NAN)),
        ],
        Metrics::Profile(m) => vec![
            ("max_error_m", m.max_error_m),
            ("relative_error", m.relative_error),
            ("rms_error_m", m.rms_error_m),
            ("peak_current_a", m.peak_current_a),
            ("peak_speed_rad_s", m.peak_speed_rad_s),
        ],
    }
}

fn assert_converged(settings: &[&str], scenario: Scenario) {
    assert_converged_with(settings, scenario, SimulationOptions::default());
}

fn assert_converged_with(settings: &[&str], scenario: Scenario, defaults: SimulationOptions) {
    let mut parameters = EmaParameters::default();
    for s in settings {
        parameters.apply_setting(s).unwrap();
    }
    let base = metrics(&parameters, scenario, defaults, 1.0);
    let tight = metrics(&parameters, scenario, defaults, 10.0);
    for ((name, a), (_, b)) in base.iter().zip(&tight) {
        if a.is_nan() && b.is_nan() {
            continue;
        }
        let change = (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
        eprintln!(
            "{scenario} {settings:?} {name}: {a:e} vs {b:e} ({:.4} %)",
            change * 100.0
        );
        assert!(change <= 5e-3, "{name} changed by {:.3} %", change * 100.0);
    }
}

#[test]
fn step_metrics_are_converged_at_default_tolerances() {
    assert_converged(&[], Scenario::Step);
    assert_converged(&["prsm.clearance=5e-5"], Scenario::Step);
}

#[test]
fn profile_metrics_are_converged_at_default_tolerances() {
    assert_converged(&[], Scenario::Profile);
}

#[test]
fn rosenbrock_metrics_are_converged_at_its_default_tolerances() {
    assert_converged_with(&[], Scenario::Profile, SimulationOptions::rosenbrock());
    assert_converged_with(&[], Scenario::Step, SimulationOptions::rosenbrock());
    assert_converged_with(
        &["prsm.clearance=5e-5"],
        Scenario::Step,
        SimulationOptions::rosenbrock(),
    );
}

#[test]
fn rosenbrock_and_dormand_prince_agree_on_every_metric() {
    for scenario in [Scenario::Step, Scenario::Profile] {
        let parameters = EmaParameters::default();
        let explicit = metrics(&parameters, scenario, SimulationOptions::default(), 1.0);
        let implicit = metrics(&parameters, scenario, SimulationOptions::rosenbrock(), 1.0);
        for ((name, a), (_, b)) in explicit.iter().zip(&implicit) {
            if a.is_nan() && b.is_nan() {
                continue;
            }
            let difference = (a - b).abs() / a.abs();
            assert!(difference <= 5e-3, "{scenario} {name}: {a:e} vs {b:e}");
        }
    }
}

#[test]
fn rosenbrock_runs_the_profile_with_a_fraction_of_the_evaluations() {
    let parameters = EmaParameters::default();
    let run = |options: &SimulationOptions| {
        run_scenario(&parameters, Scenario::Profile, None, options, &mut NoTrace)
            .unwrap()
            .statistics
    };
    let explicit = run(&SimulationOptions::default());
    let implicit = run(&SimulationOptions::rosenbrock());
    // The explicit method is held at the nut mode's stability limit; the L-stable one is not.
    assert!(
        implicit.accepted_steps * 4 < explicit.accepted_steps,
        "{implicit:?} vs {explicit:?}"
    );
    assert!(implicit.rhs_evaluations * 4 < explicit.rhs_evaluations);
    assert!(implicit.jacobian_evaluations > 0 && implicit.factorisations > 0);
}

#[test]
fn metrics_are_the_same_whether_or_not_the_trace_reads_the_signals() {
    let parameters = EmaParameters::default();
    for scenario in [Scenario::Step, Scenario::Profile] {
        let options = SimulationOptions::rosenbrock();
        let without = run_scenario(&parameters, scenario, None, &options, &mut NoTrace).unwrap();
        let mut samples = 0usize;
        let mut counting = |_t: f64, _x: &[f64], _u: &[f64], _s: &[f64]| samples += 1;
        let with = run_scenario(&parameters, scenario, None, &options, &mut counting).unwrap();
        assert!(samples > 1000);
        assert_eq!(
            format!("{:?}", without.metrics),
            format!("{:?}", with.metrics)
        );
        assert_eq!(without.statistics, with.statistics);
    }
}
