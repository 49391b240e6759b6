//! The checks of a parameter's value shared by every block, and the one error type that names
//! the parameter, its value and the allowed range.

use thiserror::Error;

/// A parameter value outside its allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("parameter `{key}` = {value} is out of range: allowed {allowed}")]
pub struct ParameterError {
    /// The parameter's dotted TOML key (e.g. `structure.nut_mass`) or its name.
    pub key: String,
    /// The value given.
    pub value: f64,
    /// The allowed range, with its unit (e.g. `> 0 kg`).
    pub allowed: String,
}

impl ParameterError {
    /// A new error for `key` with `value` and the `allowed` range.
    pub fn new(key: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            value,
            allowed: allowed.into(),
        }
    }
}

/// `value` must be finite and strictly positive.
pub fn check_positive(key: &str, value: f64, unit: &str) -> Result<(), ParameterError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParameterError::new(
            key,
            value,
            format!("finite and > 0 {unit}"),
        ))
    }
}

/// `value` must be finite and not negative.
pub fn check_non_negative(key: &str, value: f64, unit: &str) -> Result<(), ParameterError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParameterError::new(
            key,
            value,
            format!("finite and >= 0 {unit}"),
        ))
    }
}

/// `value` must be finite.
pub fn check_finite(key: &str, value: f64, unit: &str) -> Result<(), ParameterError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParameterError::new(key, value, format!("finite {unit}")))
    }
}

/// `value` must lie in `[low, high]`, the range in which it is a physical quantity of its
/// kind: a value far outside (a contact stiffness of 1e308 N/m, an inertia of 1e-300 kg·m²)
/// is finite and positive, but gives modes and steps no actuator has, and numbers at the edge
/// of floating point. The bounds are printed exactly (`1e14`), so that the message can never
/// contradict itself.
pub fn check_plausible(
    key: &str,
    value: f64,
    low: f64,
    high: f64,
    unit: &str,
) -> Result<(), ParameterError> {
    if value.is_finite() && (low..=high).contains(&value) {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(ParameterError::new(
            key,
            value,
            format!(
                "from {} to {}{unit} (the physically meaningful range)",
                exact(low),
                exact(high)
            ),
        ))
    }
}

/// The shorter of `x`'s plain and exponent forms, both exact (`100`, `1e14`, `1e-6`).
pub fn exact(x: f64) -> String {
    let (plain, exponent) = (format!("{x}"), format!("{x:e}"));
    if plain.len() <= exponent.len() {
        plain
    } else {
        exponent
    }
}

/// `value` must lie in the half-open interval `(low, high]`.
pub fn check_in_left_open(
    key: &str,
    value: f64,
    low: f64,
    high: f64,
    unit: &str,
) -> Result<(), ParameterError> {
    if value.is_finite() && value > low && value <= high {
        Ok(())
    } else {
        Err(ParameterError::new(
            key,
            value,
            format!("({low}, {high}] {unit}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_rejects_zero_negative_and_non_finite() {
        assert!(check_positive("m", 1.0, "kg").is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = check_positive("structure.nut_mass", bad, "kg").unwrap_err();
            assert_eq!(err.key, "structure.nut_mass");
            assert!(err.to_string().contains("structure.nut_mass"));
            assert!(err.to_string().contains("> 0 kg"));
        }
    }

    #[test]
    fn non_negative_accepts_zero() {
        assert!(check_non_negative("b", 0.0, "m").is_ok());
        assert!(check_non_negative("b", -1e-9, "m").is_err());
        assert!(check_finite("f", f64::NEG_INFINITY, "N").is_err());
    }

    #[test]
    fn left_open_interval_bounds() {
        assert!(check_in_left_open("eta", 1.0, 0.0, 1.0, "").is_ok());
        assert!(check_in_left_open("eta", 0.0, 0.0, 1.0, "").is_err());
        assert!(check_in_left_open("eta", 1.01, 0.0, 1.0, "").is_err());
    }
}
