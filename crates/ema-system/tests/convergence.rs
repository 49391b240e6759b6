//! The default tolerances give converged metrics: tightening rtol and atol tenfold changes no
//! reported metric by more than 0.1 % with the default (automatic) method, and by more than
//! 0.5 % with Dormand–Prince and Rosenbrock at their own defaults.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_system::{
    EmaParameters, Method, Metrics, NoTrace, Scenario, SimulationOptions, run_scenario,
};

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

/// Largest change of a metric when the default method's tolerances are tightened tenfold.
const DEFAULT_LIMIT: f64 = 1e-3;
/// The same for Dormand–Prince and Rosenbrock at their own defaults.
const OTHER_LIMIT: f64 = 5e-3;

fn assert_converged(settings: &[&str], scenario: Scenario) {
    assert_converged_with(
        settings,
        scenario,
        SimulationOptions::default(),
        DEFAULT_LIMIT,
    );
}

fn assert_converged_with(
    settings: &[&str],
    scenario: Scenario,
    defaults: SimulationOptions,
    limit: f64,
) {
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
        assert!(change <= limit, "{name} changed by {:.3} %", change * 100.0);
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

/// Parameter sets far from the defaults: masses, stiffnesses, dampings and frictions halved
/// or doubled, and a clearance of 0.1 mm (50 times the default).
const FAR_SETS: [&[&str]; 9] = [
    &[
        "structure.nut_mass=6",
        "structure.rod_mass=10",
        "structure.housing_mass=40",
        "motor.rotor_inertia=0.002",
    ],
    &[
        "structure.nut_mass=1.5",
        "structure.rod_mass=2.5",
        "structure.housing_mass=10",
        "structure.surface_inertia=10",
    ],
    &[
        "prsm.contact_stiffness=2e8",
        "structure.nut_rod_stiffness=2e8",
        "structure.anchorage_stiffness=2.8e7",
        "structure.transmission_stiffness=2.8e7",
    ],
    &[
        "prsm.contact_stiffness=5e7",
        "structure.anchorage_stiffness=7e6",
        "structure.transmission_stiffness=7e6",
    ],
    &[
        "prsm.contact_damping=4472",
        "structure.nut_rod_damping=4472",
        "structure.anchorage_damping=167",
        "structure.transmission_damping=1673.5",
    ],
    &[
        "prsm.contact_damping=17888",
        "structure.anchorage_damping=668",
        "structure.transmission_damping=6694",
    ],
    &[
        "prsm.coulomb_torque=0.1",
        "prsm.stribeck_torque=0.06",
        "prsm.load_friction_c=0.16",
        "motor.viscous_friction=0.0382",
    ],
    &[
        "prsm.coulomb_torque=0.025",
        "prsm.stribeck_torque=0.015",
        "prsm.load_friction_c=0.04",
        "prsm.load_friction_d=0.01",
    ],
    &["prsm.clearance=1e-4"],
];

/// The metrics of accuracy rule B: the profile's largest tracking error, the step's
/// overshoot and residual oscillation.
const RULE_B: [&str; 3] = ["max_error_m", "overshoot_percent", "residual_p2p_m"];

#[test]
fn the_default_meets_rule_b_far_from_the_default_parameters() {
    for settings in FAR_SETS {
        let mut parameters = EmaParameters::default();
        for s in settings {
            parameters.apply_setting(s).unwrap();
        }
        for scenario in [Scenario::Step, Scenario::Profile] {
            let defaults = SimulationOptions::default();
            let base = metrics(&parameters, scenario, defaults, 1.0);
            // The converged value: tolerances a hundred times tighter.
            let converged = metrics(&parameters, scenario, defaults, 100.0);
            for ((name, a), (_, b)) in base.iter().zip(&converged) {
                if !RULE_B.contains(name) {
                    continue;
                }
                let change = (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
                eprintln!(
                    "{scenario} {settings:?} {name}: {a:e} vs {b:e} ({:.4} %)",
                    change * 100.0
                );
                assert!(
                    change <= DEFAULT_LIMIT,
                    "{scenario} {settings:?}: {name} is {:.3} % off the converged value",
                    change * 100.0
                );
            }
        }
    }
}

#[test]
fn dormand_prince_metrics_are_converged_at_its_default_tolerances() {
    let options = SimulationOptions::dormand_prince();
    assert_converged_with(&[], Scenario::Step, options, OTHER_LIMIT);
    assert_converged_with(&[], Scenario::Profile, options, OTHER_LIMIT);
}

#[test]
fn rosenbrock_metrics_are_converged_at_its_default_tolerances() {
    let options = SimulationOptions::rosenbrock();
    assert_converged_with(&[], Scenario::Profile, options, OTHER_LIMIT);
    assert_converged_with(&[], Scenario::Step, options, OTHER_LIMIT);
    assert_converged_with(
        &["prsm.clearance=5e-5"],
        Scenario::Step,
        options,
        OTHER_LIMIT,
    );
}

#[test]
fn the_default_method_is_explicit_for_the_step_and_stiff_for_the_profile() {
    let parameters = EmaParameters::default();
    for (scenario, stiff) in [(Scenario::Step, false), (Scenario::Profile, true)] {
        let statistics = |options: SimulationOptions| {
            run_scenario(&parameters, scenario, None, &options, &mut NoTrace)
                .unwrap()
                .statistics
        };
        let auto = statistics(SimulationOptions::default());
        let named = statistics(SimulationOptions {
            method: if stiff {
                Method::TrBdf2
            } else {
                Method::Adaptive
            },
            ..SimulationOptions::default()
        });
        // The nut mode (|λ| ≈ 9 000 1/s with the clearance closed) bounds an explicit method
        // to about 5 400 steps over the 2 s step and 109 000 over the 40 s profile.
        assert_eq!(auto, named, "{scenario}");
        assert_eq!(auto.factorisations > 0, stiff, "{scenario}");
    }
}

#[test]
fn the_default_method_judges_stiffness_with_the_contact_closed() {
    use ema_solver::integrate::{Automatic, Problem};
    // At rest the nut floats in its clearance and the contact's spring is not in the
    // Jacobian. With the clearance closed the default's nut mode is |λ| ≈ 9 000 1/s (about
    // 5 400 explicit steps over the 2 s step: explicit), and a 1e12 N/m contact puts it 100
    // times higher (stiff).
    let choice = |parameters: &EmaParameters| {
        let setup = ema_system::scenario::scenario_setup(Scenario::Step, None).unwrap();
        let actuator = ema_system::Actuator::new(parameters, setup.command.clone()).unwrap();
        let initial = actuator.initial_state();
        let problem = Problem {
            start_time: 0.0,
            end_time: setup.end_time,
            initial_state: &initial,
            breakpoints: &setup.command.discontinuities(true),
        };
        Automatic::choose(&actuator, &problem).unwrap()
    };
    let default = choice(&EmaParameters::default());
    assert!(!default.stiff, "{default:?}");
    assert!((8e3..1e4).contains(&default.spectral_radius), "{default:?}");
    let mut parameters = EmaParameters::default();
    parameters
        .set_number("prsm.contact_stiffness", 1e12)
        .unwrap();
    let stiff = choice(&parameters);
    assert!(stiff.stiff, "{stiff:?}");
    assert!(
        stiff.spectral_radius > 50.0 * default.spectral_radius,
        "{stiff:?}"
    );
    // The run takes the stiff method, and fewer evaluations than the explicit method's
    // stability bound alone would cost (six per step).
    let report = run_scenario(
        &parameters,
        Scenario::Step,
        None,
        &SimulationOptions::default(),
        &mut NoTrace,
    )
    .unwrap();
    let statistics = report.statistics;
    assert!(statistics.factorisations > 0, "{statistics:?}");
    assert!(
        (statistics.rhs_evaluations as f64) < 6.0 * stiff.explicit_steps,
        "{statistics:?} against {stiff:?}"
    );
}

#[test]
fn every_adaptive_method_agrees_with_dormand_prince_on_every_metric() {
    for scenario in [Scenario::Step, Scenario::Profile] {
        let parameters = EmaParameters::default();
        let explicit = metrics(
            &parameters,
            scenario,
            SimulationOptions::dormand_prince(),
            1.0,
        );
        for (options, limit) in [
            (SimulationOptions::rosenbrock(), OTHER_LIMIT),
            (SimulationOptions::default(), DEFAULT_LIMIT + OTHER_LIMIT),
        ] {
            let other = metrics(&parameters, scenario, options, 1.0);
            for ((name, a), (_, b)) in explicit.iter().zip(&other) {
                if a.is_nan() && b.is_nan() {
                    continue;
                }
                let difference = (a - b).abs() / a.abs();
                assert!(
                    difference <= limit,
                    "{scenario} {name} {:?}: {a:e} vs {b:e}",
                    options.method
                );
            }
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
    let explicit = run(&SimulationOptions::dormand_prince());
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
