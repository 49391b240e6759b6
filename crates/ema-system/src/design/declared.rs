//! What a build gives: the model, and each drive chain it declared with its scope, kind,
//! handles, faults and parameters.

use crate::chain::ChainHandle;
use crate::error::EmaError;
use crate::faults::FaultSchedule;
use crate::parameter_sets::ParameterSets;
use crate::parameters::EmaParameters;
use crate::scenario::MetricNames;
use ema_solver::model::{Model, ModelError, TranslationalNode};

/// A chain with a gear, or a direct drive (the motor on the screw).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainKind {
    /// Motor, gear, screw.
    Geared,
    /// Motor on the screw; the set's `gear` section is not read.
    DirectDrive,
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
