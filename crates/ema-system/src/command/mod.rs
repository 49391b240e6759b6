//! Position commands: the 1 mm step and the tabulated profile (linearly interpolated).

use crate::error::{EmaError, format_number, shown};
use std::io::Read;

/// The command profile shipped with `ema` (`crates/ema-system/data/command-profile.csv`: time in
/// s, command in mm).
pub const DEFAULT_PROFILE_CSV: &str = include_str!("../data/command-profile.csv");

/// Most data rows a profile file may have by default: a 40 s profile at 1 ms is 40 001 rows,
/// so one million (1000 s at 1 ms, 16 MB of samples) is far beyond any sensible command;
/// larger files are refused at the first row over the limit, before they can exhaust memory.
pub const MAX_PROFILE_ROWS: usize = 1_000_000;

/// Most bytes read from a profile file by default (64 MiB, 64 bytes per row at the row limit):
/// a file without line breaks (`/dev/zero`) is refused rather than buffered without bound.
pub const MAX_PROFILE_BYTES: u64 = 64 << 20;

/// Largest |command| in a profile, mm (10 m): beyond the stroke of any aircraft actuator, so a
/// larger value is a file in other units, and a command near the floating-point range would
/// only give infinite error metrics.
pub const MAX_PROFILE_COMMAND_MM: f64 = 1e4;

/// The limits under which a profile file is read: whatever the file, memory stays bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProfileLimits {
    /// Most data rows (after the header).
    pub max_rows: usize,
    /// Most bytes read.
    pub max_bytes: u64,
}

impl Default for ProfileLimits {
    /// [`MAX_PROFILE_ROWS`] and [`MAX_PROFILE_BYTES`].
    fn default() -> Self {
        Self {
            max_rows: MAX_PROFILE_ROWS,
            max_bytes: MAX_PROFILE_BYTES,
        }
    }
}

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

/// A rod-position command `x_cmd(t)` in m, and its slope in m/s.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// `amplitude` from `time` on, zero before.
    Step {
        /// Time of the step, s.
        time: f64,
        /// Height of the step, m.
        amplitude: f64,
    },
    /// A tabulated profile, linearly interpolated; held constant outside its time range.
    Profile(ProfileTable),
}

impl Command {
    /// The command and its slope at `time`: (m, m/s).
    pub fn value_and_rate(&self, time: f64) -> (f64, f64) {
        match self {
            Command::Step {
                time: t0,
                amplitude,
            } => {
                if time >= *t0 {
                    (*amplitude, 0.0)
                } else {
                    (0.0, 0.0)
                }
            }
            Command::Profile(table) => table.value_and_rate(time),
        }
    }

    /// Times where the command or its slope jumps (a profile's slope jumps at every node).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Command::Step { time, .. } => vec![*time],
            Command::Profile(table) => table.times.clone(),
        }
    }

    /// Times where a right-hand side that reads the command jumps: where the command jumps,
    /// and, if `rate_used` (the slope enters the right-hand side, as with velocity
    /// feed-forward), where its slope jumps too. A profile is continuous, so without
    /// `rate_used` its nodes are only kinks (C0), which an adaptive method steps across at
    /// the cost of a slightly smaller step, and none is returned.
    pub fn discontinuities(&self, rate_used: bool) -> Vec<f64> {
        match self {
            Command::Step { time, .. } => vec![*time],
            Command::Profile(_) if rate_used => self.breakpoints(),
            Command::Profile(_) => Vec::new(),
        }
    }

    /// Smallest and largest value the command takes, m.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Command::Step { amplitude, .. } => (amplitude.min(0.0), amplitude.max(0.0)),
            Command::Profile(table) => table.range(),
        }
    }
}

/// A command table: strictly increasing times (s) and positions (m).
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileTable {
    times: Vec<f64>,
    positions: Vec<f64>,
    /// Each segment's slope `(x₁ − x₀)/(t₁ − t₀)`, m/s: the lookup runs at every evaluation of
    /// the right-hand side and every output sample, and a division there was a third of it.
    slopes: Vec<f64>,
    /// Segments per second on average, `(n − 1)/(t_last − t_first)`: the first guess of a
    /// time's segment.
    segments_per_second: f64,
}

impl ProfileTable {
    /// A table from times (s, strictly increasing, finite) and positions (m, finite); at least
    /// two rows.
    pub fn new(times: Vec<f64>, positions: Vec<f64>) -> Result<Self, EmaError> {
        let bad = |line: usize, reason: String| EmaError::Profile {
            source_name: None,
            line,
            reason,
        };
        if times.len() != positions.len() {
            return Err(bad(
                0,
                format!("{} times but {} positions", times.len(), positions.len()),
            ));
        }
        if times.len() < 2 {
            return Err(bad(
                0,
                format!("needs at least two rows, found {}", times.len()),
            ));
        }
        let mut previous: Option<f64> = None;
        for (row, (&t, &x)) in times.iter().zip(&positions).enumerate() {
            if !t.is_finite() || !x.is_finite() {
                return Err(bad(
                    row + 1,
                    format!(
                        "non-finite value (time {} s, position {} m)",
                        format_number(t),
                        format_number(x)
                    ),
                ));
            }
            if let Some(before) = previous.filter(|&before| t <= before) {
                return Err(bad(
                    row + 1,
                    format!(
                        "time {} s does not increase (previous {} s)",
                        format_number(t),
                        format_number(before)
                    ),
                ));
            }
            previous = Some(t);
        }
        Ok(Self::from_checked(times, positions))
    }

    /// The table of checked rows (at least two, times strictly increasing, all finite).
    fn from_checked(times: Vec<f64>, positions: Vec<f64>) -> Self {
        let slopes = times
            .windows(2)
            .zip(positions.windows(2))
            .map(|(t, x)| (x[1] - x[0]) / (t[1] - t[0]))
            .collect();
        let span = times.last().copied().unwrap_or(0.0) - times.first().copied().unwrap_or(0.0);
        Self {
            segments_per_second: times.len().saturating_sub(1) as f64 / span,
            times,
            positions,
            slopes,
        }
    }

    /// The built-in profile (40 s, ±75 mm).
    pub fn builtin() -> Result<Self, EmaError> {
        // Parsed once per process: every profile run and every point of a sweep asks for it,
        // and reading its 4001 rows costs more than a TR-BDF2 run's linear algebra.
        static BUILTIN: std::sync::OnceLock<ProfileTable> = std::sync::OnceLock::new();
        if let Some(table) = BUILTIN.get() {
            return Ok(table.clone());
        }
        let table = Self::from_csv_reader(DEFAULT_PROFILE_CSV.as_bytes(), Some("(built-in)"))?;
        Ok(BUILTIN.get_or_init(|| table).clone())
    }

    /// Reads a CSV file with a header and two columns: time in s, rod-position command in mm,
    /// under the default [`ProfileLimits`].
    ///
    /// The header's first cell must name a time (contain `time`) and the second a command in
    /// millimetres (contain `mm`), so that a file in other units is refused rather than
    /// misread. Every row must have two finite numbers, times strictly increasing, and there
    /// must be at least two rows. Errors give the 1-based line number. The file is streamed:
    /// memory is bounded by the limits, not by the file.
    pub fn from_csv_reader<R: Read>(
        reader: R,
        source_name: Option<&str>,
    ) -> Result<Self, EmaError> {
        Self::from_csv_reader_with_limits(reader, source_name, ProfileLimits::default())
    }

    /// As [`ProfileTable::from_csv_reader`], with a row limit instead of
    /// [`MAX_PROFILE_ROWS`].
    pub fn from_csv_reader_with_limit<R: Read>(
        reader: R,
        source_name: Option<&str>,
        max_rows: usize,
    ) -> Result<Self, EmaError> {
        let limits = ProfileLimits {
            max_rows,
            ..ProfileLimits::default()
        };
        Self::from_csv_reader_with_limits(reader, source_name, limits)
    }

    /// As [`ProfileTable::from_csv_reader`], under the given limits.
    pub fn from_csv_reader_with_limits<R: Read>(
        reader: R,
        source_name: Option<&str>,
        limits: ProfileLimits,
    ) -> Result<Self, EmaError> {
        let name = source_name.map(str::to_owned);
        let bad = |line: u64, reason: String| EmaError::Profile {
            source_name: name.clone(),
            line: usize::try_from(line).unwrap_or(usize::MAX),
            reason,
        };
        let csv_error = |fallback_line: u64, what: &str, e: &csv::Error| {
            let (line, reason) = csv_error_reason(fallback_line, e);
            bad(line, format!("{what}: {reason}"))
        };
        let mut csv_reader = limited_csv_reader(reader, limits.max_bytes);
        let header = csv_reader
            .headers()
            .map_err(|e| csv_error(1, "unreadable header", &e))?
            .clone();
        let header_line = header.position().map_or(1, |p| p.line());
        if header.iter().all(str::is_empty) {
            return Err(bad(
                header_line,
                "the file is empty: expected a header `time_s,rod_position_command_mm` and \
                 at least two rows"
                    .to_owned(),
            ));
        }
        let header_ok = header.len() == 2
            && header
                .get(0)
                .is_some_and(|h| h.to_ascii_lowercase().contains("time"))
            && header
                .get(1)
                .is_some_and(|h| h.to_ascii_lowercase().contains("mm"));
        if !header_ok {
            return Err(bad(
                header_line,
                format!(
                    "header must be two columns, time in s and command in mm \
                     (e.g. `time_s,rod_position_command_mm`), found `{}`",
                    shorten(&header.iter().collect::<Vec<_>>().join(","))
                ),
            ));
        }
        let mut times: Vec<f64> = Vec::new();
        let mut positions: Vec<f64> = Vec::new();
        let mut record = csv::StringRecord::new();
        let mut last_line = header_line;
        while let Some(line) = next_record(&mut csv_reader, &mut record, &mut last_line)
            .map_err(|(at, e)| csv_error(at, "unreadable row", &e))?
        {
            if record.len() != 2 {
                return Err(bad(
                    line,
                    format!(
                        "expected 2 columns (time s, command mm), found {}",
                        record.len()
                    ),
                ));
            }
            if times.len() >= limits.max_rows {
                return Err(bad(
                    line,
                    format!(
                        "more than {} data rows, the limit for a profile",
                        limits.max_rows
                    ),
                ));
            }
            let cell = |i: usize, what: &str| -> Result<f64, EmaError> {
                let text = record.get(i).unwrap_or("");
                let value: f64 = text.parse().map_err(|_| {
                    bad(line, format!("{what} `{}` is not a number", shorten(text)))
                })?;
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(bad(
                        line,
                        format!("{what} `{}` is not finite", shorten(text)),
                    ))
                }
            };
            let time = cell(0, "time")?;
            let command_mm = cell(1, "command")?;
            if command_mm.abs() > MAX_PROFILE_COMMAND_MM {
                return Err(bad(
                    line,
                    format!(
                        "command {} mm is beyond ±{} mm, more than the stroke of any actuator \
                         (is the file in µm?)",
                        crate::error::format_distinct(command_mm, MAX_PROFILE_COMMAND_MM),
                        format_number(MAX_PROFILE_COMMAND_MM)
                    ),
                ));
            }
            if let Some(previous) = times.last()
                && time <= *previous
            {
                return Err(bad(
                    line,
                    format!(
                        "time {} s does not increase (previous {} s)",
                        format_number(time),
                        format_number(*previous)
                    ),
                ));
            }
            times.push(time);
            positions.push(command_mm * 1e-3);
        }
        if times.len() < 2 {
            return Err(bad(
                0,
                format!("needs at least two data rows, found {}", times.len()),
            ));
        }
        Ok(Self::from_checked(times, positions))
    }

    /// Reads a profile file (see [`ProfileTable::from_csv_reader`]): a regular file only (a
    /// FIFO or a device is refused before it is opened), read within
    /// [`crate::input::MAX_READ_SECONDS`].
    pub fn from_path(path: &std::path::Path) -> Result<Self, EmaError> {
        let file = crate::input::open_regular_file(path, "command profile")?;
        Self::from_csv_reader(
            std::io::BufReader::new(crate::input::DeadlineReader::new(file)),
            Some(&path.display().to_string()),
        )
    }

    /// Sample times, s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Commanded positions, m.
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// Last time of the table, s.
    pub fn end_time(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Smallest and largest commanded position, m.
    pub fn range(&self) -> (f64, f64) {
        self.positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            })
    }

    /// Linear interpolation and its slope at `time`; constant (zero slope) outside the table
    /// (and at a NaN time, the first value).
    pub fn value_and_rate(&self, time: f64) -> (f64, f64) {
        let (Some(&first_time), Some(&last_time)) = (self.times.first(), self.times.last()) else {
            return (0.0, 0.0);
        };
        let last = self.positions.last().copied().unwrap_or(0.0);
        if time.is_nan() || time <= first_time {
            return (self.positions.first().copied().unwrap_or(0.0), 0.0);
        }
        if time >= last_time {
            return (last, 0.0);
        }
        let lower = self.segment_start(time, first_time);
        match (
            self.times.get(lower),
            self.positions.get(lower),
            self.slopes.get(lower),
        ) {
            (Some(&t0), Some(&x0), Some(&rate)) => (x0 + rate * (time - t0), rate),
            _ => (last, 0.0),
        }
    }
}

impl ProfileTable {
    /// The segment `[k, k + 1]` with `times[k] ≤ time < times[k + 1]`, for
    /// `first_time < time < last_time`. Profiles are sampled (nearly) uniformly, so the index
    /// is first guessed from the mean spacing and corrected by a few steps; only a strongly
    /// non-uniform table falls back to the binary search. The answer is the same either way —
    /// this runs at every evaluation of the right-hand side, where a binary search over a
    /// 4000-row table cost a third of a profile run (cache misses, see docs/performance.md).
    #[inline]
    fn segment_start(&self, time: f64, first_time: f64) -> usize {
        const MAX_WALK: usize = 4;
        let segments = self.slopes.len();
        let mut lower = (((time - first_time) * self.segments_per_second) as usize)
            .min(segments.saturating_sub(1));
        for _ in 0..MAX_WALK {
            match (self.times.get(lower), self.times.get(lower + 1)) {
                (Some(&t0), _) if t0 > time && lower > 0 => lower -= 1,
                (_, Some(&t1)) if t1 <= time && lower + 1 < segments => lower += 1,
                _ => return lower,
            }
        }
        self.times.partition_point(|&t| t <= time).saturating_sub(1)
    }
}

/// At most 60 characters of `text`, control characters escaped, for quoting user input.
fn shorten(text: &str) -> String {
    let head: String = text.chars().take(60).collect();
    let mut out = shown(&head);
    if head.len() < text.len() {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_profile_loads_in_metres() {
        let p = ProfileTable::builtin().unwrap();
        assert_eq!(p.times().len(), 4001);
        assert_eq!(p.end_time(), 40.0);
        let (lo, hi) = p.range();
        assert!((lo + 0.075).abs() < 1e-12 && (hi - 0.075).abs() < 1e-12);
    }

    #[test]
    fn interpolation_is_linear_between_nodes_and_held_outside() {
        let p = ProfileTable::new(vec![0.0, 1.0, 3.0], vec![0.0, 2.0, -2.0]).unwrap();
        assert_eq!(p.value_and_rate(0.5), (1.0, 2.0));
        assert_eq!(p.value_and_rate(2.0), (0.0, -2.0));
        assert_eq!(p.value_and_rate(1.0), (2.0, -2.0));
        assert_eq!(p.value_and_rate(-1.0), (0.0, 0.0));
        assert_eq!(p.value_and_rate(5.0), (-2.0, 0.0));
    }

    #[test]
    fn guessed_segment_equals_the_binary_search_on_uniform_and_uneven_tables() {
        let uniform = ProfileTable::builtin().unwrap();
        let uneven = ProfileTable::new(
            (0..200).map(|i| (i as f64).powi(3) * 1e-4).collect(),
            (0..200).map(|i| (i as f64).sin()).collect(),
        )
        .unwrap();
        for table in [&uniform, &uneven] {
            let (t0, t1) = (table.times()[0], table.end_time());
            // The slope of each segment is that of its two nodes, as interpolated.
            for (k, pair) in table.times().windows(2).enumerate() {
                let middle = 0.5 * (pair[0] + pair[1]);
                let (value, rate) = table.value_and_rate(middle);
                let x = &table.positions[k..k + 2];
                assert_eq!(rate, (x[1] - x[0]) / (pair[1] - pair[0]));
                assert!(
                    (value - 0.5 * (x[0] + x[1])).abs()
                        <= 1e-12 * x[0].abs().max(x[1].abs()).max(1e-3)
                );
            }
            for k in 1..20_000 {
                let time = t0 + (t1 - t0) * k as f64 / 20_000.0;
                let expected = table.times().partition_point(|&t| t <= time) - 1;
                assert_eq!(table.segment_start(time, t0), expected, "t = {time}");
            }
            // Exactly on the nodes too.
            for &time in &table.times()[1..table.times().len() - 1] {
                let expected = table.times().partition_point(|&t| t <= time) - 1;
                assert_eq!(table.segment_start(time, t0), expected, "node {time}");
            }
        }
    }

    #[test]
    fn step_command_jumps_at_its_time() {
        let c = Command::Step {
            time: 0.1,
            amplitude: 1e-3,
        };
        assert_eq!(c.value_and_rate(0.0999), (0.0, 0.0));
        assert_eq!(c.value_and_rate(0.1), (1e-3, 0.0));
        assert_eq!(c.breakpoints(), vec![0.1]);
    }

    #[test]
    fn bad_files_give_line_numbers() {
        let cases = [
            ("time_s,rod_position_command_mm\n0,0\n1,x\n", "line 3"),
            ("time_s,rod_position_command_mm\n0,0\n0,1\n", "line 3"),
            ("time_s,rod_position_command_mm\n0,0\n1,NaN\n", "line 3"),
            ("time_s,rod_position_command_mm\n0,0\n1,2,3\n", "line 3"),
            ("time_s,position_m\n0,0\n1,1\n", "line 1"),
            ("time_s,rod_position_command_mm\n0,0\n", "at least two"),
            ("", "header"),
        ];
        for (text, expected) in cases {
            let err = ProfileTable::from_csv_reader(text.as_bytes(), Some("f.csv")).unwrap_err();
            assert!(err.to_string().contains(expected), "{text:?}: {err}");
            assert!(err.to_string().contains("f.csv"));
        }
    }

    #[test]
    fn line_numbers_count_blank_lines_and_the_header() {
        let text = "time_s,rod_position_command_mm\n0,0\n\n1,1\n2,oops\n";
        let err = ProfileTable::from_csv_reader(text.as_bytes(), None).unwrap_err();
        assert!(err.to_string().contains("line 5"), "{err}");
        let err = ProfileTable::from_csv_reader("\n\n".as_bytes(), None).unwrap_err();
        assert!(err.to_string().contains("empty"), "{err}");
    }

    #[test]
    fn row_and_byte_limits_refuse_large_files() {
        let mut text = String::from("time_s,rod_position_command_mm\n");
        for k in 0..100 {
            text.push_str(&format!("{k},0\n"));
        }
        assert!(ProfileTable::from_csv_reader_with_limit(text.as_bytes(), None, 100).is_ok());
        let err = ProfileTable::from_csv_reader_with_limit(text.as_bytes(), None, 99).unwrap_err();
        assert!(err.to_string().contains("line 101"), "{err}");
        assert!(err.to_string().contains("more than 99 data rows"), "{err}");

        let limits = ProfileLimits {
            max_rows: 1000,
            max_bytes: text.len() as u64,
        };
        assert!(ProfileTable::from_csv_reader_with_limits(text.as_bytes(), None, limits).is_ok());
        let limits = ProfileLimits {
            max_bytes: 64,
            ..limits
        };
        let err =
            ProfileTable::from_csv_reader_with_limits(text.as_bytes(), None, limits).unwrap_err();
        assert!(
            err.to_string()
                .contains("larger than the limit of 64 bytes"),
            "{err}"
        );
        // An endless line of zeros is refused once the limit is read.
        let zeros = std::io::repeat(0).take(1 << 20);
        let limits = ProfileLimits {
            max_rows: 10,
            max_bytes: 4096,
        };
        assert!(ProfileTable::from_csv_reader_with_limits(zeros, None, limits).is_err());
    }

    #[test]
    fn interpolation_never_panics_at_odd_times() {
        let p = ProfileTable::new(vec![0.0, 1.0], vec![0.0, 1.0]).unwrap();
        for t in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            1e-320,
            1.0 - 1e-16,
        ] {
            let (x, rate) = p.value_and_rate(t);
            assert!(x.is_finite() && rate.is_finite(), "{t}");
        }
        assert!(ProfileTable::new(vec![0.0], vec![0.0]).is_err());
        assert!(ProfileTable::new(vec![0.0, 0.0], vec![0.0, 1.0]).is_err());
        assert!(ProfileTable::new(vec![0.0, 1.0], vec![0.0]).is_err());
        assert!(ProfileTable::new(vec![0.0, f64::NAN], vec![0.0, 1.0]).is_err());
    }
}
