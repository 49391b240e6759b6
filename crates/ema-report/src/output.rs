//! Writing files so that a reader never sees a half-written one.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::ReportError;

/// Writes `bytes` to `path` atomically: the bytes go to a temporary file beside `path`, which
/// is flushed to disk and then renamed over `path`. A crash or an error leaves either the old
/// file or the new one, never a truncated mix; on error the temporary file is removed.
///
/// Missing parent directories are created.
///
/// # Errors
/// [`ReportError::Io`] naming the file and the step that failed.
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let tmp = temporary_sibling(path, "tmp")?;
    let result = write_and_sync(&tmp, bytes).and_then(|()| rename_into_place(&tmp, path));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

fn write_and_sync(tmp: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let mut file = fs::File::create(tmp).map_err(|e| ReportError::io("create", tmp, e))?;
    file.write_all(bytes)
        .map_err(|e| ReportError::io("write", tmp, e))?;
    file.sync_all().map_err(|e| ReportError::io("sync", tmp, e))
}

/// Renames a finished temporary file over its destination.
pub(crate) fn rename_into_place(tmp: &Path, path: &Path) -> Result<(), ReportError> {
    fs::rename(tmp, path).map_err(|e| ReportError::io("rename into place", path, e))
}

/// A fresh temporary path in the same directory as `path` (so that the final rename stays on
/// one file system), ending in `.{extension}`; creates the directory if needed.
pub(crate) fn temporary_sibling(path: &Path, extension: &str) -> Result<PathBuf, ReportError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let file_name = path.file_name().ok_or_else(|| {
        ReportError::io(
            "write",
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
        )
    })?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&parent).map_err(|e| ReportError::io("create directory", &parent, e))?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = format!(
        ".{}.{}-{}.{}",
        file_name.to_string_lossy(),
        std::process::id(),
        n,
        extension
    );
    Ok(parent.join(name))
}
