//! The reference EMA's declaration: its inputs, its one geared chain owning the surface, and
//! the aerodynamic load.

use super::chain_context::ChainContext;
use super::declared::ChainKind;
use crate::chain::{ChainConnections, ChainHandle};
use crate::error::EmaError;
use ema_solver::model::{ModelBuilder, Signal};
use ema_solver::ports::Force;
use ema_structure::{AerodynamicConnections, AerodynamicLoad};

/// The reference EMA's declaration (see [`crate::actuator::reference_model`]).
pub(super) fn reference_declaration(
    m: &mut ModelBuilder,
    cx: &mut ChainContext<'_>,
) -> Result<(), EmaError> {
    declare_reference(m, cx).map(|_| ())
}

/// What the reference's declaration gives the parts declared after it.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceHandles {
    /// The drive chain's handles (its surface: `chain.surface`).
    pub chain: ChainHandle,
    /// The aerodynamic load's force on the surface.
    pub aero_force: Signal<Force>,
}

/// Declares the reference topology into `m` through `cx` (so that a run's faults, heating and
/// meter reach its chain): the inputs `position_command`, `command_rate` and
/// `external_force`, the geared drive chain of the shared set owning its surface, the
/// aerodynamic load on that surface, and the alias `current` for `motor_current`.
///
/// # Errors
/// A parameter out of range; a declaration error.
pub fn declare_reference(
    m: &mut ModelBuilder,
    cx: &mut ChainContext<'_>,
) -> Result<ReferenceHandles, EmaError> {
    let parameters = *cx.parameters("")?;
    let position_command = m.input("position_command");
    let command_rate = m.input("command_rate");
    let external_force = m.input("external_force");
    let chain = cx.drive_chain(
        m,
        "",
        ChainKind::Geared,
        ChainConnections {
            position_command,
            command_rate,
            surface: None,
        },
    )?;
    let aero_force = m.add(
        "aero",
        AerodynamicLoad::of_parameter(parameters.structure.aero_stiffness)?,
        AerodynamicConnections {
            surface: chain.surface,
            external_force,
            constant_external_force: parameters.load.external_force,
        },
    )?;
    m.alias("current", "motor_current");
    Ok(ReferenceHandles { chain, aero_force })
}
