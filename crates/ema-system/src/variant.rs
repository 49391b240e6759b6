//! The standard figures of any design: every structural and closed-loop mode with where it
//! lives, the 1 mm step, and the closed-loop bandwidth — what an engineer looks at first when
//! a topology changes.

use crate::analysis::{self, LinearOptions};
use crate::design::Design;
use crate::error::EmaError;
use crate::evaluation::EvaluationPath;
use crate::scenario::{Metrics, Scenario, SimulationOptions, run_design_scenario};
use ema_solver::linear::{EnergyKind, Mode};
use serde::Serialize;
use std::collections::BTreeMap;

/// One mode as the reports list it: frequency, damping, and each part's share of its energy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeRow {
    /// Natural frequency, Hz.
    pub freq_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Damped frequency, Hz.
    pub damped_freq_hz: f64,
    /// Each part's share of the mode's kinetic energy (masses, rotors) and of its strain
    /// energy (springs, contacts, loads), by the part's name.
    pub participation: BTreeMap<String, f64>,
}

impl From<&Mode> for ModeRow {
    fn from(mode: &Mode) -> Self {
        Self {
            freq_hz: mode.freq_hz,
            damping_ratio: mode.damping_ratio,
            damped_freq_hz: mode.damped_freq_hz,
            participation: mode.participation.iter().cloned().collect(),
        }
    }
}

/// A mode summed up: frequency, damping, and the part with most kinetic energy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeSummary {
    /// Natural frequency, Hz.
    pub freq_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// The part holding the largest share of the mode's kinetic energy, and that share.
    pub dominant_part: String,
    /// See `dominant_part`.
    pub dominant_share: f64,
}

impl From<&Mode> for ModeSummary {
    fn from(mode: &Mode) -> Self {
        let (part, share) = mode
            .participation
            .iter()
            .zip(&mode.participation_kinds)
            .filter(|(_, kind)| **kind == EnergyKind::Kinetic)
            .map(|(p, _)| p.clone())
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or_default();
        Self {
            freq_hz: mode.freq_hz,
            damping_ratio: mode.damping_ratio,
            dominant_part: part,
            dominant_share: share,
        }
    }
}

/// The standard figures of a design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantSummary {
    /// First mode of the structure with every rotor clamped.
    pub first_structural_mode: ModeSummary,
    /// First mode of the whole linearised actuator.
    pub first_closed_loop_mode: ModeSummary,
    /// Every structural mode, lowest first.
    pub structural_modes: Vec<ModeRow>,
    /// Every closed-loop mode, lowest first.
    pub closed_loop_modes: Vec<ModeRow>,
    /// Overshoot of the 1 mm step on the first chain's surface, %.
    pub step_overshoot_percent: f64,
    /// Residual peak-to-peak over [1.5 s, 2 s], m.
    pub step_residual_p2p_m: f64,
    /// −3 dB bandwidth of the Bode pair, Hz (`None` if not reached below 100 Hz).
    pub bandwidth_hz: Option<f64>,
    /// How the step's right-hand side was evaluated.
    #[serde(serialize_with = "display")]
    pub evaluation_path: EvaluationPath,
}

fn display<S: serde::Serializer, T: std::fmt::Display>(
    value: &T,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.collect_str(value)
}

/// The figures of `design`: linearised at rest with every simplification of the model spec's
/// section 5, its 1 mm step, and the bandwidth from the input `bode.0` to the output `bode.1`.
///
/// # Errors
/// A name the model does not have; a model with no oscillatory mode; a failed run or
/// analysis.
pub fn summarise(design: &Design, bode: (&str, &str)) -> Result<VariantSummary, EmaError> {
    let model = design.model()?;
    let options = LinearOptions::default();
    let modes = analysis::modes(&model, &options)?;
    let first = |modes: &[Mode], what: &str| {
        modes
            .first()
            .map(ModeSummary::from)
            .ok_or_else(|| EmaError::InvalidOption {
                name: what.into(),
                value: "no oscillatory mode".into(),
                allowed: "a model with at least one mass on a spring".into(),
            })
    };
    let run = run_design_scenario(
        design,
        Scenario::Step,
        None,
        &SimulationOptions::default(),
        &mut crate::scenario::NoTrace,
    )?;
    let Metrics::Step(step) = run.report.metrics else {
        return Err(EmaError::InvalidOption {
            name: "scenario".into(),
            value: "step".into(),
            allowed: "a run that gives step metrics".into(),
        });
    };
    let response =
        analysis::frequency_response(&model, &options, bode.0, bode.1, &[], (0.01, 100.0))?;
    Ok(VariantSummary {
        first_structural_mode: first(&modes.structural.modes, "structural modes")?,
        first_closed_loop_mode: first(&modes.closed_loop.modes, "closed-loop modes")?,
        structural_modes: modes.structural.modes.iter().map(ModeRow::from).collect(),
        closed_loop_modes: modes.closed_loop.modes.iter().map(ModeRow::from).collect(),
        step_overshoot_percent: step.overshoot_percent,
        step_residual_p2p_m: step.residual_p2p_m,
        bandwidth_hz: response.bandwidth_hz,
        evaluation_path: run.path,
    })
}
