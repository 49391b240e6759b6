//! What a drive chain refuses to declare, and that the error says what went wrong (not a
//! signal's writers, nor a duplicate name).
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_solver::model::{ModelBuilder, ModelError};
use ema_system::faults::FaultSchedule;
use ema_system::{ChainConnections, DriveChain, EmaParameters};

#[test]
fn a_gust_given_to_a_drive_chain_is_refused_as_a_misplaced_fault() {
    let gust = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/gust.csv");
    let faults = FaultSchedule::none()
        .with_options(&[format!("gust={gust}@0.5")])
        .unwrap();
    let mut m = ModelBuilder::new();
    let connections = ChainConnections {
        position_command: m.input("position_command"),
        command_rate: m.input("command_rate"),
        surface: None,
    };
    let error = m
        .add(
            "",
            DriveChain::new(&EmaParameters::default()).with_faults(faults),
            connections,
        )
        .unwrap_err();
    match &error {
        ModelError::InvalidDeclaration { what, reason } => {
            assert!(what.contains("`gust`"), "{what}");
            assert!(reason.contains("external force"), "{reason}");
        }
        other => panic!("not a declaration error: {other:?}"),
    }
    assert!(
        error
            .to_string()
            .starts_with("cannot declare the fault `gust`")
    );
}
