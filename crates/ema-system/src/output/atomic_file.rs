//! A file that appears whole or not at all: written under a temporary name beside its
//! destination, renamed over it when complete, and removed if the run stops first.

use crate::error::EmaError;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A file written under a temporary name beside its destination and renamed over it only when
/// complete: an interrupted run never leaves a truncated file, and an existing file is replaced
/// only by a whole one.
///
/// * The destination's directory must exist: it is not created (a mistyped directory is more
///   likely than a wanted new one), and the refusal comes before any work is done.
/// * A destination that exists and is not a regular file (a directory, a device, a FIFO) is
///   refused rather than replaced. A symbolic link to a regular file is followed: its target
///   is written and the link is kept. A dangling link is refused: what it names may be
///   anything by the time it is written, and creating files through links is how a
///   mistyped link or a planted one destroys a file elsewhere.
/// * [`RunInputs::create`](super::RunInputs::create) refuses, in addition, a destination that is
///   one of the run's inputs; every command writes through it.
/// * The temporary file, `.NAME.PID.N.tmp` in the same directory (NAME shortened when the
///   whole would exceed [`MAX_FILE_NAME_BYTES`]), is removed when the `AtomicFile` is
///   dropped without [`AtomicFile::commit`] (an error, a panic that unwinds), or by
///   [`remove_pending_temporaries`], which a signal handler calls. Only a process killed
///   outright (SIGKILL) can leave it behind; the destination is untouched even then.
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
        // Follow symbolic links to the file they name, so that the links survive.
        let linked =
            std::fs::symlink_metadata(destination).is_ok_and(|m| m.file_type().is_symlink());
        let destination = resolve_links(destination)?;
        if linked && std::fs::symlink_metadata(&destination).is_err() {
            return Err(fail(
                std::io::ErrorKind::NotFound,
                format!(
                    "is a symbolic link to {}, which does not exist: refusing to create a file \
                     through a dangling link (remove the link, or point it at a file)",
                    crate::error::shown(&destination.display().to_string())
                ),
            ));
        }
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
        let shown_parent = crate::error::shown(&parent.display().to_string());
        match std::fs::metadata(&parent) {
            Ok(metadata) if metadata.is_dir() => {}
            Ok(_) => {
                return Err(fail(
                    std::io::ErrorKind::NotADirectory,
                    format!("{shown_parent} is not a directory"),
                ));
            }
            Err(_) => {
                return Err(fail(
                    std::io::ErrorKind::NotFound,
                    format!(
                        "directory {shown_parent} does not exist (it is not created: create it \
                         first)"
                    ),
                ));
            }
        }
        let mut attempt = 0u32;
        let (temporary, file) = loop {
            let temporary = parent.join(temporary_name(&name, std::process::id(), attempt));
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
                        format!("cannot create a file in {shown_parent}: {e}"),
                    ));
                }
            }
        };
        register_temporary(&temporary, &destination);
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
                unregister_temporary(&self.temporary);
                return Err(io(e));
            }
        }
        let renamed = std::fs::rename(&self.temporary, &self.destination);
        if renamed.is_err() {
            let _ = std::fs::remove_file(&self.temporary);
        }
        unregister_temporary(&self.temporary);
        renamed.map_err(io)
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

impl Seek for AtomicFile {
    fn seek(&mut self, position: SeekFrom) -> std::io::Result<u64> {
        match self.writer.as_mut() {
            Some(w) => w.seek(position),
            None => Err(std::io::Error::other("file already committed")),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.temporary);
            unregister_temporary(&self.temporary);
        }
    }
}

/// Longest file name, bytes, on the file systems `ema` writes to (ext4, XFS, Btrfs, tmpfs,
/// APFS and NTFS all stop at 255).
pub const MAX_FILE_NAME_BYTES: usize = 255;

/// `.NAME.PID.N.tmp`, with `NAME` shortened (at a character boundary) so that the whole stays
/// within [`MAX_FILE_NAME_BYTES`] whenever the destination's own name does.
pub(super) fn temporary_name(name: &str, process: u32, attempt: u32) -> String {
    let suffix = format!(".{process}.{attempt}.tmp");
    let room = MAX_FILE_NAME_BYTES.saturating_sub(1 + suffix.len());
    let mut end = name.len().min(room);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    format!(".{}{suffix}", name.get(..end).unwrap_or(""))
}

/// Most symbolic links followed from an output path, as the kernel's own limit (ELOOP).
const MAX_LINK_HOPS: usize = 40;

/// `path` with every symbolic link in its last component followed, dangling or not: the file
/// that writing through the link would reach.
fn resolve_links(path: &Path) -> Result<PathBuf, EmaError> {
    let mut current = path.to_path_buf();
    for _ in 0..MAX_LINK_HOPS {
        match std::fs::symlink_metadata(&current) {
            Ok(metadata) if metadata.file_type().is_symlink() => {
                let target = std::fs::read_link(&current).map_err(|source| EmaError::Io {
                    path: path.display().to_string(),
                    source,
                })?;
                current = match current.parent() {
                    Some(parent) if target.is_relative() => parent.join(target),
                    _ => target,
                };
            }
            _ => return Ok(current),
        }
    }
    Err(EmaError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(format!(
            "more than {MAX_LINK_HOPS} symbolic links in a chain: a loop?"
        )),
    })
}

/// Temporary files of this process not yet committed or removed: what a signal handler must
/// delete before the process exits ([`remove_pending_temporaries`]).
static PENDING_TEMPORARIES: Mutex<Vec<(PathBuf, PathBuf)>> = Mutex::new(Vec::new());

/// The pending temporary files, each with its destination.
fn pending() -> std::sync::MutexGuard<'static, Vec<(PathBuf, PathBuf)>> {
    // A panic while the list was held leaves it intact: a poisoned lock is still usable.
    PENDING_TEMPORARIES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn register_temporary(path: &Path, destination: &Path) {
    pending().push((path.to_path_buf(), destination.to_path_buf()));
}

fn unregister_temporary(path: &Path) {
    pending().retain(|(p, _)| p != path);
}

/// Removes every temporary file of an [`AtomicFile`] not yet committed or dropped. A program
/// that exits on a signal (SIGINT, SIGTERM, SIGHUP) calls it first, since no destructor runs
/// then; the destinations are untouched. Returns the destinations that were not written, so
/// that the program can say so.
pub fn remove_pending_temporaries() -> Vec<PathBuf> {
    pending()
        .drain(..)
        .map(|(temporary, destination)| {
            let _ = std::fs::remove_file(temporary);
            destination
        })
        .collect()
}
