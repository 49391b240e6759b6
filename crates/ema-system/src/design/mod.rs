//! A design: a declaration of any actuator together with the parameter sets it is declared
//! from, so that every analysis can rebuild it with a parameter changed, faults attached to
//! its chains, the winding's heating or the energy audit.
//!
//! Contract: [`Design::build`] runs the declaration into a [`ModelBuilder`], with a
//! [`ChainContext`] through which it declares its drive chains; the result is a
//! [`DeclaredModel`]: the [`Model`] and, for every chain, its scope, handles and faults.
//! Parameter keys are instance-scoped (`right.prsm.clearance`); a key no part of the model
//! reads is refused ([`Design::check_key_acts`]), and so is a fault whose target is not a chain
//! of the model.
//!
//! ```
//! use ema_system::design::{ChainKind, Design, ParameterSets};
//! use ema_system::chain::ChainConnections;
//! use ema_system::EmaParameters;
//! use ema_structure::{AerodynamicConnections, AerodynamicLoad, Mass};
//!
//! // Two chains on one surface: the shared set (the top level's) holds the surface's.
//! let p = EmaParameters::default();
//! let sets = ParameterSets::shared(p).with_set("left", p).with_set("right", p);
//! let pair = Design::new("redundant pair", sets, |m, cx| {
//!     let position_command = m.input("position_command");
//!     let command_rate = m.input("command_rate");
//!     let external_force = m.input("external_force");
//!     let shared = *cx.parameters("")?;
//!     let surface = m.add("surface", Mass::new(shared.structure.surface_mass(), "structure.surface_inertia")?, ())?;
//!     for side in ["left", "right"] {
//!         let connections = ChainConnections { position_command, command_rate, surface: Some(surface) };
//!         m.scoped(side, |m| cx.drive_chain(m, side, ChainKind::Geared, connections))?;
//!     }
//!     let load = AerodynamicConnections { surface, external_force, constant_external_force: 0.0 };
//!     m.add("aero", AerodynamicLoad::of_parameter(shared.structure.aero_stiffness)?, load)?;
//!     Ok(())
//! });
//! let declared = pair.build(&Default::default())?;
//! assert_eq!(declared.chains.len(), 2);
//! assert_eq!(declared.model.state_count(), 2 * 12 + 2);
//! let mut wider = pair.clone();
//! wider.apply_setting("right.prsm.clearance=5e-5")?;
//! assert!(pair.check_key_acts("prsm.clearance").is_err(), "the shared set's screw is no part's");
//! # Ok::<(), ema_system::EmaError>(())
//! ```
//!
//! One file per concept: this one holds the design and how it is built; `chain_context` what
//! a declaration declares its chains through, `declared` what a build gives (the model and
//! its chains) and `reference` the reference EMA's declaration.

mod chain_context;
mod declared;
mod reference;

pub use chain_context::ChainContext;
pub use declared::{ChainKind, DeclaredChain, DeclaredModel};
use reference::reference_declaration;
pub use reference::{ReferenceHandles, declare_reference};

use crate::error::EmaError;
use crate::faults::{FaultKind, FaultSchedule};
pub use crate::parameter_sets::ParameterSets;
use crate::parameters::EmaParameters;
use ema_solver::model::{Model, ModelBuilder, Quantity};
use std::sync::Arc;

/// How a design is built for a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BuildOptions {
    /// The faults, each on its target.
    pub faults: FaultSchedule,
    /// Model the winding's heating in every chain (`thermal.enabled` in every set).
    pub thermal: bool,
    /// Carry the energy audit's quadratures ([`Model::with_energy_audit`]).
    pub energy_audit: bool,
    /// Declare each chain's meter ([`crate::energy::ChainMeter`]: its `i²` integral and the
    /// terminal, bus and surface powers), with this efficiency of the drive from the DC bus
    /// to the terminals, in (0, 1].
    pub meters: Option<f64>,
}

/// The declaration of a design: it declares the model into the builder, and its drive chains
/// through the context.
pub type Declaration =
    dyn Fn(&mut ModelBuilder, &mut ChainContext<'_>) -> Result<(), EmaError> + Send + Sync;

/// A declaration and the parameter sets it reads (see the module documentation).
#[derive(Clone)]
pub struct Design {
    name: String,
    parameters: ParameterSets,
    declaration: Arc<Declaration>,
}

impl std::fmt::Debug for Design {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Design")
            .field("name", &self.name)
            .field("parameters", &self.parameters)
            .finish_non_exhaustive()
    }
}

impl Design {
    /// A design named `name` (for messages and reports) of `declaration` over `parameters`.
    pub fn new(
        name: &str,
        parameters: ParameterSets,
        declaration: impl Fn(&mut ModelBuilder, &mut ChainContext<'_>) -> Result<(), EmaError>
        + Send
        + Sync
        + 'static,
    ) -> Self {
        Self {
            name: name.to_owned(),
            parameters,
            declaration: Arc::new(declaration),
        }
    }

    /// The reference EMA of the model spec on `parameters`: one geared chain at the top level
    /// owning its surface, and the aerodynamic load.
    pub fn reference(parameters: &EmaParameters) -> Self {
        Self::new(
            "reference",
            ParameterSets::single(*parameters),
            reference_declaration,
        )
    }

    /// The reference on `parameters` with parts of one's own declared after it by `extend`
    /// (a damper on the surface, a filter of a signal), which is given the reference's handles.
    pub fn reference_with(
        name: &str,
        parameters: &EmaParameters,
        extend: impl Fn(&mut ModelBuilder, &ReferenceHandles) -> Result<(), EmaError>
        + Send
        + Sync
        + 'static,
    ) -> Self {
        Self::new(name, ParameterSets::single(*parameters), move |m, cx| {
            let handles = declare_reference(m, cx)?;
            extend(m, &handles)
        })
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its parameter sets.
    pub fn parameters(&self) -> &ParameterSets {
        &self.parameters
    }

    /// Its parameter sets, to change.
    pub fn parameters_mut(&mut self) -> &mut ParameterSets {
        &mut self.parameters
    }

    /// The same design on other parameter sets.
    pub fn with_parameters(&self, parameters: ParameterSets) -> Self {
        Self {
            parameters,
            ..self.clone()
        }
    }

    /// Applies one `[SCOPE.]KEY=VALUE` setting (see [`ParameterSets::apply_setting`]).
    ///
    /// # Errors
    /// As [`ParameterSets::apply_setting`].
    pub fn apply_setting(&mut self, setting: &str) -> Result<(), EmaError> {
        self.parameters.apply_setting(setting)
    }

    /// The model with no fault, no heating beyond the sets' own and no audit.
    ///
    /// # Errors
    /// As [`Design::build`].
    pub fn model(&self) -> Result<Model, EmaError> {
        Ok(self.build(&BuildOptions::default())?.model)
    }

    /// Declares the model on `parameters` with `faults` (targets resolved).
    fn declare(
        &self,
        parameters: &ParameterSets,
        faults: &FaultSchedule,
        options: &BuildOptions,
    ) -> Result<(ModelBuilder, Vec<DeclaredChain>), EmaError> {
        let mut m = ModelBuilder::new();
        let mut cx = ChainContext {
            parameters,
            faults,
            chains: Vec::new(),
        };
        (self.declaration)(&mut m, &mut cx)?;
        if let Some(drive_efficiency) = options.meters {
            for chain in &cx.chains {
                let meter = crate::energy::ChainMeter::new(&chain.handle, drive_efficiency)?;
                m.within(&chain.scope, |m| m.add("", meter, ()))?;
            }
        }
        Ok((m, cx.chains))
    }

    /// The faults with every chain fault that names no target moved to the model's only
    /// chain; refused when the model has several chains, or none, or a target is no chain.
    fn resolve_faults(
        &self,
        parameters: &ParameterSets,
        faults: &FaultSchedule,
        options: &BuildOptions,
    ) -> Result<FaultSchedule, EmaError> {
        if faults.is_empty() {
            return Ok(faults.clone());
        }
        let (_, chains) = self.declare(parameters, &FaultSchedule::none(), options)?;
        let scopes: Vec<&str> = chains.iter().map(|c| c.scope.as_str()).collect();
        let listed = || {
            scopes
                .iter()
                .map(|s| {
                    if s.is_empty() {
                        "one at the top level (a fault without a prefix)"
                    } else {
                        s
                    }
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let untargeted = faults
            .faults()
            .iter()
            .any(|f| f.target.is_none() && f.kind.acts_on_a_chain());
        let resolved = match scopes.as_slice() {
            [only] => faults.with_default_target(only),
            _ if untargeted => {
                let fault = faults
                    .faults()
                    .iter()
                    .find(|f| f.target.is_none() && f.kind.acts_on_a_chain())
                    .map(|f| f.label())
                    .unwrap_or_default();
                return Err(EmaError::InvalidOption {
                    name: "fault target".into(),
                    value: fault.clone(),
                    allowed: if scopes.is_empty() {
                        "a model with a drive chain: this one has none".into()
                    } else {
                        format!(
                            "a fault with the chain it acts on in front (`{}.{fault}`): the \
                             model has the chains {}",
                            scopes[0],
                            listed()
                        )
                    },
                });
            }
            _ => faults.clone(),
        };
        for fault in resolved.faults() {
            let target = fault.target.as_deref().unwrap_or("");
            if fault.kind.acts_on_a_chain() && !scopes.contains(&target) {
                return Err(EmaError::InvalidOption {
                    name: "fault target".into(),
                    value: fault.label(),
                    allowed: format!(
                        "a drive chain of the model: {}{}",
                        listed(),
                        crate::error::nearest(target, scopes.iter().copied())
                            .map(|s| format!(" (did you mean `{s}`?)"))
                            .unwrap_or_default()
                    ),
                });
            }
        }
        Ok(resolved)
    }

    /// Builds the model for a run with `options` (see the module documentation).
    ///
    /// # Errors
    /// A parameter out of range (its key scoped); a declaration error; a fault whose target
    /// is not a chain of the model (or, without a target, a model of several chains); a gust
    /// on an external force the model does not have.
    pub fn build(&self, options: &BuildOptions) -> Result<DeclaredModel, EmaError> {
        let mut parameters = self.parameters.clone();
        if options.thermal {
            for set in parameters.iter_mut() {
                set.thermal.enabled = true;
            }
        }
        // Each part validates the parameters it reads (a parameter error names the set's
        // scope): a set's sections no part reads are not the model's.
        let faults = self.resolve_faults(&parameters, &options.faults, options)?;
        let (m, chains) = self.declare(&parameters, &faults, options)?;
        let mut model = m.build()?;
        for fault in faults.faults() {
            if let FaultKind::Gust(_) = fault.kind {
                let name = match &fault.target {
                    Some(target) => format!("{target}.external_force"),
                    None => "external_force".to_owned(),
                };
                if !matches!(model.quantity(&name), Ok(Quantity::Input(_))) {
                    return Err(EmaError::InvalidOption {
                        name: "fault target".into(),
                        value: fault.label(),
                        allowed: format!(
                            "a gust on an external-force input of the model: it has no input \
                             `{name}`"
                        ),
                    });
                }
            }
        }
        if options.energy_audit {
            model = model.with_energy_audit()?;
        }
        Ok(DeclaredModel {
            model,
            chains,
            faults,
            parameters,
        })
    }

    /// Refuses a key that no part of the model reads: the model built with the key's value
    /// changed is the same model (`prsm.clearance` on a pair, whose chains read
    /// `left.prsm.clearance` and `right.prsm.clearance`).
    ///
    /// # Errors
    /// An unknown or non-numeric key; [`EmaError::InvalidOption`] for a key that changes
    /// nothing, naming the keys of that name that do.
    pub fn check_key_acts(&self, key: &str) -> Result<(), EmaError> {
        let value = self.parameters.number(key)?;
        let nudged = if value == 0.0 {
            1e-9
        } else {
            value * (1.0 + 1e-6)
        };
        let mut changed = self.parameters.clone();
        if changed.set_number(key, nudged).is_err() {
            // A value next to this one is out of range: the key is read by its validation at
            // least, and the range speaks for itself.
            return Ok(());
        }
        let options = BuildOptions::default();
        let before = format!("{:?}", self.build(&options)?.model);
        let after = format!("{:?}", self.with_parameters(changed).build(&options)?.model);
        if before != after {
            return Ok(());
        }
        let local = self
            .parameters
            .split_key(key)
            .map(|(_, l)| l)
            .unwrap_or(key);
        let acting: Vec<String> = self
            .parameters
            .scopes()
            .filter(|s| !s.is_empty())
            .map(|s| format!("{s}.{local}"))
            .filter(|k| k != key)
            .collect();
        Err(EmaError::InvalidOption {
            name: "parameter".into(),
            value: key.to_owned(),
            allowed: if acting.is_empty() {
                format!(
                    "a key that a part of the model `{}` reads: `{key}` changes nothing in it",
                    self.name
                )
            } else {
                format!(
                    "a key that a part of the model `{}` reads: `{key}` changes nothing in it; \
                     the chains' keys are {}",
                    self.name,
                    acting.join(", ")
                )
            },
        })
    }
}
