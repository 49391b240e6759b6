//! The tabulated command profile: a table of times and positions, linearly interpolated, read
//! from CSV within limits of rows, bytes and magnitude.

use crate::error::{EmaError, format_number, shown};
use crate::input::{csv_error_reason, limited_csv_reader, next_record};
use std::io::Read;

/// The command profile shipped with `ema` (`crates/ema-system/data/command-profile.csv`: time in
/// s, command in mm).
pub const DEFAULT_PROFILE_CSV: &str = include_str!("../../data/command-profile.csv");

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

/// A command table: strictly increasing times (s) and positions (m).
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileTable {
    pub(super) times: Vec<f64>,
    pub(super) positions: Vec<f64>,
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
    pub(super) fn segment_start(&self, time: f64, first_time: f64) -> usize {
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
