//! The linear options ask the reference's parts for the simplifications they honour, by the
//! names the drive and the controller declare: each option is one of them, the defaults are
//! all of them, and one switched off leaves its nonlinearity in the model.
#![allow(clippy::unwrap_used)]

use ema_solver::model::{Model, Simplifications};
use ema_system::EmaParameters;
use ema_system::linear::LinearOptions;

fn reference() -> Model {
    ema_system::reference_model(&EmaParameters::default())
        .unwrap()
        .0
}

/// `model`'s derivatives at `state` with the command at 1 mm.
fn derivatives(model: &Model, state: &[f64]) -> Vec<f64> {
    let mut inputs = vec![0.0; model.input_count()];
    if let Ok(ema_solver::model::Quantity::Input(i)) = model.quantity("position_command") {
        inputs[i] = 1e-3;
    }
    let mut derivative = vec![f64::NAN; model.state_count()];
    model.derivatives(state, &inputs, &mut derivative);
    derivative
}

/// States away from rest: every state a small, distinct value, the motor turning.
fn moving(model: &Model) -> Vec<f64> {
    model
        .state_names()
        .iter()
        .enumerate()
        .map(|(i, name)| match name.as_str() {
            "motor_speed" => 0.3,
            _ if i % 2 == 0 => 1e-5 * (i as f64 + 1.0),
            _ => -1e-5 * (i as f64 + 1.0),
        })
        .collect()
}

#[test]
fn the_reference_honours_the_four_simplifications_the_options_name() {
    let names: Vec<&str> = reference()
        .simplifications()
        .into_iter()
        .map(|s| s.name())
        .collect();
    assert_eq!(
        names,
        [
            "clearance_closed",
            "ideal_gear",
            "remove_friction",
            "saturations_inactive"
        ]
    );
    let asked = LinearOptions::default().simplifications();
    for simplification in reference().simplifications() {
        assert!(asked.contains(simplification), "{simplification}");
    }
}

#[test]
fn the_default_options_simplify_as_every_simplification_does() {
    let model = reference();
    let state = moving(&model);
    let defaults = model.simplified(&LinearOptions::default().simplifications());
    let all = model.simplified(&Simplifications::ALL);
    assert_eq!(derivatives(&defaults, &state), derivatives(&all, &state));
    // And that is not the nonlinear model.
    assert_ne!(derivatives(&defaults, &state), derivatives(&model, &state));
}

#[test]
fn an_option_switched_off_keeps_its_nonlinearity() {
    let model = reference();
    let state = moving(&model);
    let all = derivatives(&model.simplified(&Simplifications::ALL), &state);
    let without =
        |options: LinearOptions| derivatives(&model.simplified(&options.simplifications()), &state);
    for (name, options) in [
        (
            "clearance_closed",
            LinearOptions {
                clearance_closed: false,
                ..LinearOptions::default()
            },
        ),
        (
            "ideal_gear",
            LinearOptions {
                ideal_gear: false,
                ..LinearOptions::default()
            },
        ),
        (
            "remove_friction",
            LinearOptions {
                remove_friction: false,
                ..LinearOptions::default()
            },
        ),
    ] {
        assert_ne!(without(options), all, "{name} off changes nothing");
    }
    // The limits matter only beyond them: a resolver reading of about −1 m saturates the loops.
    let mut far = state.clone();
    far[model.state_index("motor_angle").unwrap()] = -1e4;
    let saturated = LinearOptions {
        saturations_inactive: false,
        ..LinearOptions::default()
    };
    assert_ne!(
        derivatives(&model.simplified(&saturated.simplifications()), &far),
        derivatives(&model.simplified(&Simplifications::ALL), &far)
    );
}
