//! Writing results: time series as CSV, and files that appear whole or not at all.

use crate::error::EmaError;
use crate::scenario::TraceSink;
use ema_solver::model::Model;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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
///   refused rather than replaced. A symbolic link to a regular file is followed: its target
///   is written and the link is kept. A dangling link is refused: what it names may be
///   anything by the time it is written, and creating files through links is how a
///   mistyped link or a planted one destroys a file elsewhere.
/// * [`RunInputs::create`] refuses, in addition, a destination that is one of the run's
///   inputs; every command writes through it.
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
fn temporary_name(name: &str, process: u32, attempt: u32) -> String {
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

/// Writes `contents` to `destination` atomically, for a caller with no inputs to protect.
pub fn write_atomically(destination: &Path, contents: &[u8]) -> Result<(), EmaError> {
    RunInputs::new().write(destination, contents)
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

    #[cfg(unix)]
    #[test]
    fn a_link_to_a_file_is_kept_and_a_dangling_one_refused() {
        let dir = scratch("dangling");
        let link = dir.join("link.csv");
        std::os::unix::fs::symlink("target.csv", &link).unwrap();
        let err = write_atomically(&link, b"through the link").unwrap_err();
        assert!(err.to_string().contains("dangling link"), "{err}");
        assert!(std::fs::symlink_metadata(dir.join("target.csv")).is_err());
        std::fs::write(dir.join("target.csv"), "old").unwrap();
        write_atomically(&link, b"through the link").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("target.csv")).unwrap(),
            "through the link"
        );
        // A chain of links ends at the same file.
        let outer = dir.join("outer.csv");
        std::os::unix::fs::symlink("link.csv", &outer).unwrap();
        write_atomically(&outer, b"twice").unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("target.csv")).unwrap(),
            "twice"
        );
        // A loop is refused, not followed for ever.
        std::os::unix::fs::symlink("loop_b", dir.join("loop_a")).unwrap();
        std::os::unix::fs::symlink("loop_a", dir.join("loop_b")).unwrap();
        let err = AtomicFile::create(&dir.join("loop_a")).err().unwrap();
        assert!(err.to_string().contains("symbolic links"), "{err}");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_fifos_are_refused_and_the_temporary_is_unique() {
        let dir = scratch("special");
        let err = write_atomically(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let err = write_atomically(&fifo, b"x").unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
        // A file of the name another writer would use for its temporary is left alone.
        let bystander = dir.join("ema.fmu.part");
        std::fs::write(&bystander, "unrelated").unwrap();
        write_atomically(&dir.join("ema.fmu"), b"archive").unwrap();
        assert_eq!(std::fs::read_to_string(&bystander).unwrap(), "unrelated");
        let file = AtomicFile::create(&dir.join("out.csv")).unwrap();
        assert_eq!(
            leftovers(&dir).len(),
            1,
            "the temporary is in the target's directory"
        );
        drop(file);
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_temporary_name_fits_whenever_the_destination_does() {
        for length in [1, 200, 240, 254, 255] {
            let name = "é".repeat(length / 2) + &"x".repeat(length % 2);
            assert_eq!(name.len(), length);
            let temporary = temporary_name(&name, u32::MAX, 100);
            assert!(temporary.len() <= MAX_FILE_NAME_BYTES, "{length}");
            assert!(temporary.starts_with('.') && temporary.ends_with(".tmp"));
        }
        let dir = scratch("long");
        let path = dir.join("y".repeat(254));
        write_atomically(&path, b"long name").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "long name");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_that_is_an_input_is_refused() {
        let dir = scratch("input");
        let input = dir.join("p.toml");
        std::fs::write(&input, "[prsm]\n").unwrap();
        let inputs = [("parameter file", input.as_path())];
        let err = refuse_overwriting_inputs(&input, &inputs).unwrap_err();
        assert!(err.to_string().contains("parameter file"), "{err}");
        // The same file by another spelling, a hard link and a symbolic link.
        let spelled = dir.join(".").join("p.toml");
        assert!(refuse_overwriting_inputs(&spelled, &inputs).is_err());
        std::fs::hard_link(&input, dir.join("hard.toml")).unwrap();
        assert!(refuse_overwriting_inputs(&dir.join("hard.toml"), &inputs).is_err());
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("p.toml", dir.join("soft.toml")).unwrap();
            assert!(refuse_overwriting_inputs(&dir.join("soft.toml"), &inputs).is_err());
        }
        // Another file, or one that does not exist yet, is fine.
        std::fs::write(dir.join("other.csv"), "x").unwrap();
        refuse_overwriting_inputs(&dir.join("other.csv"), &inputs).unwrap();
        refuse_overwriting_inputs(&dir.join("new.csv"), &inputs).unwrap();
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "[prsm]\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
