//! The faults of one run: checked together, combined, filtered by target, and what they do at
//! each time (activations, offsets, limit factors, the gust's force).

use super::fault::{Fault, parse_gust_option};
use super::kind::FaultKind;
use crate::error::{EmaError, format_number};
use crate::gust::Gust;
use std::path::Path;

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
