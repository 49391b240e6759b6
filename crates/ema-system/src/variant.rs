//! The standard figures of any declared actuator variant: the first structural and
//! closed-loop modes with where they live, the 1 mm step, and the closed-loop bandwidth — what
//! an engineer looks at first when a topology changes.

use crate::error::EmaError;
use crate::scenario::{MetricNames, Metrics, Scenario, SimulationOptions, run_model_scenario};
use ema_solver::linear::{Mode, bandwidth_hz, modal_analysis};
use ema_solver::model::{Model, Simplifications};
use serde::Serialize;

/// The first mode of an analysis: frequency, damping, and the part with most kinetic energy.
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

impl ModeSummary {
    fn of(mode: &Mode) -> Self {
        let (part, share) = mode
            .participation
            .iter()
            .zip(&mode.participation_kinds)
            .filter(|(_, kind)| **kind == ema_solver::linear::EnergyKind::Kinetic)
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

/// The standard figures of a variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantSummary {
    /// First mode of the structure with every rotor clamped.
    pub first_structural_mode: ModeSummary,
    /// First mode of the whole linearised actuator.
    pub first_closed_loop_mode: ModeSummary,
    /// Overshoot of the 1 mm step on the metric names' surface, %.
    pub step_overshoot_percent: f64,
    /// Residual peak-to-peak over [1.5 s, 2 s], m.
    pub step_residual_p2p_m: f64,
    /// −3 dB bandwidth of the Bode pair, Hz (`None` if not reached below 100 Hz).
    pub bandwidth_hz: Option<f64>,
}

/// The figures of `model`: linearised at rest with every simplification of the model spec's
/// section 5, its step run with `inputs(x_cmd, ẋ_cmd, u)` filling the inputs, and the
/// bandwidth from the input `bode.0` to the output `bode.1`.
///
/// # Errors
/// A name the model does not have; a failed run or analysis.
pub fn summarise(
    model: &Model,
    names: &MetricNames,
    bode: (&str, &str),
    inputs: impl Fn(f64, f64, &mut [f64]),
) -> Result<VariantSummary, EmaError> {
    let rest = vec![0.0; model.state_count()];
    let at_rest_inputs = vec![0.0; model.input_count()];
    let linear = model
        .simplified(&Simplifications::ALL)
        .linearise(&rest, &at_rest_inputs, &[bode.1])?
        .model;
    let structural = linear.restrict_states(&model.structural_states())?;
    let structural = modal_analysis(&structural, &model.energy_terms(&structural))?;
    let (closed_model, _) = linear.remove_inert_states()?;
    let closed = modal_analysis(&closed_model, &model.energy_terms(&closed_model))?;
    let first = |modes: &[Mode], what: &str| {
        modes
            .first()
            .map(ModeSummary::of)
            .ok_or_else(|| EmaError::InvalidOption {
                name: what.into(),
                value: "no oscillatory mode".into(),
                allowed: "a model with at least one mass on a spring".into(),
            })
    };
    let run = run_model_scenario(
        model,
        Scenario::Step,
        names,
        &SimulationOptions::default(),
        inputs,
    )?;
    let Metrics::Step(step) = run.metrics else {
        return Err(EmaError::InvalidOption {
            name: "scenario".into(),
            value: "step".into(),
            allowed: "a run that gives step metrics".into(),
        });
    };
    let input = closed_model.input_index(bode.0)?;
    Ok(VariantSummary {
        first_structural_mode: first(&structural.modes, "structural modes")?,
        first_closed_loop_mode: first(&closed.modes, "closed-loop modes")?,
        step_overshoot_percent: step.overshoot_percent,
        step_residual_p2p_m: step.residual_p2p_m,
        bandwidth_hz: bandwidth_hz(&closed_model, input, 0, 0.01, 100.0)?,
    })
}
