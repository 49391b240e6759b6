//! A run's faults: what fails, from when, as `[[fault]]` tables of the parameter file or
//! `--fault` options (`jam@0.5`, `position_sensor.frozen@1.2`, `position_sensor.bias=1e-4@1`).
//!
//! A fault does not make the model time-dependent: its activation (0 before its onset, 1 from
//! it on; for an offset, `bias + rate·(t − onset)`) is an input the driver sets from time, and
//! its onset is a breakpoint of the solver, so the first sample at or after the onset already
//! shows it. The parts of a fault are declared only when the run has that fault: a run without
//! faults is the spec's model, bit for bit.
//!
//! Two faults carry more than a number. A gust (`gust=FILE@ONSET`, or `kind = "gust"` with
//! `file = "…"` in a table) is a force profile ([`crate::gust`]) on the external-force input. A
//! frozen force sensor (`force_sensor.frozen@ONSET`) holds the reading the driver samples at
//! the onset ([`crate::mission`]): the rate of the transmission force involves the rod's and
//! the surface's accelerations, so unlike the position reading it cannot be tracked by a hold
//! state from inside the chain, and the run is split at the onset instead.

use crate::error::{EmaError, format_number};
use crate::gust::Gust;
use std::path::Path;

/// The name of the parameter file's fault tables (`[[fault]]`).
pub const FAULT_TABLE: &str = "fault";

/// The faults a run may hold, with the names of the parameter file and of `--fault`.
pub const FAULT_KINDS: &str = "jam | winding.phase_loss | position_sensor.bias | \
                               position_sensor.drift | position_sensor.frozen | \
                               force_sensor.bias | force_sensor.frozen | \
                               current_limit.derating | bus_voltage.sag | gust=FILE";

/// What fails.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// A gust: the schedule's force profile ([`FaultSchedule::gust`]) on the surface.
    Gust,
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
            Self::Gust => "gust",
            Self::CurrentDerating { .. } => "current_limit.derating",
            Self::VoltageSag { .. } => "bus_voltage.sag",
        }
    }
}

/// Largest |bias| (m) or |drift| (m/s) of the position sensor: beyond any stroke.
const MAX_POSITION_FAULT_M: f64 = 10.0;
/// Largest |bias| of the force sensor, N: the gust files' limit.
const MAX_FORCE_FAULT_N: f64 = crate::gust::MAX_GUST_FORCE_N;

/// One fault and its onset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// What fails.
    pub kind: FaultKind,
    /// From when, s (≥ 0).
    pub onset: f64,
}

impl Fault {
    /// Parses `--fault`'s `KIND[=VALUE]@ONSET`.
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] naming the option, its value and the allowed forms.
    pub fn parse(text: &str) -> Result<Self, EmaError> {
        let bad = |reason: &str| EmaError::InvalidOption {
            name: "--fault".into(),
            value: text.into(),
            allowed: format!("KIND[=VALUE]@ONSET_S with KIND one of {FAULT_KINDS} ({reason})"),
        };
        let (head, onset) = text.rsplit_once('@').ok_or_else(|| bad("no `@ONSET`"))?;
        if head.trim().starts_with("gust") {
            return Err(bad(
                "a gust reads its force from a CSV file: `gust=FILE@ONSET`",
            ));
        }
        let onset: f64 = onset
            .trim()
            .parse()
            .map_err(|_| bad("the onset is not a number"))?;
        let (kind, value) = match head.split_once('=') {
            Some((kind, value)) => {
                let value: f64 = value
                    .trim()
                    .parse()
                    .map_err(|_| bad("the value is not a number"))?;
                (kind.trim(), Some(value))
            }
            None => (head.trim(), None),
        };
        let fault = Self {
            kind: kind_from(kind, value).ok_or_else(|| bad("unknown kind, or a value missing"))?,
            onset,
        };
        fault.validate()?;
        Ok(fault)
    }

    /// Checks the onset and the values.
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] naming the fault.
    pub fn validate(&self) -> Result<(), EmaError> {
        let bad = |what: &str, value: f64, allowed: &str| EmaError::InvalidOption {
            name: format!("fault {} {what}", self.kind.name()),
            value: format_number(value),
            allowed: allowed.into(),
        };
        if !(self.onset.is_finite() && self.onset >= 0.0) {
            return Err(bad("onset", self.onset, "a finite time ≥ 0 s"));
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
            | FaultKind::Gust => {}
        }
        Ok(())
    }

    /// Whether it is active at `time` (from its onset on).
    #[inline]
    pub fn active(&self, time: f64) -> bool {
        time >= self.onset
    }
}

/// `gust=FILE@ONSET` as (FILE, ONSET); `None` for any other kind.
fn parse_gust_option(text: &str) -> Result<Option<(&str, f64)>, EmaError> {
    let Some(rest) = text.trim().strip_prefix("gust") else {
        return Ok(None);
    };
    let bad = |reason: &str| EmaError::InvalidOption {
        name: "--fault".into(),
        value: text.into(),
        allowed: format!("gust=FILE@ONSET_S, FILE a CSV `time_s,force_n` ({reason})"),
    };
    let rest = rest
        .trim_start()
        .strip_prefix('=')
        .ok_or_else(|| bad("no `=FILE`"))?;
    let (path, onset) = rest.rsplit_once('@').ok_or_else(|| bad("no `@ONSET`"))?;
    let onset: f64 = onset
        .trim()
        .parse()
        .map_err(|_| bad("the onset is not a number"))?;
    if path.trim().is_empty() {
        return Err(bad("no file"));
    }
    Ok(Some((path.trim(), onset)))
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

/// The faults of one run (at most one of each kind, a bias and a drift may be combined).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FaultSchedule {
    faults: Vec<Fault>,
    /// The gust's force profile, exactly when `faults` holds a [`FaultKind::Gust`].
    gust: Option<Gust>,
}

impl FaultSchedule {
    /// No fault.
    pub fn none() -> Self {
        Self::default()
    }

    /// The faults `faults`, checked.
    ///
    /// # Errors
    /// A fault out of range, or a kind given twice.
    pub fn new(faults: Vec<Fault>) -> Result<Self, EmaError> {
        Self::checked(faults, None)
    }

    fn checked(faults: Vec<Fault>, gust: Option<Gust>) -> Result<Self, EmaError> {
        let gusts = faults.iter().filter(|f| f.kind == FaultKind::Gust).count();
        if gusts != usize::from(gust.is_some()) && gusts <= 1 {
            return Err(EmaError::InvalidOption {
                name: "fault gust".into(),
                value: "no force profile".into(),
                allowed: "a gust read from its file (`gust=FILE@ONSET`, `file = \"…\"`)".into(),
            });
        }
        for (i, fault) in faults.iter().enumerate() {
            fault.validate()?;
            if faults[..i]
                .iter()
                .any(|f| f.kind.name() == fault.kind.name())
            {
                return Err(EmaError::InvalidOption {
                    name: "fault".into(),
                    value: fault.kind.name().into(),
                    allowed: "each kind at most once per run".into(),
                });
            }
        }
        Ok(Self { faults, gust })
    }

    /// These faults and the gust `gust` from `onset` (s).
    ///
    /// # Errors
    /// A bad onset, or a gust already there.
    pub fn with_gust(&self, gust: Gust, onset: f64) -> Result<Self, EmaError> {
        if self.gust.is_some() {
            return Err(EmaError::InvalidOption {
                name: "fault".into(),
                value: "gust".into(),
                allowed: "each kind at most once per run".into(),
            });
        }
        let mut faults = self.faults.clone();
        faults.push(Fault {
            kind: FaultKind::Gust,
            onset,
        });
        Self::checked(faults, Some(gust))
    }

    /// These faults and those of `--fault` options `texts` (`KIND[=VALUE]@ONSET`, and
    /// `gust=FILE@ONSET` with FILE relative to the working directory).
    ///
    /// # Errors
    /// As [`Fault::parse`], [`Gust::from_path`] and [`FaultSchedule::new`].
    pub fn with_options<T: AsRef<str>>(&self, texts: &[T]) -> Result<Self, EmaError> {
        let mut schedule = self.clone();
        let mut more = Vec::new();
        for text in texts {
            let text = text.as_ref();
            match parse_gust_option(text)? {
                Some((path, onset)) => {
                    schedule = schedule.with_gust(Gust::from_path(Path::new(path))?, onset)?;
                }
                None => more.push(Fault::parse(text)?),
            }
        }
        schedule.with(&more)
    }

    /// The `[[fault]]` tables of a parameter file (`kind`, `onset`, and `value` for a bias (m)
    /// or a drift (m/s), `stiffness` and `damping` for a jam, `file` for a gust, relative to
    /// the working directory); other sections are ignored.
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
        let mut gust = None;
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
            for key in entry.keys() {
                if !["kind", "onset", "value", "stiffness", "damping", "file"]
                    .contains(&key.as_str())
                {
                    return Err(bad(format!(
                        "unknown key `{key}` (allowed: kind, onset, value, stiffness, damping, \
                         file)"
                    )));
                }
            }
            let kind = entry
                .get("kind")
                .and_then(toml::Value::as_str)
                .ok_or_else(|| bad(format!("`kind` missing: one of {FAULT_KINDS}")))?;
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
                if gust.is_some() {
                    return Err(bad("a second gust table: a run takes one gust, so the \
                                    first would be dropped (combine the two force profiles \
                                    into one file)"
                        .into()));
                }
                gust = Some((Gust::from_path(&path)?, onset));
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
            faults.push(Fault { kind, onset });
        }
        let schedule = Self::new(faults)?;
        match gust {
            Some((gust, onset)) => schedule.with_gust(gust, onset),
            None => Ok(schedule),
        }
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
        Self::checked(faults, self.gust.clone())
    }

    /// The gust's force profile, when the run has one.
    pub fn gust(&self) -> Option<&Gust> {
        self.gust.as_ref()
    }

    /// The gust's force at `time`, N (zero before its onset and without a gust).
    #[inline]
    pub fn gust_force(&self, time: f64) -> f64 {
        match (&self.gust, self.find("gust")) {
            (Some(gust), Some(fault)) if fault.active(time) => gust.force_at(time - fault.onset),
            _ => 0.0,
        }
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
                name: format!("fault {} onset", fault.kind.name()),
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
        let continuous_gust = self
            .gust
            .as_ref()
            .is_some_and(|gust| gust.initial_force() == 0.0);
        let mut onsets: Vec<f64> = self
            .faults
            .iter()
            .filter(|f| !(f.kind == FaultKind::Gust && continuous_gust))
            .map(|f| f.onset)
            .collect();
        onsets.sort_by(f64::total_cmp);
        onsets.dedup();
        onsets
    }

    /// The fault of the kind named `name`.
    pub fn find(&self, name: &str) -> Option<&Fault> {
        self.faults.iter().find(|f| f.kind.name() == name)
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
        assert!(
            FaultSchedule::new(vec![Fault {
                kind: FaultKind::Gust,
                onset: 1.0
            }])
            .is_err(),
            "a gust without its profile"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn activation_starts_at_the_onset_itself() {
        let s = FaultSchedule::new(vec![Fault::parse("jam@0.5").unwrap()]).unwrap();
        assert_eq!(s.activation("jam", 0.5), 1.0);
        assert_eq!(s.activation("jam", 0.5 - 1e-12), 0.0);
        assert_eq!(s.activation("winding.phase_loss", 9.0), 0.0);
    }
}
