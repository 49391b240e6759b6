//! The model files under `models/` build the same models as the declarations they stand for:
//! the reference's to the bit (its step and its modes too), and the examples' designs.
#![allow(clippy::unwrap_used, clippy::panic)]

#[path = "../examples/redundant_pair.rs"]
#[allow(dead_code)]
mod redundant_pair;

#[path = "../examples/direct_drive.rs"]
#[allow(dead_code)]
mod direct_drive;

#[path = "../examples/tandem_panels.rs"]
#[allow(dead_code)]
mod tandem_panels;

use ema_actuator::system::design::Design;
use ema_actuator::system::model_file::ModelFile;
use ema_actuator::system::{EmaParameters, NoTrace, Scenario, SimulationOptions};
use std::path::Path;

fn load(name: &str) -> ModelFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name);
    ModelFile::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The two designs declare the same model: the same parts with the same parameters, states,
/// signals, inputs and evaluation order.
fn same_model(file: &Design, declared: &Design) {
    let (a, b) = (file.model().unwrap(), declared.model().unwrap());
    assert_eq!(a.state_names(), b.state_names());
    assert_eq!(a.signal_names(), b.signal_names());
    assert_eq!(a.input_names(), b.input_names());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(file.parameters(), declared.parameters());
}

#[test]
fn the_reference_file_is_the_reference_to_the_bit() {
    let p = EmaParameters::default();
    let file = load("reference.toml").design();
    same_model(&file, &Design::reference(&p));
    let run = |design: &Design| {
        ema_actuator::system::scenario::run_design_scenario(
            design,
            Scenario::Step,
            None,
            &SimulationOptions::default(),
            &mut NoTrace,
        )
        .unwrap()
    };
    let (from_file, reference) = (run(&file), run(&Design::reference(&p)));
    assert_eq!(from_file.report.metrics, reference.report.metrics);
    assert_eq!(from_file.report.statistics, reference.report.statistics);
    assert_eq!(from_file.path, reference.path);
    let options = ema_actuator::system::analysis::LinearOptions::default();
    assert_eq!(
        ema_actuator::system::analysis::modes(&file.model().unwrap(), &options)
            .unwrap()
            .closed_loop,
        ema_actuator::system::linear::modes(&p, &options)
            .unwrap()
            .closed_loop
    );
}

#[test]
fn the_example_files_are_the_examples_designs() {
    let p = EmaParameters::default();
    same_model(
        &load("redundant_pair.toml").design(),
        &redundant_pair::design(&p),
    );
    same_model(
        &load("direct_drive.toml").design(),
        &direct_drive::design(&p),
    );
    same_model(
        &load("tandem_panels.toml").design(),
        &tandem_panels::design(&p),
    );
}

/// The bracket adds its node and the hinge: one more structural mode than the reference, and
/// a first mode below the reference's (the hinge is in series with the transmission).
#[test]
fn the_bracketed_surface_adds_a_mode_below_the_reference() {
    let file = load("bracketed_surface.toml").design();
    let model = file.model().unwrap();
    let reference = Design::reference(&EmaParameters::default())
        .model()
        .unwrap();
    assert_eq!(model.state_count(), reference.state_count() + 2);
    let options = ema_actuator::system::analysis::LinearOptions::default();
    let (bracketed, plain) = (
        ema_actuator::system::analysis::modes(&model, &options).unwrap(),
        ema_actuator::system::analysis::modes(&reference, &options).unwrap(),
    );
    assert_eq!(
        bracketed.structural.modes.len(),
        plain.structural.modes.len() + 1
    );
    assert!(bracketed.structural.modes[0].freq_hz < plain.structural.modes[0].freq_hz);
}
