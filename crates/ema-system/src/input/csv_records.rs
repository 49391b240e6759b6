//! CSV records read within a bound in bytes, each with its line, and a CSV error's line and
//! reason in words: how the profile, gust and trace files are read.

use std::io::Read;

/// A CSV reader of `reader` with a header, rows of any width and trimmed cells, that fails
/// past `max_bytes`: how a profile and a trace are read.
pub(crate) fn limited_csv_reader<R: Read>(
    reader: R,
    max_bytes: u64,
) -> csv::Reader<LimitedReader<R>> {
    csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(LimitedReader {
            inner: reader,
            remaining: max_bytes,
            limit: max_bytes,
        })
}

/// Reads the next record of `reader` into `record` and gives its 1-based line (`None` at the
/// end), `last_line` following it; a CSV error comes with the line to blame when it names
/// none (the one after `last_line`).
pub(crate) fn next_record<R: Read>(
    reader: &mut csv::Reader<R>,
    record: &mut csv::StringRecord,
    last_line: &mut u64,
) -> Result<Option<u64>, (u64, csv::Error)> {
    match reader.read_record(record) {
        Ok(true) => {}
        Ok(false) => return Ok(None),
        Err(e) => return Err((*last_line + 1, e)),
    }
    let line = record.position().map_or(*last_line + 1, |p| p.line());
    *last_line = line;
    Ok(Some(line))
}

/// The line of a CSV error (`fallback_line` where it has none) and its reason in words.
pub(crate) fn csv_error_reason(fallback_line: u64, e: &csv::Error) -> (u64, String) {
    let line = e.position().map_or(fallback_line, |p| p.line());
    let reason = match e.kind() {
        csv::ErrorKind::Io(io) => io.to_string(),
        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".to_owned(),
        _ => e.to_string(),
    };
    (line, reason)
}

/// A reader that fails once more than `remaining` bytes have been asked of it.
pub(crate) struct LimitedReader<R> {
    pub(crate) inner: R,
    pub(crate) remaining: u64,
    pub(crate) limit: u64,
}

impl<R: Read> Read for LimitedReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.remaining == 0 {
            // One probe byte tells a file of exactly `limit` bytes from a longer one.
            let mut probe = [0u8; 1];
            return match self.inner.read(&mut probe)? {
                0 => Ok(0),
                _ => Err(std::io::Error::new(
                    std::io::ErrorKind::FileTooLarge,
                    format!("the file is larger than the limit of {} bytes", self.limit),
                )),
            };
        }
        let want = buf
            .len()
            .min(usize::try_from(self.remaining).unwrap_or(usize::MAX));
        let Some(window) = buf.get_mut(..want) else {
            return Ok(0);
        };
        let read = self.inner.read(window)?;
        self.remaining = self.remaining.saturating_sub(read as u64);
        Ok(read)
    }
}
