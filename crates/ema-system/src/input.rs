//! Opening input files (parameter files, command profiles): regular files only, read within a
//! bound in time as well as in size.
//!
//! A FIFO or a terminal given as an input would block the run for ever at `open` or at the
//! first read, and a device such as `/dev/zero` never ends; they are refused by their file
//! type before anything is opened. A regular file on a stalled network mount can still be
//! slow: every read is checked against [`MAX_READ_SECONDS`].

mod csv_records;

pub(crate) use csv_records::{csv_error_reason, limited_csv_reader, next_record};

use crate::error::EmaError;
use std::io::Read;
use std::path::Path;
use std::time::{Duration, Instant};

/// Longest time spent reading one input file, s. The largest accepted input (a 64 MiB profile)
/// reads in well under a second from a local disk; thirty seconds only stops a file that is
/// not really there (a stalled mount, a file that grows as it is read).
pub const MAX_READ_SECONDS: u64 = 30;

/// What kind of file a path names, for a refusal's message.
fn kind(file_type: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if file_type.is_char_device() {
            return "a character device";
        }
        if file_type.is_block_device() {
            return "a block device";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        return "a directory";
    }
    "not a regular file"
}

/// Opens `path` for reading after checking, without opening it, that it is a regular file
/// (symbolic links followed). `what` names the input in messages ("parameter file").
pub fn open_regular_file(path: &Path, what: &str) -> Result<std::fs::File, EmaError> {
    let io = |source| EmaError::Io {
        path: format!("{what} {}", path.display()),
        source,
    };
    let metadata = std::fs::metadata(path).map_err(io)?;
    if !metadata.is_file() {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "is {}, not a regular file: give a file (a pipe or a device could block or \
                 never end)",
                kind(metadata.file_type())
            ),
        )));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    // The path may have been swapped between the check and the open.
    match file.metadata() {
        Ok(opened) if opened.is_file() => Ok(file),
        Ok(opened) => Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("is {}, not a regular file", kind(opened.file_type())),
        ))),
        Err(source) => Err(io(source)),
    }
}

/// A reader that fails with [`std::io::ErrorKind::TimedOut`] once reading has taken longer
/// than its limit (checked before each read).
pub struct DeadlineReader<R> {
    inner: R,
    started: Instant,
    limit: Duration,
}

impl<R: Read> DeadlineReader<R> {
    /// `inner`, to be read within [`MAX_READ_SECONDS`] from now.
    pub fn new(inner: R) -> Self {
        Self::with_limit(inner, Duration::from_secs(MAX_READ_SECONDS))
    }

    /// `inner`, to be read within `limit` from now.
    pub fn with_limit(inner: R, limit: Duration) -> Self {
        Self {
            inner,
            started: Instant::now(),
            limit,
        }
    }
}

impl<R: Read> Read for DeadlineReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.started.elapsed() > self.limit {
            return Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                format!(
                    "reading took longer than {} s, the limit for an input file",
                    self.limit.as_secs_f64()
                ),
            ));
        }
        self.inner.read(buf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directories_are_refused_by_type() {
        let err = open_regular_file(Path::new("."), "parameter file").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("a directory, not a regular file"), "{text}");
        assert!(text.starts_with("parameter file ."), "{text}");
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_without_being_read() {
        let err = open_regular_file(Path::new("/dev/zero"), "command profile").unwrap_err();
        assert!(err.to_string().contains("character device"), "{err}");
    }

    #[test]
    fn a_read_past_the_deadline_fails() {
        /// Never ends, like a device.
        struct Endless;
        impl Read for Endless {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                std::thread::sleep(Duration::from_millis(2));
                buf.fill(b'x');
                Ok(buf.len())
            }
        }
        let started = Instant::now();
        let mut reader = DeadlineReader::with_limit(Endless, Duration::from_millis(50));
        let mut buffer = [0u8; 64];
        let err = loop {
            if let Err(e) = reader.read(&mut buffer) {
                break e;
            }
        };
        assert_eq!(err.kind(), std::io::ErrorKind::TimedOut);
        assert!(started.elapsed() < Duration::from_secs(5));
        let mut fine = DeadlineReader::new(&b"short"[..]);
        let mut text = String::new();
        fine.read_to_string(&mut text).unwrap();
        assert_eq!(text, "short");
    }
}

/// Why a small text input could not be read as text.
#[derive(Debug)]
pub(crate) enum TextFileError {
    /// Opening or reading it failed, or it is larger than the limit.
    Io(EmaError),
    /// It is not UTF-8: the 1-based line and column of the first byte that is not.
    NotUtf8 {
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
    },
}

/// The text of a small input file (a parameter file, a model file): a regular file of at
/// most `max_bytes`, read within [`MAX_READ_SECONDS`], in UTF-8. `what` names it in messages.
pub(crate) fn read_text_file(
    path: &Path,
    what: &str,
    max_bytes: u64,
    typical: &str,
) -> Result<String, TextFileError> {
    let io = |source| {
        TextFileError::Io(EmaError::Io {
            path: format!("{what} {}", path.display()),
            source,
        })
    };
    let file = open_regular_file(path, what).map_err(TextFileError::Io)?;
    let mut bytes = Vec::new();
    DeadlineReader::new(file)
        .take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {max_bytes} bytes, the limit for a {what} ({typical})"),
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        let valid = e.utf8_error().valid_up_to();
        let prefix = String::from_utf8_lossy(e.as_bytes().get(..valid).unwrap_or(&[])).into_owned();
        let (line, column) = line_column(&prefix, prefix.len());
        TextFileError::NotUtf8 { line, column }
    })
}

/// The 1-based line and column (in characters) of byte `offset` of `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = text.get(..end).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}
