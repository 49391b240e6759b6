//! One fault, its target and its onset, and its `--fault` text: `[TARGET.]KIND[=VALUE]@ONSET`,
//! or a gust's `[TARGET.]gust=FILE@ONSET`.

use super::kind::{FAULT_KINDS, FaultKind, KIND_NAMES, kind_from};
use crate::error::{EmaError, format_number};

/// Largest |bias| (m) or |drift| (m/s) of the position sensor: beyond any stroke.
const MAX_POSITION_FAULT_M: f64 = 10.0;
/// Largest |bias| of the force sensor, N: the gust files' limit.
const MAX_FORCE_FAULT_N: f64 = crate::gust::MAX_GUST_FORCE_N;

/// One fault, its target and its onset.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    /// What fails.
    pub kind: FaultKind,
    /// From when, s (≥ 0).
    pub onset: f64,
    /// The instance it acts on: a drive chain's scope (`right`); `None`, the model's only
    /// chain (for a gust: the top level's `external_force`).
    pub target: Option<String>,
}

/// `text` (`right.position_sensor.bias`) as the target and the kind's name; an unknown kind
/// gives `None`.
fn split_target(text: &str) -> Option<(Option<&str>, &'static str)> {
    let text = text.trim();
    KIND_NAMES.iter().find_map(|&kind| {
        if text == kind {
            Some((None, kind))
        } else {
            text.strip_suffix(kind)
                .and_then(|rest| rest.strip_suffix('.'))
                .filter(|target| !target.is_empty())
                .map(|target| (Some(target), kind))
        }
    })
}

impl Fault {
    /// Parses `--fault`'s `[TARGET.]KIND[=VALUE]@ONSET` (a gust's `[TARGET.]gust=FILE@ONSET`
    /// is read by [`FaultSchedule::with_options`](super::FaultSchedule::with_options), which
    /// opens the file).
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] naming the option, its value and the allowed forms.
    pub fn parse(text: &str) -> Result<Self, EmaError> {
        let bad = |reason: &str| EmaError::InvalidOption {
            name: "--fault".into(),
            value: text.into(),
            allowed: format!(
                "[TARGET.]KIND[=VALUE]@ONSET_S with KIND one of {FAULT_KINDS} ({reason})"
            ),
        };
        let (head, onset) = text.rsplit_once('@').ok_or_else(|| bad("no `@ONSET`"))?;
        let (kind_text, value) = match head.split_once('=') {
            Some((kind, value)) => (kind, Some(value)),
            None => (head, None),
        };
        let Some((target, kind)) = split_target(kind_text) else {
            return Err(bad("unknown kind"));
        };
        if kind == "gust" {
            return Err(bad(
                "a gust reads its force from a CSV file: `gust=FILE@ONSET`",
            ));
        }
        let onset: f64 = onset
            .trim()
            .parse()
            .map_err(|_| bad("the onset is not a number"))?;
        let value = match value {
            Some(value) => Some(
                value
                    .trim()
                    .parse::<f64>()
                    .map_err(|_| bad("the value is not a number"))?,
            ),
            None => None,
        };
        let fault = Self {
            kind: kind_from(kind, value).ok_or_else(|| bad("a value missing, or one too many"))?,
            onset,
            target: target.map(str::to_owned),
        };
        fault.validate()?;
        Ok(fault)
    }

    /// The fault's name with its target, as an option writes it (`right.jam`).
    pub fn label(&self) -> String {
        match &self.target {
            Some(target) => format!("{target}.{}", self.kind.name()),
            None => self.kind.name().to_owned(),
        }
    }

    /// Checks the onset, the target and the values.
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] naming the fault.
    pub fn validate(&self) -> Result<(), EmaError> {
        let bad = |what: &str, value: f64, allowed: &str| EmaError::InvalidOption {
            name: format!("fault {} {what}", self.label()),
            value: format_number(value),
            allowed: allowed.into(),
        };
        if !(self.onset.is_finite() && self.onset >= 0.0) {
            return Err(bad("onset", self.onset, "a finite time ≥ 0 s"));
        }
        if let Some(target) = &self.target
            && (target.is_empty()
                || target.split('.').any(|part| {
                    part.is_empty() || !part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                }))
        {
            return Err(EmaError::InvalidOption {
                name: format!("fault {} target", self.kind.name()),
                value: target.clone(),
                allowed: "an instance's name: letters, digits and `_`, scopes joined by `.`".into(),
            });
        }
        match self.kind {
            FaultKind::Jam { stiffness, damping } => {
                if let Some(k) = stiffness.filter(|k| !(k.is_finite() && *k > 0.0)) {
                    return Err(bad("stiffness", k, "> 0 N/m"));
                }
                if let Some(c) = damping.filter(|c| !(c.is_finite() && *c >= 0.0)) {
                    return Err(bad("damping", c, "≥ 0 N·s/m"));
                }
            }
            FaultKind::PositionBias { bias: v } => {
                if !(v.is_finite() && v != 0.0 && v.abs() <= MAX_POSITION_FAULT_M) {
                    return Err(bad(
                        "value",
                        v,
                        "non-zero (0 changes nothing) and within ±10 m (beyond any stroke)",
                    ));
                }
            }
            FaultKind::PositionDrift { rate: v } => {
                if !(v.is_finite() && v != 0.0 && v.abs() <= MAX_POSITION_FAULT_M) {
                    return Err(bad(
                        "value",
                        v,
                        "non-zero (0 changes nothing) and within ±10 m/s (a stroke in a second)",
                    ));
                }
            }
            FaultKind::ForceBias { bias } => {
                if !(bias.is_finite() && bias != 0.0 && bias.abs() <= MAX_FORCE_FAULT_N) {
                    return Err(bad(
                        "value",
                        bias,
                        "non-zero (0 changes nothing) and within ±1e7 N (beyond any hinge load)",
                    ));
                }
            }
            FaultKind::CurrentDerating { factor } | FaultKind::VoltageSag { factor } => {
                if !(factor > 0.0 && factor < 1.0) {
                    return Err(bad(
                        "value",
                        factor,
                        "a fraction of the limit in (0, 1) (1 changes nothing)",
                    ));
                }
            }
            FaultKind::PhaseLoss
            | FaultKind::PositionFrozen
            | FaultKind::ForceFrozen
            | FaultKind::Gust(_) => {}
        }
        Ok(())
    }

    /// Whether it is active at `time` (from its onset on).
    #[inline]
    pub fn active(&self, time: f64) -> bool {
        time >= self.onset
    }
}

/// A gust option: its target, file and onset.
pub(super) type GustOption<'t> = (Option<&'t str>, &'t str, f64);

/// `[TARGET.]gust=FILE@ONSET` as (TARGET, FILE, ONSET); `None` for any other kind.
pub(super) fn parse_gust_option(text: &str) -> Result<Option<GustOption<'_>>, EmaError> {
    let Some((kind, rest)) = text.split_once('=') else {
        return Ok(None);
    };
    let Some((target, "gust")) = split_target(kind) else {
        return Ok(None);
    };
    let bad = |reason: &str| EmaError::InvalidOption {
        name: "--fault".into(),
        value: text.into(),
        allowed: format!("[TARGET.]gust=FILE@ONSET_S, FILE a CSV `time_s,force_n` ({reason})"),
    };
    let (path, onset) = rest.rsplit_once('@').ok_or_else(|| bad("no `@ONSET`"))?;
    let onset: f64 = onset
        .trim()
        .parse()
        .map_err(|_| bad("the onset is not a number"))?;
    if path.trim().is_empty() {
        return Err(bad("no file"));
    }
    Ok(Some((target, path.trim(), onset)))
}
