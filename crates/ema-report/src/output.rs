//! Writing files so that a reader never sees a half-written one: every file goes through
//! `ema_system::output`'s atomic writer (a unique temporary file beside the destination,
//! renamed over it when complete; never over a device, a FIFO or a dangling link), the one
//! writer of every `ema` command.

use std::fs;
use std::path::Path;

use crate::ReportError;
use ema_system::EmaError;
use ema_system::output::{AtomicFile, write_atomically};

/// Writes `bytes` to `path` atomically: the bytes go to a temporary file beside `path`, which
/// is flushed to disk and then renamed over `path`. A crash or an error leaves either the old
/// file or the new one, never a truncated mix; on error the temporary file is removed.
///
/// Missing parent directories are created.
///
/// # Errors
/// [`ReportError::Io`] naming the file and the step that failed.
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    create_parent(path)?;
    write_atomically(path, bytes).map_err(|e| written(path, e))
}

/// Writes the file `path` through `encode`, which streams it into the atomic writer, then
/// renames it into place; on an error nothing is left behind.
pub(crate) fn write_through(
    path: &Path,
    encode: impl FnOnce(&mut AtomicFile) -> Result<(), ReportError>,
) -> Result<(), ReportError> {
    create_parent(path)?;
    let mut file = AtomicFile::create(path).map_err(|e| written(path, e))?;
    // On an error the dropped `AtomicFile` removes the temporary file.
    encode(&mut file)?;
    file.commit().map_err(|e| written(path, e))
}

/// The report's error for a failed write of `path`.
pub(crate) fn written(path: &Path, error: EmaError) -> ReportError {
    match error {
        EmaError::Io { source, .. } => ReportError::io("write", path, source),
        other => ReportError::io("write", path, std::io::Error::other(other.to_string())),
    }
}

fn create_parent(path: &Path) -> Result<(), ReportError> {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => {
            fs::create_dir_all(parent).map_err(|e| ReportError::io("create directory", parent, e))
        }
        _ => Ok(()),
    }
}
