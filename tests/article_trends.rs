//! The article's qualitative results, checked on the nonlinear model.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_actuator::system::{
    EmaParameters, Metrics, NoTrace, ProfileMetrics, Scenario, SimulationOptions, StepMetrics,
    run_scenario,
};

fn step(settings: &[&str]) -> StepMetrics {
    let mut p = EmaParameters::default();
    for s in settings {
        p.apply_setting(s).unwrap();
    }
    match run_scenario(
        &p,
        Scenario::Step,
        None,
        &SimulationOptions::default(),
        &mut NoTrace,
    )
    .unwrap()
    .metrics
    {
        Metrics::Step(m) => m,
        other => panic!("{other:?}"),
    }
}

fn profile(settings: &[&str]) -> ProfileMetrics {
    let mut p = EmaParameters::default();
    for s in settings {
        p.apply_setting(s).unwrap();
    }
    match run_scenario(
        &p,
        Scenario::Profile,
        None,
        &SimulationOptions::default(),
        &mut NoTrace,
    )
    .unwrap()
    .metrics
    {
        Metrics::Profile(m) => m,
        other => panic!("{other:?}"),
    }
}

#[test]
fn larger_clearance_gives_larger_overshoot_and_residual_oscillation() {
    // The spec's clearance sweep, 0.002 … 0.05 mm: both metrics must grow with every step up.
    let sweep: Vec<StepMetrics> = ["2e-6", "1e-5", "2e-5", "5e-5"]
        .iter()
        .map(|b| step(&[&format!("prsm.clearance={b}")]))
        .collect();
    for pair in sweep.windows(2) {
        eprintln!("{:?}\n -> {:?}", pair[0], pair[1]);
        assert!(pair[1].overshoot_percent > pair[0].overshoot_percent);
        assert!(pair[1].residual_p2p_m > pair[0].residual_p2p_m);
    }
}

#[test]
fn stiffer_anchorage_and_transmission_make_the_step_smoother() {
    let soft = step(&[
        "structure.anchorage_stiffness=1e7",
        "structure.transmission_stiffness=1e7",
    ]);
    let stiff = step(&[
        "structure.anchorage_stiffness=5e8",
        "structure.transmission_stiffness=5e8",
    ]);
    eprintln!("soft {soft:?}\nstiff {stiff:?}");
    assert!(stiff.overshoot_percent < soft.overshoot_percent);
    assert!(stiff.residual_p2p_m < 0.5 * soft.residual_p2p_m);
}

#[test]
fn stiffening_the_anchorage_helps_more_than_stiffening_the_transmission() {
    let anchorage = step(&[
        "structure.anchorage_stiffness=5e8",
        "structure.transmission_stiffness=1e7",
    ]);
    let transmission = step(&[
        "structure.anchorage_stiffness=1e7",
        "structure.transmission_stiffness=5e8",
    ]);
    eprintln!("anchorage {anchorage:?}\ntransmission {transmission:?}");
    assert!(anchorage.overshoot_percent < transmission.overshoot_percent);
}

#[test]
fn force_feedback_reduces_the_profile_tracking_error() {
    let off = profile(&[]);
    let on = profile(&["controller.force_feedback=true"]);
    eprintln!("off {off:?}\non {on:?}");
    assert!(on.max_error_m < off.max_error_m);
}
