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

use crate::chain::{ChainConnections, ChainHandle, DriveChain};
use crate::error::EmaError;
use crate::faults::{FaultKind, FaultSchedule};
pub use crate::parameter_sets::ParameterSets;
use crate::parameters::EmaParameters;
use crate::scenario::MetricNames;
use ema_solver::model::{Model, ModelBuilder, ModelError, Quantity, Signal, TranslationalNode};
use ema_solver::ports::Force;
use ema_structure::{AerodynamicConnections, AerodynamicLoad};
use std::sync::Arc;

/// A chain with a gear, or a direct drive (the motor on the screw).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainKind {
    /// Motor, gear, screw.
    Geared,
    /// Motor on the screw; the set's `gear` section is not read.
    DirectDrive,
}

/// What a declaration declares its drive chains through: their parameter sets, the faults
/// addressed to them and whether the run models the winding's heating; it records each chain.
#[derive(Debug)]
pub struct ChainContext<'a> {
    parameters: &'a ParameterSets,
    faults: &'a FaultSchedule,
    chains: Vec<DeclaredChain>,
}

impl ChainContext<'_> {
    /// The parameter set of `scope` (`""`: the shared set).
    ///
    /// # Errors
    /// [`ModelError::UnknownName`] for a set the design does not have.
    pub fn parameters(&self, scope: &str) -> Result<&EmaParameters, ModelError> {
        self.parameters
            .get(scope)
            .map_err(|_| ModelError::UnknownName {
                name: format!("{scope} (as a parameter set)"),
                suggestion: crate::error::nearest(scope, self.parameters.scopes()),
            })
    }

    /// Declares, in `m`'s current scope, the drive chain of the parameter set `set` with the
    /// faults addressed to that scope, and records it. Declare it at the top level for the
    /// reference's names (`motor_current`), inside `m.scoped("left", …)` for `left.…`.
    ///
    /// # Errors
    /// A parameter out of range or an unknown set; a declaration error.
    pub fn drive_chain(
        &mut self,
        m: &mut ModelBuilder,
        set: &str,
        kind: ChainKind,
        connections: ChainConnections,
    ) -> Result<ChainHandle, ModelError> {
        let parameters = *self.parameters(set)?;
        let scope = m.current_scope();
        let target = (!scope.is_empty()).then_some(scope.as_str());
        let faults = self.faults.on_chain(target);
        let mut chain = DriveChain::new(&parameters).with_faults(faults.clone());
        if kind == ChainKind::DirectDrive {
            chain = chain.direct_drive();
        }
        let owns_surface = connections.surface.is_none();
        let first_part = m.part_count();
        // Its parts read their parameters from `set`: their keys are that set's.
        let handle = m
            .reading_set(set, |m| m.add("", chain, connections))
            .map_err(|e| scope_parameter_error(e, set))?;
        self.chains.push(DeclaredChain {
            parts: first_part..m.part_count(),
            owns_surface,
            scope,
            set: set.to_owned(),
            kind,
            handle,
            faults,
            parameters,
        });
        Ok(handle)
    }
}

/// A parameter error of the set `set` with its key scoped (`right.prsm.lead`).
fn scope_parameter_error(error: ModelError, set: &str) -> ModelError {
    match error {
        ModelError::Parameter(p) if !set.is_empty() && !p.key.starts_with(&format!("{set}.")) => {
            ModelError::Parameter(ema_solver::ParameterError {
                key: format!("{set}.{}", p.key),
                ..p
            })
        }
        other => other,
    }
}

/// A drive chain of a built model.
#[derive(Debug, Clone, PartialEq)]
pub struct DeclaredChain {
    /// Its scope's path (`left`; empty for a chain at the top level).
    pub scope: String,
    /// The parameter set it was declared from.
    pub set: String,
    /// Geared or direct.
    pub kind: ChainKind,
    /// Whether it declared its own surface (`structure.surface_inertia / surface_arm²`).
    pub owns_surface: bool,
    /// The declaration indices of its parts ([`Model::evaluation_positions`] finds them).
    pub parts: std::ops::Range<usize>,
    /// Its handles.
    pub handle: ChainHandle,
    /// The faults it carries (their targets dropped).
    pub faults: FaultSchedule,
    /// Its parameters, as declared (with the heating on in a mission).
    pub parameters: EmaParameters,
}

impl DeclaredChain {
    /// Its name as messages and tables show it (`left`; `chain` for the top level's).
    pub fn label(&self) -> &str {
        if self.scope.is_empty() {
            "chain"
        } else {
            &self.scope
        }
    }

    /// `local` in its scope (`left.rod_position`).
    pub fn name(&self, local: &str) -> String {
        if self.scope.is_empty() {
            local.to_owned()
        } else {
            format!("{}.{local}", self.scope)
        }
    }

    /// The quantities its metrics read: its surface's travel, its rod, motor current and
    /// speed, named as `model` names them.
    ///
    /// # Errors
    /// A handle the model does not name (not from this model).
    pub fn metric_names(&self, model: &Model) -> Result<MetricNames, EmaError> {
        let state = |node: TranslationalNode| -> Result<String, EmaError> {
            node.position_state()
                .and_then(|s| model.state_names().get(s.index()).cloned())
                .ok_or_else(|| EmaError::InvalidOption {
                    name: "metric state".into(),
                    value: self.label().to_owned(),
                    allowed: "a chain whose nodes are states of the model".into(),
                })
        };
        let named = |id: usize| model.state_names().get(id).cloned();
        let h = &self.handle;
        Ok(MetricNames {
            surface_position: state(h.surface)?,
            rod_position: state(h.rod)?,
            current: named(h.motor.current.index()).unwrap_or_default(),
            motor_speed: named(h.motor.rotor.speed_state().index()).unwrap_or_default(),
        })
    }
}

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

/// A built design: the model and what it is made of.
#[derive(Debug, Clone)]
pub struct DeclaredModel {
    /// The model.
    pub model: Model,
    /// Its drive chains, in declaration order.
    pub chains: Vec<DeclaredChain>,
    /// The faults, each with its target resolved (a chain fault without a target moved to
    /// the only chain).
    pub faults: FaultSchedule,
    /// The parameter sets it was built from (with the heating on where the run asked).
    pub parameters: ParameterSets,
}

impl DeclaredModel {
    /// The chain of scope `scope`.
    ///
    /// # Errors
    /// An unknown scope, with the nearest.
    pub fn chain(&self, scope: &str) -> Result<&DeclaredChain, EmaError> {
        self.chains
            .iter()
            .find(|c| c.scope == scope)
            .ok_or_else(|| {
                EmaError::Model(ModelError::UnknownName {
                    name: format!("{scope} (as a drive chain)"),
                    suggestion: crate::error::nearest(
                        scope,
                        self.chains.iter().map(|c| c.scope.as_str()),
                    ),
                })
            })
    }

    /// The name of the part that owns `chain`'s surface (its kinetic energy store), as the
    /// modal participation names it (`surface`, `inboard_panel`).
    pub fn surface_part(&self, chain: &DeclaredChain) -> Option<String> {
        let velocity = chain.handle.surface.velocity_state()?;
        self.model
            .energy_stores()
            .into_iter()
            .find_map(|(name, store)| match store {
                ema_solver::model::EnergyStore::Kinetic { velocity: v, .. } if v == velocity => {
                    Some(name)
                }
                _ => None,
            })
    }

    /// The article's series-formula estimate of the surface mode, `√(Keq/ms)/2π` (Hz), for a
    /// model of one chain that owns its surface; `None` otherwise (the formula is one chain's).
    pub fn series_formula_hz(&self) -> Option<f64> {
        match self.chains.as_slice() {
            [chain] if chain.owns_surface => {
                crate::series_formula::series_formula_hz(&chain.parameters).ok()
            }
            _ => None,
        }
    }

    /// The first chain (the metrics' default).
    ///
    /// # Errors
    /// A model without a drive chain.
    pub fn first_chain(&self) -> Result<&DeclaredChain, EmaError> {
        self.chains.first().ok_or_else(|| EmaError::InvalidOption {
            name: "model".into(),
            value: "no drive chain".into(),
            allowed: "a model with at least one drive chain (declared with \
                      `ChainContext::drive_chain`)"
                .into(),
        })
    }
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

/// The reference EMA's declaration (see [`crate::actuator::reference_model`]).
fn reference_declaration(m: &mut ModelBuilder, cx: &mut ChainContext<'_>) -> Result<(), EmaError> {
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
