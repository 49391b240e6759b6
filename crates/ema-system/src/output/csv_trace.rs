//! A CSV time series of a run, streamed sample by sample.

use crate::error::EmaError;
use crate::scenario::TraceSink;
use ema_solver::model::Model;
use std::io::Write;

/// A CSV time series: `time`, every state, every input and every signal of the model by name
/// (SI units), the header written when the run begins ([`TraceSink::begin`]).
///
/// It streams: each sample is written as it comes, so memory stays constant whatever the
/// length of the run. The first write error is kept and returned by [`CsvTrace::finish`].
pub struct CsvTrace<W: Write> {
    writer: csv::Writer<W>,
    error: Option<csv::Error>,
    row: Vec<String>,
}

impl<W: Write> CsvTrace<W> {
    /// A trace writing to `sink`; the header follows from the model the run begins with.
    pub fn new(sink: W) -> Result<Self, EmaError> {
        Ok(Self {
            writer: csv::Writer::from_writer(sink),
            error: None,
            row: Vec::new(),
        })
    }

    /// Flushes and returns the inner writer, or the first error met.
    pub fn finish(mut self) -> Result<W, EmaError> {
        if let Some(error) = self.error.take() {
            return Err(error.into());
        }
        self.writer.flush().map_err(|source| EmaError::Io {
            path: "CSV output".into(),
            source,
        })?;
        self.writer.into_inner().map_err(|e| EmaError::Io {
            path: "CSV output".into(),
            source: std::io::Error::other(e.to_string()),
        })
    }
}

impl<W: Write> TraceSink for CsvTrace<W> {
    fn begin(&mut self, model: &Model) {
        let header: Vec<&str> = std::iter::once("time")
            .chain(model.state_names().iter().map(String::as_str))
            .chain(model.input_names().iter().map(String::as_str))
            .chain(model.signal_names().iter().map(String::as_str))
            .collect();
        if let Err(e) = self.writer.write_record(&header) {
            self.error = Some(e);
        }
        self.row = Vec::with_capacity(header.len());
    }

    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]) {
        if self.error.is_some() {
            return;
        }
        self.row.clear();
        self.row.push(format!("{time:.6}"));
        self.row.extend(
            state
                .iter()
                .chain(inputs)
                .chain(signals)
                .map(|v| format!("{v:e}")),
        );
        if let Err(e) = self.writer.write_record(&self.row) {
            self.error = Some(e);
        }
    }
}
