//! A run's faults: what fails, where, from when, as `[[fault]]` tables of the parameter file or
//! `--fault` options (`jam@0.5`, `right.jam@0.5`, `left.position_sensor.bias=1e-4@1`).
//!
//! A fault names the instance it acts on: a drive chain's scope (`right`), or nothing, which
//! means the model's only chain (a model of several chains refuses a fault without a target,
//! listing them). The model resolves each fault to the chain it targets when it is built, and
//! the chain declares the fault's parts and inputs there; a fault whose target the model does
//! not have is refused then, never silently inert.
//!
//! A fault does not make the model time-dependent: its activation (0 before its onset, 1 from
//! it on; for an offset, `bias + rate·(t − onset)`) is an input the driver sets from time, and
//! its onset is a breakpoint of the solver, so the first sample at or after the onset already
//! shows it. The parts of a fault are declared only when the run has that fault: a run without
//! faults is the spec's model, bit for bit.
//!
//! Two faults carry more than a number. A gust (`gust=FILE@ONSET`, or `kind = "gust"` with
//! `file = "…"` in a table) is a force profile ([`crate::gust`]) on the target's
//! external-force input (`external_force`, or `{target}.external_force`). A frozen force sensor
//! (`force_sensor.frozen@ONSET`) holds the reading the driver samples at the onset
//! ([`crate::mission`]): the rate of the transmission force involves the rod's and the
//! surface's accelerations, so unlike the position reading it cannot be tracked by a hold
//! state from inside the chain, and the run is split at the onset instead.

use crate::error::{EmaError, format_number};
use crate::gust::Gust;
use std::path::Path;

pub use crate::parameter_layout::FAULT_TABLE;

/// The faults a run may hold, with the names of the parameter file and of `--fault`.
pub const FAULT_KINDS: &str = "jam | winding.phase_loss | position_sensor.bias | \
                               position_sensor.drift | position_sensor.frozen | \
                               force_sensor.bias | force_sensor.frozen | \
                               current_limit.derating | bus_voltage.sag | gust=FILE";

/// Every kind's name, for parsing a target off the front of a fault.
const KIND_NAMES: [&str; 10] = [
    "jam",
    "winding.phase_loss",
    "position_sensor.bias",
    "position_sensor.drift",
    "position_sensor.frozen",
    "force_sensor.bias",
    "force_sensor.frozen",
    "current_limit.derating",
    "bus_voltage.sag",
    "gust",
];

/// What fails.
#[derive(Debug, Clone, PartialEq)]
pub enum FaultKind {
    /// The screw jams: the nut is held where it was by a stiff stop (`ema_prsm::jam`);
    /// `None` takes the thread contact's stiffness (N/m) and damping (N·s/m).
    Jam {
        /// Stop stiffness, N/m.
        stiffness: Option<f64>,
        /// Stop damping, N·s/m.
        damping: Option<f64>,
    },
    /// One of the motor's three phases is lost (`ema_motor::thermal`: Kt, Ke, R × 2/3).
    PhaseLoss,
    /// The position sensor reads `bias` (m) too much.
    PositionBias {
        /// m.
        bias: f64,
    },
    /// The position sensor's reading drifts at `rate` (m/s) from the onset.
    PositionDrift {
        /// m/s.
        rate: f64,
    },
    /// The position sensor freezes at its last value.
    PositionFrozen,
    /// The force sensor (force feedback) reads `bias` (N) too much.
    ForceBias {
        /// N.
        bias: f64,
    },
    /// The force sensor freezes at its reading at the onset.
    ForceFrozen,
    /// A gust: a force profile on the target's external-force input.
    Gust(Gust),
    /// The drive's current limit drops to `factor` (in (0, 1]) of `controller.current_limit`.
    CurrentDerating {
        /// Fraction of the limit.
        factor: f64,
    },
    /// The DC bus sags: the voltage limit drops to `factor` (in (0, 1]) of
    /// `controller.voltage_limit`.
    VoltageSag {
        /// Fraction of the limit.
        factor: f64,
    },
}

impl FaultKind {
    /// The name of the parameter file and of `--fault`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Jam { .. } => "jam",
            Self::PhaseLoss => "winding.phase_loss",
            Self::PositionBias { .. } => "position_sensor.bias",
            Self::PositionDrift { .. } => "position_sensor.drift",
            Self::PositionFrozen => "position_sensor.frozen",
            Self::ForceBias { .. } => "force_sensor.bias",
            Self::ForceFrozen => "force_sensor.frozen",
            Self::Gust(_) => "gust",
            Self::CurrentDerating { .. } => "current_limit.derating",
            Self::VoltageSag { .. } => "bus_voltage.sag",
        }
    }

    /// Whether it acts on a drive chain (every kind but the gust, which loads a surface).
    pub fn acts_on_a_chain(&self) -> bool {
        !matches!(self, Self::Gust(_))
    }
}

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
    /// is read by [`FaultSchedule::with_options`], which opens the file).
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
type GustOption<'t> = (Option<&'t str>, &'t str, f64);

/// `[TARGET.]gust=FILE@ONSET` as (TARGET, FILE, ONSET); `None` for any other kind.
fn parse_gust_option(text: &str) -> Result<Option<GustOption<'_>>, EmaError> {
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

fn kind_from(kind: &str, value: Option<f64>) -> Option<FaultKind> {
    Some(match (kind, value) {
        ("jam", None) => FaultKind::Jam {
            stiffness: None,
            damping: None,
        },
        ("winding.phase_loss", None) => FaultKind::PhaseLoss,
        ("position_sensor.bias", Some(bias)) => FaultKind::PositionBias { bias },
        ("position_sensor.drift", Some(rate)) => FaultKind::PositionDrift { rate },
        ("position_sensor.frozen", None) => FaultKind::PositionFrozen,
        ("force_sensor.bias", Some(bias)) => FaultKind::ForceBias { bias },
        ("force_sensor.frozen", None) => FaultKind::ForceFrozen,
        ("current_limit.derating", Some(factor)) => FaultKind::CurrentDerating { factor },
        ("bus_voltage.sag", Some(factor)) => FaultKind::VoltageSag { factor },
        _ => return None,
    })
}

/// The faults of one run (at one target, at most one of each kind; a bias and a drift may be
/// combined).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FaultSchedule {
    faults: Vec<Fault>,
}

impl FaultSchedule {
    /// No fault.
    pub fn none() -> Self {
        Self::default()
    }

    /// The faults `faults`, checked.
    ///
    /// # Errors
    /// A fault out of range, or a kind given twice at one target.
    pub fn new(faults: Vec<Fault>) -> Result<Self, EmaError> {
        for (i, fault) in faults.iter().enumerate() {
            fault.validate()?;
            if faults[..i]
                .iter()
                .any(|f| f.kind.name() == fault.kind.name() && f.target == fault.target)
            {
                return Err(EmaError::InvalidOption {
                    name: "fault".into(),
                    value: fault.label(),
                    allowed: "each kind at most once per target and run".into(),
                });
            }
        }
        Ok(Self { faults })
    }

    /// These faults and the gust `gust` on `target` (`None`: the top level's external force)
    /// from `onset` (s).
    ///
    /// # Errors
    /// A bad onset, or a gust already there.
    pub fn with_gust(&self, gust: Gust, onset: f64) -> Result<Self, EmaError> {
        self.with_gust_on(None, gust, onset)
    }

    /// [`FaultSchedule::with_gust`] on the external force of `target`.
    ///
    /// # Errors
    /// As [`FaultSchedule::with_gust`].
    pub fn with_gust_on(
        &self,
        target: Option<&str>,
        gust: Gust,
        onset: f64,
    ) -> Result<Self, EmaError> {
        let mut faults = self.faults.clone();
        faults.push(Fault {
            kind: FaultKind::Gust(gust),
            onset,
            target: target.map(str::to_owned),
        });
        Self::new(faults)
    }

    /// These faults and those of `--fault` options `texts` (`[TARGET.]KIND[=VALUE]@ONSET`, and
    /// `[TARGET.]gust=FILE@ONSET` with FILE relative to the working directory).
    ///
    /// # Errors
    /// As [`Fault::parse`], [`Gust::from_path`] and [`FaultSchedule::new`].
    pub fn with_options<T: AsRef<str>>(&self, texts: &[T]) -> Result<Self, EmaError> {
        let mut faults = self.faults.clone();
        for text in texts {
            let text = text.as_ref();
            match parse_gust_option(text)? {
                Some((target, path, onset)) => faults.push(Fault {
                    kind: FaultKind::Gust(Gust::from_path(Path::new(path))?),
                    onset,
                    target: target.map(str::to_owned),
                }),
                None => faults.push(Fault::parse(text)?),
            }
        }
        Self::new(faults)
    }

    /// The `[[fault]]` tables of a parameter file (`kind`, `onset`, `target` for the instance
    /// it acts on, and `value` for a bias (m) or a drift (m/s), `stiffness` and `damping` for a
    /// jam, `file` for a gust, relative to the working directory); other sections are
    /// ignored.
    ///
    /// # Errors
    /// Malformed TOML, an unknown key or kind, a value out of range, an unusable gust file.
    pub fn from_toml_str(text: &str) -> Result<Self, EmaError> {
        Self::from_toml_str_in(text, None)
    }

    /// As [`FaultSchedule::from_toml_str`], with a gust's `file` relative to `directory`.
    fn from_toml_str_in(text: &str, directory: Option<&Path>) -> Result<Self, EmaError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| EmaError::Toml {
            message: e.to_string(),
        })?;
        let Some(entries) = table.get(FAULT_TABLE) else {
            return Ok(Self::none());
        };
        let bad = |reason: String| EmaError::Setting {
            setting: "[[fault]]".into(),
            reason,
        };
        let entries = entries
            .as_array()
            .ok_or_else(|| bad("`fault` must be an array of tables: write `[[fault]]`".into()))?;
        let mut faults = Vec::with_capacity(entries.len());
        for entry in entries {
            let entry = entry
                .as_table()
                .ok_or_else(|| bad("each `[[fault]]` is a table".into()))?;
            let number = |key: &str| -> Result<Option<f64>, EmaError> {
                match entry.get(key) {
                    None => Ok(None),
                    Some(toml::Value::Float(v)) => Ok(Some(*v)),
                    Some(toml::Value::Integer(v)) => Ok(Some(*v as f64)),
                    Some(other) => Err(bad(format!("`{key}` = {other} is not a number"))),
                }
            };
            const KEYS: [&str; 7] = [
                "kind",
                "onset",
                "target",
                "value",
                "stiffness",
                "damping",
                "file",
            ];
            for key in entry.keys() {
                if !KEYS.contains(&key.as_str()) {
                    return Err(bad(format!(
                        "unknown key `{key}` (allowed: {})",
                        KEYS.join(", ")
                    )));
                }
            }
            let kind = entry
                .get("kind")
                .and_then(toml::Value::as_str)
                .ok_or_else(|| bad(format!("`kind` missing: one of {FAULT_KINDS}")))?;
            let target = match entry.get("target") {
                None => None,
                Some(toml::Value::String(target)) => Some(target.clone()),
                Some(other) => {
                    return Err(bad(format!(
                        "`target` = {other} is not an instance's name in quotes"
                    )));
                }
            };
            let onset = number("onset")?.ok_or_else(|| bad("`onset` (s) missing".into()))?;
            if kind == "gust" {
                let file = entry
                    .get("file")
                    .and_then(toml::Value::as_str)
                    .ok_or_else(|| {
                        bad("a gust needs `file = \"FILE.csv\"` (time_s,force_n)".into())
                    })?;
                let path = match directory {
                    Some(directory) => directory.join(file),
                    None => Path::new(file).to_path_buf(),
                };
                faults.push(Fault {
                    kind: FaultKind::Gust(Gust::from_path(&path)?),
                    onset,
                    target,
                });
                continue;
            }
            if entry.contains_key("file") {
                return Err(bad(format!("`file` is for a gust, not for `{kind}`")));
            }
            let mut kind = kind_from(kind, number("value")?)
                .ok_or_else(|| bad(format!("kind `{kind}` unknown or its `value` missing")))?;
            if let FaultKind::Jam { stiffness, damping } = &mut kind {
                *stiffness = number("stiffness")?;
                *damping = number("damping")?;
            }
            faults.push(Fault {
                kind,
                onset,
                target,
            });
        }
        Self::new(faults)
    }

    /// The `[[fault]]` tables of the parameter file `path` (read as `--config` is); a gust's
    /// `file` is relative to the parameter file's directory.
    ///
    /// # Errors
    /// The file cannot be read; as [`FaultSchedule::from_toml_str`], naming the file.
    pub fn from_config_file(path: &std::path::Path) -> Result<Self, EmaError> {
        let text = crate::parameters::read_parameter_file(path)?;
        Self::from_toml_str_in(&text, path.parent()).map_err(|error| EmaError::ParameterFile {
            path: Some(path.display().to_string()),
            line: None,
            column: None,
            error: Box::new(error),
        })
    }

    /// These faults and `more` (the command line's after the file's).
    ///
    /// # Errors
    /// As [`FaultSchedule::new`].
    pub fn with(&self, more: &[Fault]) -> Result<Self, EmaError> {
        let mut faults = self.faults.clone();
        faults.extend_from_slice(more);
        Self::new(faults)
    }

    /// The faults.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// Refuses a fault whose onset is at or after `end_time` (s), the end of the run: it
    /// would change nothing, and the run's report would say it was simulated.
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] naming the fault, its onset and the run's end.
    pub fn check_onsets(&self, end_time: f64) -> Result<(), EmaError> {
        match self.faults.iter().find(|f| f.onset >= end_time) {
            Some(fault) => Err(EmaError::InvalidOption {
                name: format!("fault {} onset", fault.label()),
                value: format!("{} s", crate::error::format_distinct(fault.onset, end_time)),
                allowed: format!(
                    "before the end of the run at {} s (a later fault changes nothing)",
                    format_number(end_time)
                ),
            }),
            None => Ok(()),
        }
    }

    /// The earliest onset, s.
    pub fn first_onset(&self) -> Option<f64> {
        self.faults.iter().map(|f| f.onset).reduce(f64::min)
    }

    /// The onsets where the right-hand side jumps, sorted, without repeats: breakpoints of the
    /// solver. A gust whose force starts at zero is continuous at its onset and gives none.
    pub fn onsets(&self) -> Vec<f64> {
        let mut onsets: Vec<f64> = self
            .faults
            .iter()
            .filter(|f| !matches!(&f.kind, FaultKind::Gust(gust) if gust.initial_force() == 0.0))
            .map(|f| f.onset)
            .collect();
        onsets.sort_by(f64::total_cmp);
        onsets.dedup();
        onsets
    }

    /// The faults on `target` (`None`: those without a target), as a schedule of their own with
    /// the targets dropped: what the chain there declares.
    pub fn on_target(&self, target: Option<&str>) -> Self {
        Self {
            faults: self
                .faults
                .iter()
                .filter(|f| f.target.as_deref() == target)
                .map(|f| Fault {
                    target: None,
                    ..f.clone()
                })
                .collect(),
        }
    }

    /// The faults on the chain of scope `target` (`None`: the top level's), as
    /// [`FaultSchedule::on_target`] gives them, without the gusts (they load a surface).
    pub fn on_chain(&self, target: Option<&str>) -> Self {
        let mut on = self.on_target(target);
        on.faults.retain(|f| f.kind.acts_on_a_chain());
        on
    }

    /// The same faults with every fault on a chain that names no target moved to `target`
    /// (the model's only chain).
    pub fn with_default_target(&self, target: &str) -> Self {
        Self {
            faults: self
                .faults
                .iter()
                .map(|f| Fault {
                    target: if f.target.is_none() && f.kind.acts_on_a_chain() && !target.is_empty()
                    {
                        Some(target.to_owned())
                    } else {
                        f.target.clone()
                    },
                    ..f.clone()
                })
                .collect(),
        }
    }

    /// The fault of the kind named `name`.
    pub fn find(&self, name: &str) -> Option<&Fault> {
        self.faults.iter().find(|f| f.kind.name() == name)
    }

    /// The gust, when the schedule holds one.
    pub fn gust(&self) -> Option<(&Gust, f64)> {
        self.faults.iter().find_map(|f| match &f.kind {
            FaultKind::Gust(gust) => Some((gust, f.onset)),
            _ => None,
        })
    }

    /// The gust's force at `time`, N (zero before its onset and without a gust).
    #[inline]
    pub fn gust_force(&self, time: f64) -> f64 {
        match self.gust() {
            Some((gust, onset)) if time >= onset => gust.force_at(time - onset),
            _ => 0.0,
        }
    }

    /// The activation of the fault named `name` at `time` (0 or 1; 0 when the run has none).
    #[inline]
    pub fn activation(&self, name: &str, time: f64) -> f64 {
        match self.find(name) {
            Some(f) if f.active(time) => 1.0,
            _ => 0.0,
        }
    }

    /// The position sensor's offset at `time`, m: the bias from its onset plus the drift's
    /// `rate·(t − onset)`.
    #[inline]
    pub fn position_offset(&self, time: f64) -> f64 {
        self.faults
            .iter()
            .filter(|f| f.active(time))
            .map(|f| match f.kind {
                FaultKind::PositionBias { bias } => bias,
                FaultKind::PositionDrift { rate } => rate * (time - f.onset),
                _ => 0.0,
            })
            .sum()
    }

    /// The force sensor's offset at `time`, N.
    #[inline]
    pub fn force_offset(&self, time: f64) -> f64 {
        match self.find("force_sensor.bias") {
            Some(Fault {
                kind: FaultKind::ForceBias { bias },
                onset,
                ..
            }) if time >= *onset => *bias,
            _ => 0.0,
        }
    }

    /// The factor on the current limit at `time` (1 before a derating's onset).
    #[inline]
    pub fn current_limit_factor(&self, time: f64) -> f64 {
        match self.find("current_limit.derating") {
            Some(Fault {
                kind: FaultKind::CurrentDerating { factor },
                onset,
                ..
            }) if time >= *onset => *factor,
            _ => 1.0,
        }
    }

    /// The factor on the voltage limit at `time` (1 before a sag's onset).
    #[inline]
    pub fn voltage_limit_factor(&self, time: f64) -> f64 {
        match self.find("bus_voltage.sag") {
            Some(Fault {
                kind: FaultKind::VoltageSag { factor },
                onset,
                ..
            }) if time >= *onset => *factor,
            _ => 1.0,
        }
    }

    /// Whether the position sensor has a bias or a drift.
    pub fn has_position_offset(&self) -> bool {
        self.find("position_sensor.bias").is_some() || self.find("position_sensor.drift").is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_forms_parse() {
        let f = Fault::parse("jam@0.5").unwrap();
        assert_eq!(f.onset, 0.5);
        assert_eq!(f.kind.name(), "jam");
        let f = Fault::parse("position_sensor.bias=1e-4@1").unwrap();
        assert_eq!(f.kind, FaultKind::PositionBias { bias: 1e-4 });
        for bad in [
            "jam",
            "jam@x",
            "position_sensor.bias@1",
            "gremlin@1",
            "jam@-1",
        ] {
            let err = Fault::parse(bad).unwrap_err().to_string();
            assert!(
                err.contains("--fault") || err.contains("onset"),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn tables_parse_and_kinds_are_unique() {
        let text = "[motor]\nresistance = 1.0\n\n[[fault]]\nkind = \"jam\"\nonset = 0.5\n\
                    stiffness = 2e8\n\n[[fault]]\nkind = \"position_sensor.drift\"\n\
                    onset = 1\nvalue = 1e-3\n";
        let s = FaultSchedule::from_toml_str(text).unwrap();
        assert_eq!(s.faults().len(), 2);
        assert_eq!(
            s.faults()[0].kind,
            FaultKind::Jam {
                stiffness: Some(2e8),
                damping: None
            }
        );
        assert_eq!(s.onsets(), [0.5, 1.0]);
        assert!((s.position_offset(3.0) - 2e-3).abs() < 1e-15);
        assert_eq!(s.position_offset(0.99), 0.0);
        assert!(s.with(&[Fault::parse("jam@1").unwrap()]).is_err());
        let err = FaultSchedule::from_toml_str("[[fault]]\nkind = \"jam\"\nonset = 1\nk = 2\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown key `k`"), "{err}");
    }

    #[test]
    fn gusts_come_from_files_in_options_and_tables() {
        let dir = std::env::temp_dir().join(format!("ema-gust-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ramp = dir.join("ramp.csv");
        std::fs::write(&ramp, "time_s,force_n\n0,0\n0.1,1000\n0.2,0\n").unwrap();
        std::fs::write(dir.join("step.csv"), "time_s,force_n\n0,500\n1,500\n").unwrap();
        let option = format!("gust={}@0.5", ramp.display());
        let s = FaultSchedule::none()
            .with_options(&[option.as_str(), "jam@1"])
            .unwrap();
        assert_eq!(s.gust_force(0.49), 0.0);
        assert!((s.gust_force(0.55) - 500.0).abs() < 1e-9);
        assert_eq!(s.gust_force(3.0), 0.0);
        // The ramp starts at zero: no jump, so only the jam's onset is a breakpoint.
        assert_eq!(s.onsets(), [1.0]);
        assert_eq!(s.first_onset(), Some(0.5));
        assert!(
            s.with_options(&[option.as_str()]).is_err(),
            "one gust per run"
        );

        // In a table, the file is relative to the parameter file's directory.
        let config = dir.join("faults.toml");
        std::fs::write(
            &config,
            "[[fault]]\nkind = \"gust\"\nfile = \"step.csv\"\nonset = 0.3\n",
        )
        .unwrap();
        let s = FaultSchedule::from_config_file(&config).unwrap();
        assert_eq!(
            s.onsets(),
            [0.3],
            "a gust starting at 500 N jumps at its onset"
        );
        assert_eq!(s.gust_force(0.3), 500.0);
        assert_eq!(s.gust_force(0.3 - 1e-12), 0.0);

        let err = FaultSchedule::none()
            .with_options(&[format!("gust={}@1", dir.join("none.csv").display())])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("gust file") && err.contains("none.csv"),
            "{err}"
        );
        std::fs::write(&config, "[[fault]]\nkind = \"gust\"\nonset = 0.3\n").unwrap();
        let err = FaultSchedule::from_config_file(&config)
            .unwrap_err()
            .to_string();
        assert!(err.contains("file"), "{err}");
        for bad in ["gust@1", "gust=@1", "gust=a.csv"] {
            let err = FaultSchedule::none()
                .with_options(&[bad])
                .unwrap_err()
                .to_string();
            assert!(err.contains("gust=FILE@ONSET"), "{bad}: {err}");
        }
        assert!(Fault::parse("gust=a.csv@1").is_err());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn targets_are_read_off_the_front_of_the_kind() {
        let f = Fault::parse("right.jam@0.5").unwrap();
        assert_eq!((f.target.as_deref(), f.kind.name()), (Some("right"), "jam"));
        let f = Fault::parse("left.position_sensor.bias=1e-5@0.3").unwrap();
        assert_eq!(f.target.as_deref(), Some("left"));
        assert_eq!(f.kind, FaultKind::PositionBias { bias: 1e-5 });
        assert_eq!(f.label(), "left.position_sensor.bias");
        let f = Fault::parse("outer.inner.winding.phase_loss@1").unwrap();
        assert_eq!(f.target.as_deref(), Some("outer.inner"));
        assert_eq!(Fault::parse("jam@1").unwrap().target, None);
        for bad in ["right.gremlin@1", ".jam@1", "ri ght.jam@1", "right..jam@1"] {
            assert!(Fault::parse(bad).is_err(), "{bad}");
        }
        // One kind twice on one target is refused; on two targets it is two faults.
        let both = FaultSchedule::new(vec![
            Fault::parse("left.jam@1").unwrap(),
            Fault::parse("right.jam@2").unwrap(),
        ])
        .unwrap();
        assert_eq!(both.on_target(Some("right")).faults()[0].onset, 2.0);
        assert!(both.with(&[Fault::parse("right.jam@3").unwrap()]).is_err());
        let text = "[[fault]]\nkind = \"jam\"\ntarget = \"right\"\nonset = 0.5\n";
        let s = FaultSchedule::from_toml_str(text).unwrap();
        assert_eq!(s.faults()[0].target.as_deref(), Some("right"));
        // Untargeted faults go to the only chain; a gust stays on the top level.
        let moved = FaultSchedule::new(vec![Fault::parse("jam@1").unwrap()])
            .unwrap()
            .with_default_target("left");
        assert_eq!(moved.faults()[0].target.as_deref(), Some("left"));
    }

    #[test]
    fn activation_starts_at_the_onset_itself() {
        let s = FaultSchedule::new(vec![Fault::parse("jam@0.5").unwrap()]).unwrap();
        assert_eq!(s.activation("jam", 0.5), 1.0);
        assert_eq!(s.activation("jam", 0.5 - 1e-12), 0.0);
        assert_eq!(s.activation("winding.phase_loss", 9.0), 0.0);
    }
}
