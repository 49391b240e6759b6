//! The modes of a model as `ema modes --json` prints them.

use crate::analysis::ModelModes;
use ema_solver::linear::{ModalAnalysis, Mode, RealPole};
use serde::Serialize;

/// An eigenvalue `re + i·im`, 1/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eigenvalue {
    /// Real part, 1/s (positive: the motion grows).
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
}

/// One value for each eigen-analysis of [`ModelModes`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerAnalysis<T> {
    /// Of the structure (rotors clamped, controllers frozen).
    pub structural: T,
    /// Of the whole closed loop.
    pub closed_loop: T,
}

impl<T> PerAnalysis<T> {
    fn of(modes: &ModelModes, f: impl Fn(&ModalAnalysis) -> T) -> Self {
        Self {
            structural: f(&modes.structural),
            closed_loop: f(&modes.closed_loop),
        }
    }
}

/// Both eigen-analyses of a model: the oscillatory modes (each with its participation), the
/// real poles, the series formula of a single chain, whether each analysis is stable, and the
/// eigenvalues that grow.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModesSummary {
    /// The structure's modes, by increasing natural frequency.
    pub structural: Vec<Mode>,
    /// The closed loop's modes, by increasing natural frequency.
    pub closed_loop: Vec<Mode>,
    /// The real poles of each analysis, slowest first.
    pub real_poles: PerAnalysis<Vec<RealPole>>,
    /// The series formula `√(Keq/m)/2π` of a single chain on its own surface, Hz (`None`
    /// for a model of several chains or a surface of its own).
    pub series_formula_hz: Option<f64>,
    /// Whether the structure has no growing eigenvalue.
    pub structural_stable: bool,
    /// Whether the closed loop has no growing eigenvalue.
    pub closed_loop_stable: bool,
    /// The growing eigenvalues of each analysis (a mode by its `Im λ > 0` member), fastest
    /// growth first.
    pub unstable_poles: PerAnalysis<Vec<Eigenvalue>>,
}

impl ModesSummary {
    /// The summary of `modes`, with the declared model's series formula.
    pub fn new(modes: &ModelModes, series_formula_hz: Option<f64>) -> Self {
        Self {
            structural: modes.structural.modes.clone(),
            closed_loop: modes.closed_loop.modes.clone(),
            real_poles: PerAnalysis::of(modes, |a| a.real_poles.clone()),
            series_formula_hz,
            structural_stable: modes.structural.is_stable(),
            closed_loop_stable: modes.closed_loop.is_stable(),
            unstable_poles: PerAnalysis::of(modes, |a| {
                a.unstable_eigenvalues()
                    .iter()
                    .map(|l| Eigenvalue { re: l.re, im: l.im })
                    .collect()
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::{BuildOptions, Design, EmaParameters};

    #[test]
    fn the_reference_modes_serialise_each_mode_with_its_participation_by_part() {
        let declared = Design::reference(&EmaParameters::default())
            .build(&BuildOptions::default())
            .unwrap();
        let modes = crate::analysis::modes(&declared.model, &Default::default()).unwrap();
        let summary = ModesSummary::new(&modes, declared.series_formula_hz());
        assert!(summary.structural_stable && summary.closed_loop_stable);
        let json = serde_json::to_value(&summary).unwrap();
        let first = &json["closed_loop"][0];
        let mut fields: Vec<&str> = first
            .as_object()
            .unwrap()
            .keys()
            .map(|k| k.as_str())
            .collect();
        fields.sort_unstable();
        assert_eq!(
            fields,
            [
                "damped_freq_hz",
                "damping_ratio",
                "freq_hz",
                "participation"
            ]
        );
        // Every part's share, kinetic and strain alike, under the part's name.
        let mode = &modes.closed_loop.modes[0];
        for (part, share) in &mode.participation {
            assert_eq!(
                first["participation"][part].as_f64(),
                Some(*share),
                "{part}"
            );
        }
        assert_eq!(json["unstable_poles"]["closed_loop"], serde_json::json!([]));
        assert_eq!(
            json["real_poles"]["structural"].as_array().unwrap().len(),
            modes.structural.real_poles.len()
        );
    }
}
