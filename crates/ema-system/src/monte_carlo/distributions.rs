//! How one parameter is drawn: a normal (optionally truncated) or a uniform distribution, and
//! its specification as written in a tolerance file or a Python dict.

use crate::error::{EmaError, format_number};
use serde::Deserialize;

/// Draws of one truncated normal tried before the sample fails: a truncation that keeps
/// less than about 0.5 % of the distribution is almost certainly a typing error.
pub const MAX_TRUNCATION_ATTEMPTS: u64 = 1000;

/// How one parameter is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Normal with `mean` and standard deviation `sigma` (SI), optionally truncated to
    /// `[lower, upper]` (by rejection).
    Normal {
        /// Mean, SI.
        mean: f64,
        /// Standard deviation, SI, > 0.
        sigma: f64,
        /// Truncation bounds, SI, `lower < upper`.
        truncation: Option<(f64, f64)>,
    },
    /// Uniform on `[lower, upper)`, SI.
    Uniform {
        /// Lower bound, SI.
        lower: f64,
        /// Upper bound, SI, > lower.
        upper: f64,
    },
}

/// One tolerance as written in a TOML table or a Python dict: `distribution = "normal"` with
/// `sigma` or `relative_sigma`, an optional `mean` (default: the parameter's nominal value)
/// and an optional `truncate = [lower, upper]`; or `distribution = "uniform"` with `lower` and
/// `upper`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistributionSpec {
    /// `normal` or `uniform`.
    pub distribution: String,
    /// Mean of a normal, SI (default: the nominal value).
    pub mean: Option<f64>,
    /// Standard deviation of a normal, SI.
    pub sigma: Option<f64>,
    /// Standard deviation of a normal as a fraction of its mean.
    pub relative_sigma: Option<f64>,
    /// Truncation bounds of a normal, SI.
    pub truncate: Option<[f64; 2]>,
    /// Lower bound of a uniform, SI.
    pub lower: Option<f64>,
    /// Upper bound of a uniform, SI.
    pub upper: Option<f64>,
}

pub(super) fn invalid(key: &str, what: &str, value: String, allowed: &str) -> EmaError {
    EmaError::InvalidOption {
        name: format!("tolerance of {key}: {what}"),
        value,
        allowed: allowed.to_owned(),
    }
}

fn finite(key: &str, what: &str, value: f64) -> Result<f64, EmaError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(
            key,
            what,
            format_number(value),
            "a finite number (SI)",
        ))
    }
}

impl DistributionSpec {
    /// The distribution this specification describes for `key`, whose nominal value is
    /// `nominal`; errors name the key, the field, its value and the allowed range.
    pub fn resolve(&self, key: &str, nominal: f64) -> Result<Distribution, EmaError> {
        let refuse = |field: &str, present: bool| -> Result<(), EmaError> {
            if present {
                Err(invalid(
                    key,
                    field,
                    "given".into(),
                    &format!("absent for a {} distribution", self.distribution),
                ))
            } else {
                Ok(())
            }
        };
        match self.distribution.as_str() {
            "normal" => {
                refuse("lower", self.lower.is_some())?;
                refuse("upper", self.upper.is_some())?;
                let mean = finite(key, "mean", self.mean.unwrap_or(nominal))?;
                let sigma = match (self.sigma, self.relative_sigma) {
                    (Some(sigma), None) => sigma,
                    (None, Some(relative)) => {
                        if !(relative > 0.0 && relative.is_finite()) {
                            return Err(invalid(
                                key,
                                "relative_sigma",
                                format_number(relative),
                                "finite and > 0",
                            ));
                        }
                        relative * mean.abs()
                    }
                    (Some(_), Some(_)) => {
                        return Err(invalid(
                            key,
                            "sigma",
                            "given with relative_sigma".into(),
                            "one of sigma and relative_sigma",
                        ));
                    }
                    (None, None) => {
                        return Err(invalid(
                            key,
                            "sigma",
                            "missing".into(),
                            "sigma (SI) or relative_sigma for a normal distribution",
                        ));
                    }
                };
                if !(sigma > 0.0 && sigma.is_finite()) {
                    return Err(invalid(
                        key,
                        "sigma",
                        format_number(sigma),
                        "finite and > 0 (SI)",
                    ));
                }
                let truncation = match self.truncate {
                    Some([lower, upper]) => {
                        finite(key, "truncate lower bound", lower)?;
                        finite(key, "truncate upper bound", upper)?;
                        if lower >= upper {
                            return Err(invalid(
                                key,
                                "truncate",
                                format!("[{}, {}]", format_number(lower), format_number(upper)),
                                "[lower, upper] with lower < upper",
                            ));
                        }
                        Some((lower, upper))
                    }
                    None => None,
                };
                Ok(Distribution::Normal {
                    mean,
                    sigma,
                    truncation,
                })
            }
            "uniform" => {
                for (field, present) in [
                    ("mean", self.mean.is_some()),
                    ("sigma", self.sigma.is_some()),
                    ("relative_sigma", self.relative_sigma.is_some()),
                    ("truncate", self.truncate.is_some()),
                ] {
                    refuse(field, present)?;
                }
                let bound = |field: &str, value: Option<f64>| match value {
                    Some(v) => finite(key, field, v),
                    None => Err(invalid(
                        key,
                        field,
                        "missing".into(),
                        "lower and upper (SI) for a uniform distribution",
                    )),
                };
                let lower = bound("lower", self.lower)?;
                let upper = bound("upper", self.upper)?;
                if lower >= upper {
                    return Err(invalid(
                        key,
                        "upper",
                        format_number(upper),
                        &format!("> lower = {}", format_number(lower)),
                    ));
                }
                Ok(Distribution::Uniform { lower, upper })
            }
            other => Err(invalid(
                key,
                "distribution",
                other.to_owned(),
                "normal | uniform",
            )),
        }
    }
}
