//! The calibration study's runs over its trace, plain and with the sensitivities of its four
//! keys, for `benches/calibration.rs` and the `sensitivity_cost` example.

use ema_system::EmaError;
use ema_system::calibration::Trace;
use ema_system::calibration::inputs::TraceInputs;
use ema_system::calibration::simulation::{TraceModel, TraceRun};
use ema_system::calibration::study::{STUDY_KEYS, StudyTrace, study_request};
use ema_system::scenario::SimulationOptions;

/// The reference at the defaults driven by the study's trace: a plain model and one seeded
/// with the four keys, integrated as the fit integrates them.
#[derive(Debug, Clone)]
pub struct StudyRuns {
    plain: TraceModel,
    seeded: TraceModel,
    options: SimulationOptions,
}

impl StudyRuns {
    /// The two models of `study`.
    ///
    /// # Errors
    /// A trace the model cannot be driven by (none for the study's).
    pub fn new(study: &StudyTrace) -> Result<Self, EmaError> {
        let model = study.defaults.model()?;
        let roles = study.trace.columns_for(&model, &[])?;
        let inputs = TraceInputs::new(&model, &study.trace, &roles)?;
        let channels: Vec<_> = roles.channels.iter().map(|&(_, q)| q).collect();
        let scales = STUDY_KEYS
            .iter()
            .map(|k| Ok(((*k).to_owned(), study.defaults.parameters().number(k)?)))
            .collect::<Result<Vec<_>, EmaError>>()?;
        let seeded = TraceModel::new(&study.defaults, inputs, &channels, &scales)?;
        Ok(Self {
            plain: seeded.plain(),
            seeded,
            options: study_request()?.simulation,
        })
    }

    /// A run without sensitivities.
    ///
    /// # Errors
    /// The solver's failure.
    pub fn plain(&self, trace: &Trace) -> Result<TraceRun, EmaError> {
        self.plain.run(trace, &self.options)
    }

    /// A run with the four keys' sensitivities.
    ///
    /// # Errors
    /// The solver's failure.
    pub fn with_sensitivities(&self, trace: &Trace) -> Result<TraceRun, EmaError> {
        self.seeded.run(trace, &self.options)
    }
}
