//! Position commands: the 1 mm step and the tabulated profile (linearly interpolated).

use crate::error::EmaError;
use std::io::Read;

/// The command profile shipped with `ema` (`data/command-profile.csv`: time in s, command in mm).
pub const DEFAULT_PROFILE_CSV: &str = include_str!("../../../data/command-profile.csv");

/// Most rows a profile file may have: a 40 s profile at 1 ms is 40 001 rows; ten million rows is
/// ~160 MB of samples, beyond any sensible command, so larger files are refused rather than
/// exhausting memory.
pub const MAX_PROFILE_ROWS: usize = 10_000_000;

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

    /// Times where the command or its slope jumps: the solver restarts there.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Command::Step { time, .. } => vec![*time],
            Command::Profile(table) => table.times.clone(),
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
        for (row, (t, x)) in times.iter().zip(&positions).enumerate() {
            if !t.is_finite() || !x.is_finite() {
                return Err(bad(
                    row + 1,
                    format!("non-finite value (time {t}, position {x})"),
                ));
            }
            if row > 0 && *t <= times[row - 1] {
                return Err(bad(
                    row + 1,
                    format!(
                        "time {t} s does not increase (previous {} s)",
                        times[row - 1]
                    ),
                ));
            }
        }
        Ok(Self { times, positions })
    }

    /// The built-in profile (40 s, ±75 mm).
    pub fn builtin() -> Result<Self, EmaError> {
        Self::from_csv_reader(DEFAULT_PROFILE_CSV.as_bytes(), Some("(built-in)"))
    }

    /// Reads a CSV file with a header and two columns: time in s, rod-position command in mm.
    ///
    /// The header's first cell must name a time (contain `time`) and the second a command in
    /// millimetres (contain `mm`), so that a file in other units is refused rather than
    /// misread. Errors give the 1-based line number.
    pub fn from_csv_reader<R: Read>(
        reader: R,
        source_name: Option<&str>,
    ) -> Result<Self, EmaError> {
        let name = source_name.map(str::to_owned);
        let bad = |line: usize, reason: String| EmaError::Profile {
            source_name: name.clone(),
            line,
            reason,
        };
        let mut csv_reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(reader);
        let header = csv_reader
            .headers()
            .map_err(|e| bad(1, format!("unreadable header: {e}")))?
            .clone();
        let header_ok = header.len() == 2
            && header[0].to_ascii_lowercase().contains("time")
            && header[1].to_ascii_lowercase().contains("mm");
        if !header_ok {
            return Err(bad(
                1,
                format!(
                    "header must be two columns, time in s and command in mm \
                     (e.g. `time_s,rod_position_command_mm`), found `{}`",
                    header.iter().collect::<Vec<_>>().join(",")
                ),
            ));
        }
        let mut times = Vec::new();
        let mut positions = Vec::new();
        for (row, record) in csv_reader.records().enumerate() {
            let line = row + 2;
            let record = record.map_err(|e| bad(line, format!("unreadable row: {e}")))?;
            if record.len() != 2 {
                return Err(bad(
                    line,
                    format!("expected 2 columns, found {}", record.len()),
                ));
            }
            if times.len() >= MAX_PROFILE_ROWS {
                return Err(bad(line, format!("more than {MAX_PROFILE_ROWS} rows")));
            }
            let cell = |i: usize, what: &str| -> Result<f64, EmaError> {
                let text = &record[i];
                let value: f64 = text
                    .parse()
                    .map_err(|_| bad(line, format!("{what} `{text}` is not a number")))?;
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(bad(line, format!("{what} `{text}` is not finite")))
                }
            };
            let time = cell(0, "time")?;
            let command_mm = cell(1, "command")?;
            if let Some(previous) = times.last() {
                if time <= *previous {
                    return Err(bad(
                        line,
                        format!("time {time} s does not increase (previous {previous} s)"),
                    ));
                }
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
        Ok(Self { times, positions })
    }

    /// Reads a profile file (see [`ProfileTable::from_csv_reader`]).
    pub fn from_path(path: &std::path::Path) -> Result<Self, EmaError> {
        let file = std::fs::File::open(path).map_err(|source| EmaError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_csv_reader(
            std::io::BufReader::new(file),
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

    /// Linear interpolation and its slope at `time`; constant (zero slope) outside the table.
    pub fn value_and_rate(&self, time: f64) -> (f64, f64) {
        let n = self.times.len();
        if time <= self.times[0] {
            return (self.positions[0], 0.0);
        }
        if time >= self.times[n - 1] {
            return (self.positions[n - 1], 0.0);
        }
        // First index whose time exceeds `time`: the segment is [upper − 1, upper].
        let upper = self.times.partition_point(|&t| t <= time);
        let (t0, t1) = (self.times[upper - 1], self.times[upper]);
        let (x0, x1) = (self.positions[upper - 1], self.positions[upper]);
        let rate = (x1 - x0) / (t1 - t0);
        (x0 + rate * (time - t0), rate)
    }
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
}
