//! Where a run's metric samples go besides the metrics: a CSV writer, a plot, a test.

use ema_solver::model::Model;

/// Receives every metric sample of a run (time, state, inputs, signals): a CSV writer, a
/// plot, a test. The names of all three come from the model, given once by
/// [`TraceSink::begin`].
pub trait TraceSink {
    /// The run's model, before the first sample (its state, input and signal names).
    fn begin(&mut self, model: &Model) {
        let _ = model;
    }

    /// One sample: `inputs` and `signals` in the order of the model's names.
    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]);

    /// Whether the sink reads the signals: computing them costs one evaluation of the
    /// right-hand side per sample. A sink that does not is given an empty slice.
    fn wants_signals(&self) -> bool {
        true
    }

    /// Whether the sink reads the samples at all (one that drops everything does not, and is
    /// not called).
    fn wants_samples(&self) -> bool {
        true
    }
}

impl<F: FnMut(f64, &[f64], &[f64], &[f64])> TraceSink for F {
    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]) {
        self(time, state, inputs, signals)
    }
}

/// A trace sink that drops everything.
pub struct NoTrace;

impl TraceSink for NoTrace {
    fn record(&mut self, _time: f64, _state: &[f64], _inputs: &[f64], _signals: &[f64]) {}

    fn wants_signals(&self) -> bool {
        false
    }

    fn wants_samples(&self) -> bool {
        false
    }
}
