//! The calibration study: a trace the reference makes at shifted parameters, with seeded
//! noise, and the fit of those parameters from the defaults. The report's calibration
//! section, the benchmark and the tests all run this one.

use super::fit::{FitReport, fit};
use super::request::{FitKey, FitRequest};
use super::synthetic::{SyntheticTrace, synthetic_trace};
use super::trace::Trace;
use crate::design::Design;
use crate::error::EmaError;
use crate::parameters::EmaParameters;

/// The keys the study fits.
pub const STUDY_KEYS: [&str; 4] = [
    "motor.viscous_friction",
    "prsm.coulomb_torque",
    "prsm.load_friction_c",
    "structure.transmission_stiffness",
];

/// The truth, as factors of the defaults: the fit starts from the defaults, 33 %, 43 %, 38 %
/// and 43 % away from it.
pub const STUDY_TRUTH_FACTORS: [f64; 4] = [1.5, 0.7, 1.6, 0.7];

/// The study's trace and what it was made from.
#[derive(Debug, Clone)]
pub struct StudyTrace {
    /// The reference at the base parameters: where the fit starts.
    pub defaults: Design,
    /// The true values, by key.
    pub truth: Vec<(String, f64)>,
    /// The trace ([`SyntheticTrace::default`] with the seed) made at the truth.
    pub trace: Trace,
}

/// The study's trace with the noise of `seed`, about the spec's parameters.
///
/// # Errors
/// A failed run (none at the defaults).
pub fn study_trace(seed: u64) -> Result<StudyTrace, EmaError> {
    study_trace_about(&EmaParameters::default(), seed)
}

/// The study's trace with the noise of `seed`, about `base`: the fit starts at `base`, the
/// truth is `base` with the keys scaled by [`STUDY_TRUTH_FACTORS`].
///
/// # Errors
/// A truth out of a key's range; a failed run.
pub fn study_trace_about(base: &EmaParameters, seed: u64) -> Result<StudyTrace, EmaError> {
    let defaults = Design::reference(base);
    let mut sets = defaults.parameters().clone();
    let mut truth = Vec::new();
    for (key, factor) in STUDY_KEYS.iter().zip(STUDY_TRUTH_FACTORS) {
        let value = sets.number(key)? * factor;
        sets.set_number(key, value)?;
        truth.push(((*key).to_owned(), value));
    }
    let trace = synthetic_trace(
        &defaults.with_parameters(sets),
        &SyntheticTrace {
            seed,
            ..SyntheticTrace::default()
        },
    )?;
    Ok(StudyTrace {
        defaults,
        truth,
        trace,
    })
}

/// The study's request: the four keys with their default bounds, every channel.
pub fn study_request() -> Result<FitRequest, EmaError> {
    Ok(FitRequest::new(
        STUDY_KEYS
            .iter()
            .map(|k| FitKey::parse(k))
            .collect::<Result<_, _>>()?,
    ))
}

/// The study of one seed: its trace and the fit.
#[derive(Debug, Clone)]
pub struct CalibrationStudy {
    /// The noise's seed.
    pub seed: u64,
    /// The trace and the truth.
    pub trace: StudyTrace,
    /// The fit from the defaults.
    pub report: FitReport,
}

/// Makes the trace of `seed` about `base` and fits it from `base`.
///
/// # Errors
/// As [`study_trace_about`] and [`fit`].
pub fn run_calibration_study(
    base: &EmaParameters,
    seed: u64,
) -> Result<CalibrationStudy, EmaError> {
    let trace = study_trace_about(base, seed)?;
    let report = fit(&trace.defaults, &trace.trace, &study_request()?)?;
    Ok(CalibrationStudy {
        seed,
        trace,
        report,
    })
}
