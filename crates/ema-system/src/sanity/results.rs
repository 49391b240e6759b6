//! Which results are not results: metrics that are not finite, and the relative error that is
//! undefined for a constant command.

use crate::error::EmaError;
use crate::scenario::Metrics;

/// Why the relative error of a profile run is undefined, when it is: its command is constant,
/// so there is no range to relate the error to (the metric is NaN).
pub fn relative_error_undefined_reason(metrics: &Metrics) -> Option<&'static str> {
    match metrics {
        Metrics::Profile(m) if m.relative_error.is_nan() && m.max_error_m.is_finite() => Some(
            "the command is constant (its range is 0 m), so there is no range to relate the \
             error to",
        ),
        _ => None,
    }
}

/// Refuses metrics that are not numbers: every reported quantity must be finite, except a
/// relative error that is undefined ([`relative_error_undefined_reason`]).
pub fn check_metrics(metrics: &Metrics) -> Result<(), EmaError> {
    let relative_error_defined = relative_error_undefined_reason(metrics).is_none();
    let quantities = crate::scenario::scenario_metrics(metrics)
        .into_iter()
        .filter(|&(quantity, _)| quantity != "relative_error" || relative_error_defined);
    for (quantity, value) in quantities {
        if let Some(value) = value
            && !value.is_finite()
        {
            return Err(EmaError::NonFiniteResult {
                quantity: quantity.to_owned(),
                value,
            });
        }
    }
    Ok(())
}
