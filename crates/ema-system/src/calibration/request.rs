//! What a fit is asked: the keys and their bounds, the channels, their weights, the starts,
//! and how the runs are integrated; parsed from the command line's spelling and checked
//! against the design before anything runs.

use crate::design::Design;
use crate::error::{EmaError, format_number};
use crate::scenario::{Method, SimulationOptions};

/// Default multiplier of a key's bounds when none are given: `[p/10, 10·p]`.
pub const DEFAULT_BOUND_FACTOR: f64 = 10.0;

/// One key to fit and its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct FitKey {
    /// The instance-scoped key (`prsm.coulomb_torque`, `right.motor.viscous_friction`).
    pub key: String,
    /// `(low, high)`, low < high; `None`: `[p/10, 10·p]` about the start `p`, each bound
    /// narrowed geometrically towards `p` into the parameter's range where it leaves it.
    pub bounds: Option<(f64, f64)>,
}

impl FitKey {
    /// Parses `KEY` or `KEY=LO:HI` (`prsm.coulomb_torque=0.01:0.2`).
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] for an empty key, bounds that are not two finite numbers,
    /// or inverted (LO ≥ HI).
    pub fn parse(text: &str) -> Result<Self, EmaError> {
        let bad = |allowed: &str| EmaError::InvalidOption {
            name: "fit".into(),
            value: text.to_owned(),
            allowed: allowed.to_owned(),
        };
        let (key, bounds) = match text.split_once('=') {
            None => (text.trim(), None),
            Some((key, range)) => {
                let Some((low, high)) = range.split_once(':') else {
                    return Err(bad(
                        "KEY or KEY=LO:HI with two numbers, e.g. `prsm.coulomb_torque=0.01:0.2`",
                    ));
                };
                let number = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
                let (Some(low), Some(high)) = (number(low), number(high)) else {
                    return Err(bad("bounds LO:HI that are two finite numbers"));
                };
                if low >= high {
                    return Err(bad(&format!(
                        "bounds with LO < HI: {} ≥ {} is inverted",
                        format_number(low),
                        format_number(high)
                    )));
                }
                (key.trim(), Some((low, high)))
            }
        };
        if key.is_empty() {
            return Err(bad(
                "a parameter key before the bounds (`prsm.coulomb_torque=0.01:0.2`)",
            ));
        }
        Ok(Self {
            key: key.to_owned(),
            bounds,
        })
    }
}

/// A channel's weight.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelWeight {
    /// The channel.
    pub channel: String,
    /// `1/σ²` in the channel's unit to the power −2.
    pub weight: f64,
}

impl ChannelWeight {
    /// Parses `NAME=W` (W finite and > 0).
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] for a missing name or a weight that is not a positive
    /// finite number.
    pub fn parse(text: &str) -> Result<Self, EmaError> {
        let bad = |allowed: &str| EmaError::InvalidOption {
            name: "weight".into(),
            value: text.to_owned(),
            allowed: allowed.to_owned(),
        };
        let Some((channel, weight)) = text.split_once('=') else {
            return Err(bad("NAME=W, a channel and its weight 1/σ² (> 0)"));
        };
        let weight: f64 = weight
            .trim()
            .parse()
            .map_err(|_| bad("a weight that is a number"))?;
        if !(weight.is_finite() && weight > 0.0) || channel.trim().is_empty() {
            return Err(bad(
                "NAME=W with a channel's name and a finite weight W > 0",
            ));
        }
        Ok(Self {
            channel: channel.trim().to_owned(),
            weight,
        })
    }
}

/// Everything a fit is asked.
#[derive(Debug, Clone, PartialEq)]
pub struct FitRequest {
    /// The keys to fit (at least one, each once).
    pub keys: Vec<FitKey>,
    /// The channels to fit (empty: every measured channel of the trace).
    pub channels: Vec<String>,
    /// Weights given (the others are estimated from the residuals).
    pub weights: Vec<ChannelWeight>,
    /// Starts: the parameter set's values, and `starts − 1` more from a Latin hypercube in
    /// the bounds (≥ 1).
    pub starts: usize,
    /// The seed of the Latin hypercube.
    pub seed: u64,
    /// How every run is integrated (TR-BDF2, which carries the sensitivities: `Auto` and
    /// `TrBdf2` only).
    pub simulation: SimulationOptions,
    /// Most Levenberg–Marquardt iterations (Jacobians) per start and weighting pass.
    pub max_iterations: usize,
}

impl FitRequest {
    /// The request to fit `keys` to every channel, one start, TR-BDF2 at rtol 1e-6, atol
    /// 1e-9 (ten times tighter than the 0.5 % noise of a good rig needs), at most 50
    /// iterations.
    pub fn new(keys: Vec<FitKey>) -> Self {
        Self {
            keys,
            channels: Vec::new(),
            weights: Vec::new(),
            starts: 1,
            seed: 0,
            simulation: SimulationOptions {
                method: Method::TrBdf2,
                relative_tolerance: 1e-6,
                absolute_tolerance: 1e-9,
                ..SimulationOptions::default()
            },
            max_iterations: 50,
        }
    }
}

/// A key checked against the design: its start and bounds.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CheckedKey {
    pub(crate) key: String,
    pub(crate) start: f64,
    pub(crate) low: f64,
    pub(crate) high: f64,
}

impl CheckedKey {
    /// The scale of its sensitivities: the start's magnitude, or 1 at zero.
    pub(crate) fn scale(&self) -> f64 {
        if self.start == 0.0 {
            1.0
        } else {
            self.start.abs()
        }
    }
}

/// The keys of `request` checked against `design`: known and numeric, each once, bounds
/// that hold the start and that the parameter's range admits.
///
/// # Errors
/// The first key refused, naming the key, its value and what is allowed.
pub(crate) fn check_keys(
    design: &Design,
    request: &FitRequest,
) -> Result<Vec<CheckedKey>, EmaError> {
    if request.keys.is_empty() {
        return Err(EmaError::InvalidOption {
            name: "fit".into(),
            value: "(none)".into(),
            allowed: "at least one --fit KEY[=LO:HI]".into(),
        });
    }
    if request.starts == 0 {
        return Err(EmaError::InvalidOption {
            name: "starts".into(),
            value: "0".into(),
            allowed: "at least 1".into(),
        });
    }
    if !matches!(request.simulation.method, Method::Auto | Method::TrBdf2) {
        return Err(EmaError::InvalidOption {
            name: "method".into(),
            value: request.simulation.method.to_string(),
            allowed: "auto or trbdf2: a fit integrates the sensitivities with TR-BDF2, the \
                      method that carries them"
                .into(),
        });
    }
    let mut checked: Vec<CheckedKey> = Vec::new();
    for FitKey { key, bounds } in &request.keys {
        if checked.iter().any(|c| &c.key == key) {
            return Err(EmaError::InvalidOption {
                name: "fit".into(),
                value: key.clone(),
                allowed: "each key once".into(),
            });
        }
        let start = design.parameters().number(key)?;
        let (low, high) = match *bounds {
            Some(bounds) => bounds,
            None if start > 0.0 => (start / DEFAULT_BOUND_FACTOR, start * DEFAULT_BOUND_FACTOR),
            None if start < 0.0 => (start * DEFAULT_BOUND_FACTOR, start / DEFAULT_BOUND_FACTOR),
            None => {
                return Err(EmaError::InvalidOption {
                    name: "fit".into(),
                    value: format!("{key} (starting at 0)"),
                    allowed: format!("bounds for a key that starts at zero: `{key}=LO:HI`"),
                });
            }
        };
        if !(low <= start && start <= high) {
            return Err(EmaError::InvalidOption {
                name: "fit".into(),
                value: format!("{key}={}:{}", format_number(low), format_number(high)),
                allowed: format!(
                    "bounds that hold the start {} = {} (from the parameter set)",
                    key,
                    format_number(start)
                ),
            });
        }
        // Default bounds are narrowed towards the start, geometrically, into the range the
        // parameter admits (`prsm.load_friction_c` may not fall below |d|).
        let (low, high) = if bounds.is_none() {
            let admitted = |value: f64| design.parameters().clone().set_number(key, value).is_ok();
            let narrowed = |mut bound: f64| {
                for _ in 0..40 {
                    if admitted(bound) {
                        break;
                    }
                    bound = if start == 0.0 {
                        0.5 * bound
                    } else {
                        (bound * start).sqrt()
                    };
                }
                bound
            };
            (narrowed(low), narrowed(high))
        } else {
            (low, high)
        };
        // Both bounds must be values the parameter admits: a trial there is built.
        for bound in [low, high] {
            let mut sets = design.parameters().clone();
            sets.set_number(key, bound)
                .map_err(|e| EmaError::InvalidOption {
                    name: "fit".into(),
                    value: format!("{key}={}:{}", format_number(low), format_number(high)),
                    allowed: format!("bounds inside the parameter's range ({e})"),
                })?;
        }
        checked.push(CheckedKey {
            key: key.clone(),
            start,
            low,
            high,
        });
    }
    Ok(checked)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_weights_parse_or_say_why_not() {
        assert_eq!(
            FitKey::parse("prsm.coulomb_torque=0.01:0.2").unwrap(),
            FitKey {
                key: "prsm.coulomb_torque".into(),
                bounds: Some((0.01, 0.2))
            }
        );
        assert_eq!(
            FitKey::parse("motor.viscous_friction").unwrap().bounds,
            None
        );
        for (text, expected) in [
            ("k=2:1", "inverted"),
            ("k=1:1", "inverted"),
            ("k=a:1", "two finite numbers"),
            ("k=1", "KEY=LO:HI"),
            ("=1:2", "a parameter key"),
            ("k=nan:1", "finite"),
        ] {
            let message = FitKey::parse(text).unwrap_err().to_string();
            assert!(message.contains(expected), "{text}: {message}");
        }
        assert_eq!(ChannelWeight::parse("motor_current=4").unwrap().weight, 4.0);
        for text in [
            "motor_current",
            "motor_current=0",
            "motor_current=-1",
            "=1",
            "x=inf",
        ] {
            assert!(ChannelWeight::parse(text).is_err(), "{text}");
        }
    }

    #[test]
    fn keys_are_checked_against_the_design() {
        let design = Design::reference(&crate::EmaParameters::default());
        let check = |keys: &[&str]| {
            let keys = keys.iter().map(|k| FitKey::parse(k).unwrap()).collect();
            check_keys(&design, &FitRequest::new(keys))
        };
        let ok = check(&["prsm.coulomb_torque", "motor.viscous_friction=1e-3:1e-1"]).unwrap();
        assert_eq!(ok[0].low * 100.0, ok[0].high);
        for (keys, expected) in [
            (
                &["prsm.coulomb_torqe"][..],
                "did you mean `prsm.coulomb_torque`",
            ),
            (&["controller.position_sensor"][..], "not a number"),
            (&["prsm.coulomb_torque=0.1:0.2"][..], "hold the start"),
            (
                &["prsm.coulomb_torque=-1:0.2"][..],
                "inside the parameter's range",
            ),
            (
                &["prsm.coulomb_torque", "prsm.coulomb_torque"][..],
                "each key once",
            ),
        ] {
            let message = check(keys).unwrap_err().to_string();
            assert!(message.contains(expected), "{keys:?}: {message}");
        }
        assert!(check(&[]).is_err());
    }
}
