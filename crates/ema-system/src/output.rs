//! Writing results: time series as CSV, and files that appear whole or not at all.

use crate::actuator::Signals;
use crate::error::EmaError;
use crate::scenario::TraceSink;
use crate::state::STATE_NAMES;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Columns after the states: the algebraic signals worth plotting (SI units).
pub const SIGNAL_COLUMNS: [&str; 7] = [
    "position_command",
    "measured_position",
    "current_demand",
    "voltage",
    "contact_force",
    "friction_torque",
    "transmission_force",
];

/// A CSV time series: `time`, every state by name, then [`SIGNAL_COLUMNS`].
///
/// It streams: each sample is written as it comes, so memory stays constant whatever the
/// length of the run. The first write error is kept and returned by [`CsvTrace::finish`].
pub struct CsvTrace<W: Write> {
    writer: csv::Writer<W>,
    error: Option<csv::Error>,
    row: Vec<String>,
}

impl<W: Write> CsvTrace<W> {
    /// A trace writing to `sink`, header first.
    pub fn new(sink: W) -> Result<Self, EmaError> {
        let mut writer = csv::Writer::from_writer(sink);
        let header: Vec<&str> = std::iter::once("time")
            .chain(STATE_NAMES.iter().copied())
            .chain(SIGNAL_COLUMNS.iter().copied())
            .collect();
        writer.write_record(&header)?;
        Ok(Self {
            writer,
            error: None,
            row: Vec::with_capacity(header.len()),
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
    fn record(&mut self, time: f64, state: &[f64], signals: &Signals) {
        if self.error.is_some() {
            return;
        }
        self.row.clear();
        self.row.push(format!("{time:.6}"));
        self.row.extend(state.iter().map(|v| format!("{v:e}")));
        for v in [
            signals.position_command,
            signals.measured_position,
            signals.current_demand,
            signals.voltage,
            signals.contact_force,
            signals.friction_torque,
            signals.transmission_force,
        ] {
            self.row.push(format!("{v:e}"));
        }
        if let Err(e) = self.writer.write_record(&self.row) {
            self.error = Some(e);
        }
    }
}

/// A file written under a temporary name beside its destination and renamed over it only when
/// complete: an interrupted run never leaves a truncated file, and an existing file is replaced
/// only by a whole one.
pub struct AtomicFile {
    destination: PathBuf,
    temporary: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the temporary file next to `destination`. The destination's directory must
    /// exist.
    pub fn create(destination: &Path) -> Result<Self, EmaError> {
        let io = |source| EmaError::Io {
            path: destination.display().to_string(),
            source,
        };
        let parent = match destination.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !parent.is_dir() {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("directory {} does not exist", parent.display()),
            )));
        }
        let name = destination
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        let temporary = parent.join(format!(".{name}.{}.tmp", std::process::id()));
        let file = File::create(&temporary).map_err(io)?;
        Ok(Self {
            destination: destination.to_path_buf(),
            temporary,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// Flushes, syncs and renames the temporary file over the destination.
    pub fn commit(mut self) -> Result<(), EmaError> {
        let io = |source| EmaError::Io {
            path: self.destination.display().to_string(),
            source,
        };
        if let Some(writer) = self.writer.take() {
            let file = writer.into_inner().map_err(|e| io(e.into_error()))?;
            file.sync_all().map_err(io)?;
        }
        std::fs::rename(&self.temporary, &self.destination).map_err(io)?;
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.writer.as_mut() {
            Some(w) => w.write(buf),
            None => Err(std::io::Error::other("file already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.writer.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// Writes `contents` to `destination` atomically.
pub fn write_atomically(destination: &Path, contents: &[u8]) -> Result<(), EmaError> {
    let mut file = AtomicFile::create(destination)?;
    file.write_all(contents).map_err(|source| EmaError::Io {
        path: destination.display().to_string(),
        source,
    })?;
    file.commit()
}
