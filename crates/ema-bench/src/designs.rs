//! Designs the measurements of model size and of a user's part are made on.
//!
//! Contract: [`fleet`] is `chains` geared chains (parameter sets `chain0`, `chain1`, …), two on
//! each of `chains / 2` surfaces of the reference's inertia and aerodynamic stiffness
//! (`surface0`, …): two chains are the redundant pair; [`with_surface_damper`] is the
//! reference with a viscous damper from its surface to the airframe written as a part outside
//! the library, as a user would.

use ema_solver::integrate::{AdaptiveOptions, DormandPrince, Integrator, Problem, Sampling};
use ema_solver::model::{Frame, Part, Role, TranslationalNode};
use ema_solver::ports::Force;
use ema_solver::scalar::Scalar;
use ema_solver::system::OdeSystem;
use ema_structure::{AerodynamicConnections, AerodynamicLoad, Mass};
use ema_system::chain::ChainConnections;
use ema_system::command::{Command, ProfileTable};
use ema_system::design::{ChainKind, DeclaredModel, Design, ParameterSets};
use ema_system::evaluation::DrivenModel;
use ema_system::stimulus::{InputBindings, ModelInputs};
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
            let aero = AerodynamicLoad::of_parameter(s.aero_stiffness)?;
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
    Design::reference_with(
        "reference with a surface damper",
        parameters,
        move |m, reference| {
            let damper = SurfaceDamper {
                node: reference.chain.surface,
                damping,
            };
            m.part("damper", damper);
            Ok(())
        },
    )
}

/// When the right-hand side's state is taken, s into the command profile: mid-profile, with
/// the rod moving and the contact closed (the reference's `rhs_loop` state).
pub const MID_PROFILE_TIME: f64 = 12.0;

/// `declared` driven by the 1 mm step's command, at the state it reaches
/// [`MID_PROFILE_TIME`] into the built-in command profile (Dormand–Prince, 1 ms steps at most).
///
/// # Errors
/// A model without the command's inputs; a failed solve.
pub fn at_mid_profile(
    declared: &DeclaredModel,
) -> Result<(DrivenModel<ModelInputs>, Vec<f64>), EmaError> {
    let command = Command::Profile(ProfileTable::builtin()?);
    let breakpoints = command.breakpoints();
    let profile = ModelInputs::new(declared, command, &InputBindings::standard())?;
    let system = DrivenModel::for_declared(declared, profile);
    let initial = vec![0.0; system.dimension()];
    let mut state = initial.clone();
    DormandPrince::new(AdaptiveOptions {
        max_step: 1e-3,
        ..AdaptiveOptions::default()
    })?
    .solve(
        &system,
        &Problem {
            start_time: 0.0,
            end_time: MID_PROFILE_TIME,
            initial_state: &initial,
            breakpoints: &breakpoints,
        },
        &Sampling::Times(vec![MID_PROFILE_TIME]),
        &mut |_t: f64, x: &[f64]| state.copy_from_slice(x),
    )?;
    let step = Command::Step {
        time: 0.1,
        amplitude: 1e-3,
    };
    let inputs = ModelInputs::new(declared, step, &InputBindings::standard())?;
    Ok((system.with_inputs(inputs), state))
}
