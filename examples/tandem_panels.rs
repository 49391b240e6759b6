//! A flap in two panels, each driven by its own drive chain, with an interconnect strut
//! between the panels (the usual guard against a disconnected actuator). Each panel carries
//! half the reference surface inertia and half the aerodynamic stiffness; the strut is a
//! spring-damper of 5e6 N/m and 1000 N·s/m.
//!
//! Prints the first structural and closed-loop modes (with where they live), the 1 mm step
//! (inboard panel) and the bandwidth, as JSON with `--json`.
//!
//! Run: `cargo run --release --example tandem_panels [-- --json]`

use ema::solver::model::{Model, ModelBuilder, ModelError};
use ema::structure::{AerodynamicConnections, AerodynamicLoad, Mass, SpringDamper};
use ema::system::chain::ChainConnections;
use ema::system::variant::summarise;
use ema::system::{DriveChain, EmaParameters, MetricNames};
use std::error::Error;

/// Interconnect strut stiffness (N/m) and damping (N·s/m).
pub const STRUT: (f64, f64) = (5e6, 1000.0);

// --- model code (33 lines) ---------------------------------------------------------------
/// Two panels, two chains, one strut.
pub fn declare(parameters: &EmaParameters) -> Result<Model, ModelError> {
    let mut m = ModelBuilder::new();
    let position_command = m.input("position_command");
    let command_rate = m.input("command_rate");
    let external_force = m.input("external_force");
    let s = &parameters.structure;
    let mut panels = Vec::new();
    for side in ["inboard", "outboard"] {
        let panel = m.add(
            side,
            Mass::new(0.5 * s.surface_mass(), "structure.surface_inertia")?,
            (),
        )?;
        m.scoped(side, |m| {
            let connections = ChainConnections {
                position_command,
                command_rate,
                surface: Some(panel),
            };
            m.add("", DriveChain::new(parameters), connections)?;
            let load = AerodynamicConnections {
                surface: panel,
                external_force,
                constant_external_force: 0.5 * parameters.load.external_force,
            };
            m.add("aero", AerodynamicLoad::new(0.5 * s.aero_stiffness)?, load)
        })?;
        panels.push(panel);
    }
    let strut = SpringDamper::new(STRUT.0, STRUT.1, "strut")?;
    m.add("strut", strut, (panels[0], panels[1]))?;
    m.build()
}
// --- end of model code -------------------------------------------------------------------

fn main() -> Result<(), Box<dyn Error>> {
    let model = declare(&EmaParameters::default())?;
    let names = MetricNames {
        surface_position: "inboard_position".into(),
        rod_position: "inboard.rod_position".into(),
        current: "inboard.motor_current".into(),
        motor_speed: "inboard.motor_speed".into(),
    };
    let summary = summarise(
        &model,
        &names,
        ("position_command", "inboard_position"),
        |x, v, u| u.copy_from_slice(&[x, v, 0.0]),
    )?;
    if std::env::args().any(|a| a == "--json") {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("{summary:#?}");
    }
    Ok(())
}
