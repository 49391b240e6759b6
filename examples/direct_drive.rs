//! A direct-drive EMA: the motor on the screw with no gear, on the reference structure and
//! surface, crate defaults otherwise. With no reduction the nut travels 3.33× further per
//! motor radian, so the same position gain makes a 3.33× stiffer position loop, and the
//! reflected rotor inertia falls by N² = 11.
//!
//! Prints the first structural and closed-loop modes (with where they live), the 1 mm step
//! and the bandwidth, as JSON with `--json`.
//!
//! Run: `cargo run --release --example direct_drive [-- --json]`

use ema::solver::model::{Model, ModelBuilder, ModelError};
use ema::structure::{AerodynamicConnections, AerodynamicLoad};
use ema::system::chain::ChainConnections;
use ema::system::variant::summarise;
use ema::system::{DriveChain, EmaParameters, MetricNames};
use std::error::Error;

// --- model code (23 lines) ---------------------------------------------------------------
/// The reference topology with the gear removed.
pub fn declare(parameters: &EmaParameters) -> Result<Model, ModelError> {
    let mut m = ModelBuilder::new();
    let position_command = m.input("position_command");
    let command_rate = m.input("command_rate");
    let external_force = m.input("external_force");
    let connections = ChainConnections {
        position_command,
        command_rate,
        surface: None,
    };
    let chain = m.add("", DriveChain::new(parameters).direct_drive(), connections)?;
    let load = AerodynamicConnections {
        surface: chain.surface,
        external_force,
        constant_external_force: parameters.load.external_force,
    };
    m.add(
        "aero",
        AerodynamicLoad::new(parameters.structure.aero_stiffness)?,
        load,
    )?;
    m.build()
}
// --- end of model code -------------------------------------------------------------------

fn main() -> Result<(), Box<dyn Error>> {
    let model = declare(&EmaParameters::default())?;
    let summary = summarise(
        &model,
        &MetricNames::default(),
        ("position_command", "surface_position"),
        |x, v, u| u.copy_from_slice(&[x, v, 0.0]),
    )?;
    if std::env::args().any(|a| a == "--json") {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("{summary:#?}");
    }
    Ok(())
}
