//! The files a run reads, and the refusal to write an output over one of them.

use super::atomic_file::AtomicFile;
use crate::error::EmaError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The files a run reads, each with what it is ("parameter file", "gust file"): no output of
/// the run may be written over one of them. Every command writes through
/// [`RunInputs::create`] or [`RunInputs::write`], which refuse such an output before anything
/// is written, then write atomically ([`AtomicFile`]).
#[derive(Debug, Clone, Default)]
pub struct RunInputs {
    files: Vec<(String, PathBuf)>,
}

impl RunInputs {
    /// No inputs yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `path`, described as `what`.
    pub fn add(&mut self, what: &str, path: &Path) -> &mut Self {
        self.files.push((what.to_owned(), path.to_path_buf()));
        self
    }

    /// The inputs, as (description, path).
    pub fn files(&self) -> impl Iterator<Item = (&str, &Path)> {
        self.files.iter().map(|(w, p)| (w.as_str(), p.as_path()))
    }

    /// Refuses `destination` when it is one of the inputs: the same file by canonical path
    /// or by device and inode (a symbolic or hard link, another spelling).
    pub fn check(&self, destination: &Path) -> Result<(), EmaError> {
        let Ok(output) = std::fs::metadata(destination) else {
            // Nothing there yet (or a dangling link): it cannot be an input that was read.
            return Ok(());
        };
        let output_path = std::fs::canonicalize(destination).ok();
        for (what, input) in &self.files {
            let Ok(input_metadata) = std::fs::metadata(input) else {
                continue;
            };
            let same_path =
                output_path.is_some() && std::fs::canonicalize(input).ok() == output_path;
            if same_path || same_file(&output, &input_metadata) {
                return Err(EmaError::Io {
                    path: destination.display().to_string(),
                    source: std::io::Error::new(
                        std::io::ErrorKind::AlreadyExists,
                        format!(
                            "is the {what} {} of this run: refusing to overwrite an input \
                             (give another output name)",
                            crate::error::shown(&input.display().to_string())
                        ),
                    ),
                });
            }
        }
        Ok(())
    }

    /// [`AtomicFile::create`] for `destination`, after [`RunInputs::check`].
    pub fn create(&self, destination: &Path) -> Result<AtomicFile, EmaError> {
        self.check(destination)?;
        AtomicFile::create(destination)
    }

    /// Writes `contents` to `destination` atomically, after [`RunInputs::check`].
    pub fn write(&self, destination: &Path, contents: &[u8]) -> Result<(), EmaError> {
        let mut file = self.create(destination)?;
        file.write_all(contents).map_err(|source| EmaError::Io {
            path: destination.display().to_string(),
            source,
        })?;
        file.commit()
    }
}

/// Refuses `destination` when it is, or resolves to, one of `inputs` (a description such as
/// "parameter file" and the path); see [`RunInputs::check`].
pub fn refuse_overwriting_inputs(
    destination: &Path,
    inputs: &[(&str, &Path)],
) -> Result<(), EmaError> {
    let mut run = RunInputs::new();
    for (what, path) in inputs {
        run.add(what, path);
    }
    run.check(destination)
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    a.len() == b.len()
        && a.modified().ok() == b.modified().ok()
        && a.created().ok() == b.created().ok()
}

/// Writes `contents` to `destination` atomically, for a caller with no inputs to protect.
pub fn write_atomically(destination: &Path, contents: &[u8]) -> Result<(), EmaError> {
    RunInputs::new().write(destination, contents)
}
