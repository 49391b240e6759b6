//! Writing results: time series as CSV, and files that appear whole or not at all.

use crate::error::EmaError;
use crate::scenario::TraceSink;
use ema_solver::model::Model;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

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

/// A file written under a temporary name beside its destination and renamed over it only when
/// complete: an interrupted run never leaves a truncated file, and an existing file is replaced
/// only by a whole one.
///
/// * The destination's directory must exist: it is not created (a mistyped directory is more
///   likely than a wanted new one), and the refusal comes before any work is done.
/// * A destination that exists and is not a regular file (a directory, a device, a FIFO) is
///   refused rather than replaced. A symbolic link is followed: its target is replaced.
/// * The temporary file, `.NAME.PID.N.tmp` in the same directory, is removed when the
///   `AtomicFile` is dropped without [`AtomicFile::commit`] (an error, a panic that unwinds).
///   Only a process killed outright (SIGKILL, or SIGINT, which is not caught) can leave it
///   behind; the destination is untouched even then.
pub struct AtomicFile {
    destination: PathBuf,
    temporary: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the temporary file next to `destination`, after checking that the destination
    /// can be written: its directory exists and it is not a directory or special file.
    pub fn create(destination: &Path) -> Result<Self, EmaError> {
        let shown = destination.display().to_string();
        let fail = |kind: std::io::ErrorKind, message: String| EmaError::Io {
            path: shown.clone(),
            source: std::io::Error::new(kind, message),
        };
        // Follow a symbolic link to the file it names, so that the link survives.
        let destination = match std::fs::canonicalize(destination) {
            Ok(target) if destination.is_symlink() => target,
            _ => destination.to_path_buf(),
        };
        if let Ok(metadata) = std::fs::metadata(&destination) {
            if metadata.is_dir() {
                return Err(fail(
                    std::io::ErrorKind::IsADirectory,
                    "is a directory: give a file name".to_owned(),
                ));
            }
            if !metadata.is_file() {
                return Err(fail(
                    std::io::ErrorKind::InvalidInput,
                    "exists and is not a regular file: refusing to replace it".to_owned(),
                ));
            }
        }
        let Some(name) = destination
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
        else {
            return Err(fail(
                std::io::ErrorKind::InvalidInput,
                "does not name a file".to_owned(),
            ));
        };
        let parent = match destination.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        match std::fs::metadata(&parent) {
            Ok(metadata) if metadata.is_dir() => {}
            Ok(_) => {
                return Err(fail(
                    std::io::ErrorKind::NotADirectory,
                    format!("{} is not a directory", parent.display()),
                ));
            }
            Err(_) => {
                return Err(fail(
                    std::io::ErrorKind::NotFound,
                    format!(
                        "directory {} does not exist (it is not created: create it first)",
                        parent.display()
                    ),
                ));
            }
        }
        let mut attempt = 0u32;
        let (temporary, file) = loop {
            let temporary = parent.join(format!(".{name}.{}.{attempt}.tmp", std::process::id()));
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temporary)
            {
                Ok(file) => break (temporary, file),
                // A stale file of an earlier process with the same id: try the next name.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => {
                    attempt += 1;
                }
                Err(e) => {
                    return Err(fail(
                        e.kind(),
                        format!("cannot create a file in {}: {e}", parent.display()),
                    ));
                }
            }
        };
        Ok(Self {
            destination,
            temporary,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// Where the file will appear on [`AtomicFile::commit`].
    pub fn destination(&self) -> &Path {
        &self.destination
    }

    /// Flushes, syncs and renames the temporary file over the destination. On failure the
    /// temporary file is removed and the destination left as it was.
    pub fn commit(mut self) -> Result<(), EmaError> {
        let destination = self.destination.display().to_string();
        let io = |source| EmaError::Io {
            path: destination.clone(),
            source,
        };
        if let Some(writer) = self.writer.take() {
            let result = writer
                .into_inner()
                .map_err(|e| e.into_error())
                .and_then(|file| file.sync_all());
            if let Err(e) = result {
                let _ = std::fs::remove_file(&self.temporary);
                return Err(io(e));
            }
        }
        if let Err(e) = std::fs::rename(&self.temporary, &self.destination) {
            let _ = std::fs::remove_file(&self.temporary);
            return Err(io(e));
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ema-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn a_dropped_file_leaves_the_old_one_and_no_temporary() {
        let dir = scratch("drop");
        let path = dir.join("out.csv");
        std::fs::write(&path, "old").unwrap();
        let mut file = AtomicFile::create(&path).unwrap();
        file.write_all(b"half a file").unwrap();
        assert_eq!(leftovers(&dir).len(), 1);
        drop(file);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert!(leftovers(&dir).is_empty());
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unusable_destinations_are_refused_before_anything_is_written() {
        let dir = scratch("refuse");
        let err = AtomicFile::create(&dir).err().unwrap();
        assert!(err.to_string().contains("is a directory"), "{err}");
        let err = AtomicFile::create(&dir.join("missing/out.csv"))
            .err()
            .unwrap();
        assert!(err.to_string().contains("does not exist"), "{err}");
        let file = dir.join("plain");
        std::fs::write(&file, "x").unwrap();
        let err = AtomicFile::create(&file.join("out.csv")).err().unwrap();
        assert!(err.to_string().contains("is not a directory"), "{err}");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_stale_temporary_name_is_skipped() {
        let dir = scratch("stale");
        let path = dir.join("out.csv");
        let stale = dir.join(format!(".out.csv.{}.0.tmp", std::process::id()));
        std::fs::write(&stale, "stale").unwrap();
        write_atomically(&path, b"whole").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "whole");
        assert_eq!(std::fs::read_to_string(&stale).unwrap(), "stale");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
