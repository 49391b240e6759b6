//! Designs the measurements of model size and of a user's part are made on.
//!
//! Contract: [`fleet`] is `chains` geared chains (parameter sets `chain0`, `chain1`, …), two on
//! each of `chains / 2` surfaces of the reference's inertia and aerodynamic stiffness
//! (`surface0`, …): two chains are the redundant pair; [`with_surface_damper`] is the
//! reference with a viscous damper from its surface to the airframe written as a part outside
//! the library, as a user would.

use ema_solver::model::{Frame, ModelBuilder, Part, Role, TranslationalNode};
use ema_solver::ports::Force;
use ema_solver::scalar::Scalar;
use ema_structure::{AerodynamicConnections, AerodynamicLoad, Mass};
use ema_system::chain::ChainConnections;
use ema_system::design::{ChainKind, Design, ParameterSets};
use ema_system::{EmaError, EmaParameters};

/// `chains` chains in pairs on `chains / 2` surfaces (see the module documentation).
pub fn fleet(chains: usize) -> Design {
    let p = EmaParameters::default();
    let mut sets = ParameterSets::shared(p);
    for c in 0..chains {
        sets = sets.with_set(&format!("chain{c}"), p);
    }
    Design::new("fleet", sets, move |m, cx| {
        let position_command = m.input("position_command");
        let command_rate = m.input("command_rate");
        let external_force = m.input("external_force");
        let s = cx.parameters("")?.structure;
        for surface in 0..chains.div_ceil(2) {
            let name = format!("surface{surface}");
            let mass = Mass::new(s.surface_mass(), "structure.surface_inertia")?;
            let node = m.add(&name, mass, ())?;
            for chain in (2 * surface..(2 * surface + 2).min(chains)).map(|c| format!("chain{c}")) {
                let connections = ChainConnections {
                    position_command,
                    command_rate,
                    surface: Some(node),
                };
                m.scoped(&chain, |m| {
                    cx.drive_chain(m, &chain, ChainKind::Geared, connections)
                })?;
            }
            let load = AerodynamicConnections {
                surface: node,
                external_force,
                constant_external_force: 0.0,
            };
            let aero = AerodynamicLoad::new(s.aero_stiffness)?;
            m.add(&format!("{name}_aero"), aero, load)?;
        }
        Ok(())
    })
}

/// A viscous damper from a node to the airframe, `F = −c·v`: a part written outside the
/// library.
#[derive(Debug, Clone)]
pub struct SurfaceDamper {
    /// The node it damps.
    pub node: TranslationalNode,
    /// Its damping, N·s/m.
    pub damping: f64,
}

impl Part for SurfaceDamper {
    fn role(&self) -> Role {
        Role::Element
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let velocity = frame.motion(self.node).velocity;
        frame.apply_force(self.node, Force(-velocity * self.damping));
    }
}

/// The reference with a [`SurfaceDamper`] of `damping` (N·s/m) on its surface.
pub fn with_surface_damper(parameters: &EmaParameters, damping: f64) -> Design {
    let reference = Design::reference(parameters);
    let sets = reference.parameters().clone();
    Design::new("reference with a surface damper", sets, move |m, cx| {
        declare_reference_with_damper(m, cx, damping)
    })
}

fn declare_reference_with_damper(
    m: &mut ModelBuilder,
    cx: &mut ema_system::design::ChainContext<'_>,
    damping: f64,
) -> Result<(), EmaError> {
    let p = *cx.parameters("")?;
    let position_command = m.input("position_command");
    let command_rate = m.input("command_rate");
    let external_force = m.input("external_force");
    let connections = ChainConnections {
        position_command,
        command_rate,
        surface: None,
    };
    let chain = cx.drive_chain(m, "", ChainKind::Geared, connections)?;
    let load = AerodynamicConnections {
        surface: chain.surface,
        external_force,
        constant_external_force: p.load.external_force,
    };
    m.add(
        "aero",
        AerodynamicLoad::new(p.structure.aero_stiffness)?,
        load,
    )?;
    m.part(
        "damper",
        SurfaceDamper {
            node: chain.surface,
            damping,
        },
    );
    Ok(())
}
