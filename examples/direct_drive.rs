//! A direct-drive EMA: the motor on the screw with no gear, on the reference structure and
//! surface, crate defaults otherwise. With no reduction the nut travels 3.33× further per
//! motor radian, so the same position gain makes a 3.33× stiffer position loop, and the
//! reflected rotor inertia falls by N² = 11.
//!
//! Prints the first structural and closed-loop modes (with where they live), the 1 mm step
//! and the bandwidth, as JSON with `--json`.
//!
//! Run: `cargo run --release --example direct_drive [-- --json]`

use ema_actuator::structure::{AerodynamicConnections, AerodynamicLoad};
use ema_actuator::system::EmaParameters;
use ema_actuator::system::chain::ChainConnections;
use ema_actuator::system::design::{ChainKind, Design, ParameterSets};
use ema_actuator::system::variant::summarise;
use std::error::Error;

// --- model code (23 lines) ---------------------------------------------------------------
/// The reference topology with the gear removed.
pub fn design(parameters: &EmaParameters) -> Design {
    Design::new(
        "direct drive",
        ParameterSets::single(*parameters),
        |m, cx| {
            let position_command = m.input("position_command");
            let command_rate = m.input("command_rate");
            let external_force = m.input("external_force");
            let connections = ChainConnections {
                position_command,
                command_rate,
                surface: None,
            };
            let chain = cx.drive_chain(m, "", ChainKind::DirectDrive, connections)?;
            let p = cx.parameters("")?;
            let load = AerodynamicConnections {
                surface: chain.surface,
                external_force,
                constant_external_force: p.load.external_force,
            };
            m.add(
                "aero",
                AerodynamicLoad::of_parameter(p.structure.aero_stiffness)?,
                load,
            )?;
            Ok(())
        },
    )
}
// --- end of model code -------------------------------------------------------------------

fn main() -> Result<(), Box<dyn Error>> {
    let summary = summarise(
        &design(&EmaParameters::default()),
        ("position_command", "surface_position"),
    )?;
    if std::env::args().any(|a| a == "--json") {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("{summary:#?}");
    }
    Ok(())
}
