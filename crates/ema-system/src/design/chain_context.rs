//! What a declaration declares its drive chains through: their parameter sets and faults, and
//! the record of each chain declared.

use super::declared::{ChainKind, DeclaredChain};
use crate::chain::{ChainConnections, ChainHandle, DriveChain};
use crate::faults::FaultSchedule;
use crate::parameter_sets::ParameterSets;
use crate::parameters::EmaParameters;
use ema_solver::model::{ModelBuilder, ModelError};

/// What a declaration declares its drive chains through: their parameter sets, the faults
/// addressed to them and whether the run models the winding's heating; it records each chain.
#[derive(Debug)]
pub struct ChainContext<'a> {
    pub(super) parameters: &'a ParameterSets,
    pub(super) faults: &'a FaultSchedule,
    pub(super) chains: Vec<DeclaredChain>,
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
