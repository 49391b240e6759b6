//! The article's series-formula estimate of the surface mode: the anchorage, transmission and
//! nut–rod stiffnesses in series against the surface mass, a check on the linear model's
//! first structural mode.

use crate::error::EmaError;
use crate::parameters::EmaParameters;

/// The article's resonance estimate `√(Keq/ms)/2π`, Hz.
pub fn series_formula_hz(parameters: &EmaParameters) -> Result<f64, EmaError> {
    let s = &parameters.structure;
    let keq = ema_structure::series_stiffness(&[
        s.anchorage_stiffness,
        s.transmission_stiffness,
        s.nut_rod_stiffness,
    ])
    .map_err(|e| EmaError::InvalidOption {
        name: "series stiffness".into(),
        value: e.to_string(),
        allowed: "positive stiffnesses".into(),
    })?;
    Ok(ema_structure::resonance_estimate_hz(keq, s.surface_mass()))
}
