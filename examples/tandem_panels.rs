//! A flap in two panels, each driven by its own drive chain, with an interconnect strut
//! between the panels (the usual guard against a disconnected actuator). Each panel carries
//! half the reference surface inertia and half the aerodynamic stiffness; the strut is a
//! spring-damper of 5e6 N/m and 1000 N·s/m.
//!
//! Prints the first structural and closed-loop modes (with where they live), the 1 mm step
//! (inboard panel) and the bandwidth, as JSON with `--json`.
//!
//! Run: `cargo run --release --example tandem_panels [-- --json]`

use ema_actuator::structure::{AerodynamicConnections, AerodynamicLoad, Mass, SpringDamper};
use ema_actuator::system::EmaParameters;
use ema_actuator::system::chain::ChainConnections;
use ema_actuator::system::design::{ChainKind, Design, ParameterSets};
use ema_actuator::system::variant::summarise;
use std::error::Error;

/// Interconnect strut stiffness (N/m) and damping (N·s/m).
pub const STRUT: (f64, f64) = (5e6, 1000.0);

// --- model code (33 lines) ---------------------------------------------------------------
/// Two panels, two chains (sets `inboard` and `outboard`), one strut.
pub fn design(parameters: &EmaParameters) -> Design {
    let p = *parameters;
    let sets = ParameterSets::shared(p)
        .with_set("inboard", p)
        .with_set("outboard", p);
    Design::new("tandem panels", sets, |m, cx| {
        let position_command = m.input("position_command");
        let command_rate = m.input("command_rate");
        let external_force = m.input("external_force");
        let shared = *cx.parameters("")?;
        let s = &shared.structure;
        let mut panels = Vec::new();
        for side in ["inboard", "outboard"] {
            let mass = Mass::new(0.5 * s.surface_mass(), "structure.surface_inertia")?;
            let panel = m.add(&format!("{side}_panel"), mass, ())?;
            m.scoped(side, |m| {
                let connections = ChainConnections {
                    position_command,
                    command_rate,
                    surface: Some(panel),
                };
                cx.drive_chain(m, side, ChainKind::Geared, connections)?;
                let load = AerodynamicConnections {
                    surface: panel,
                    external_force,
                    constant_external_force: 0.5 * shared.load.external_force,
                };
                m.add("aero", AerodynamicLoad::new(0.5 * s.aero_stiffness)?, load)
            })?;
            panels.push(panel);
        }
        let strut = SpringDamper::new(STRUT.0, STRUT.1, "strut")?;
        m.add("strut", strut, (panels[0], panels[1]))?;
        Ok(())
    })
}
// --- end of model code -------------------------------------------------------------------

fn main() -> Result<(), Box<dyn Error>> {
    let summary = summarise(
        &design(&EmaParameters::default()),
        ("position_command", "inboard_panel_position"),
    )?;
    if std::env::args().any(|a| a == "--json") {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("{summary:#?}");
    }
    Ok(())
}
