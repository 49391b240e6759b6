//! A parameter set with a part's or a set's section settings applied, each error located at
//! the setting that caused it: what a `[sets.NAME]` table and a block's sections share.

use super::document::{Place, Source};
use super::parts::Setting;
use crate::error::EmaError;
use crate::parameters::EmaParameters;

/// `start` with `settings`, names and types checked setting by setting and the ranges once at
/// the end, each error at its setting (else at `place`) with its key in `scope`.
pub(super) fn apply_settings(
    source: &Source<'_>,
    place: &Place,
    settings: &[Setting],
    scope: &str,
    start: EmaParameters,
) -> Result<EmaParameters, EmaError> {
    let mut parameters = start;
    for setting in settings {
        parameters = parameters
            .overlay_setting(&setting.setting)
            .map_err(|e| source.at(&setting.place, e.scoped(scope)))?;
    }
    parameters.validate().map_err(|error| {
        let at = match error.root() {
            EmaError::Parameter(p) => settings
                .iter()
                .find(|s| s.key == p.key)
                .map(|s| s.place.clone()),
            _ => None,
        };
        source.at(&at.unwrap_or_else(|| place.clone()), error.scoped(scope))
    })?;
    Ok(parameters)
}
