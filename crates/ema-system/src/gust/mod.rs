//! A gust: an external-force profile on the surface, from a CSV file, added to
//! `load.external_force` from its onset.
//!
//! The file has a header and two columns, `time_s,force_n`: the time in s **from the gust's
//! onset** (≥ 0, strictly increasing), so that one gust can be placed anywhere in a run, and the
//! force in N, in the sign of `load.external_force` (it loads the surface as the aerodynamic
//! hinge load does: `k_aero·xs + F_ext + F_gust`). Between rows the force is interpolated
//! linearly (C0); before the first row it is the first value and after the last row the last
//! value, as for the command profile; before the onset it is zero. The right-hand side therefore
//! jumps only at the onset, and only when the first value is not zero: that instant is the one
//! breakpoint a gust gives the solver. The rows are kinks, which the adaptive methods step
//! across, as they do the command profile's nodes.
//!
//! ```
//! use ema_system::gust::Gust;
//! let gust = Gust::from_csv_str("time_s,force_n\n0,0\n0.1,2000\n0.2,0\n", "gust.csv")?;
//! assert_eq!(gust.force_at(0.05), 1000.0);
//! assert_eq!(gust.force_at(1.0), 0.0);
//! # Ok::<(), ema_system::gust::GustFileError>(())
//! ```

use crate::command::ProfileTable;
use crate::error::{EmaError, format_number};
use crate::input::next_record;
use std::io::Read;
use std::path::{Path, PathBuf};

mod file_format;

pub use file_format::{
    GUST_HEADER, GustFileError, MAX_GUST_BYTES, MAX_GUST_FORCE_N, MAX_GUST_ROWS,
};

/// A gust's force profile (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Gust {
    /// Times from the onset (s) and forces (N), with the command profile's interpolation.
    table: ProfileTable,
    source: String,
    /// The file it was read from, if any: an input no output may overwrite.
    path: Option<PathBuf>,
}

impl Gust {
    /// A gust from times from the onset (s, ≥ 0, strictly increasing) and forces (N).
    ///
    /// # Errors
    /// As for a file, naming the source `(table)`.
    pub fn new(times: Vec<f64>, forces: Vec<f64>) -> Result<Self, GustFileError> {
        let file = "(table)".to_owned();
        if times.len() != forces.len() || times.len() < 2 {
            return Err(GustFileError::TooFewRows {
                file,
                found: times.len().min(forces.len()),
            });
        }
        let mut previous: Option<f64> = None;
        for (row, (&time, &force)) in times.iter().zip(&forces).enumerate() {
            check_row(&file, row as u64 + 1, time, force, previous)?;
            previous = Some(time);
        }
        Self::checked(times, forces, file)
    }

    fn checked(times: Vec<f64>, forces: Vec<f64>, file: String) -> Result<Self, GustFileError> {
        let found = times.len();
        let table = ProfileTable::new(times, forces).map_err(|_| GustFileError::TooFewRows {
            file: file.clone(),
            found,
        })?;
        Ok(Self {
            table,
            source: file,
            path: None,
        })
    }

    /// Parses the CSV `text` of the file `source` (see the module documentation).
    ///
    /// # Errors
    /// A [`GustFileError`] naming `source`, the line, the column and the value.
    pub fn from_csv_str(text: &str, source: &str) -> Result<Self, GustFileError> {
        let file = source.to_owned();
        let unreadable = |line: u64, e: &csv::Error| GustFileError::Unreadable {
            file: file.clone(),
            line: e.position().map_or(line, |p| p.line()),
            reason: e.to_string(),
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = reader.headers().map_err(|e| unreadable(1, &e))?.clone();
        let header_line = header.position().map_or(1, |p| p.line());
        if header.iter().all(str::is_empty) {
            return Err(GustFileError::Empty { file });
        }
        let names_ok = header.len() == 2
            && header
                .get(0)
                .is_some_and(|h| h.to_ascii_lowercase().contains("time"))
            && header
                .get(1)
                .is_some_and(|h| h.to_ascii_lowercase().contains("force"));
        if !names_ok {
            return Err(GustFileError::Header {
                file,
                line: header_line,
                found: shorten(&header.iter().collect::<Vec<_>>().join(",")),
            });
        }
        let unit_of = |column: usize, units: &[(&str, f64)], default: &str| {
            let name = header.get(column).unwrap_or("");
            column_unit(name, units, default).ok_or_else(|| GustFileError::Unit {
                file: file.clone(),
                line: header_line,
                column: shorten(name),
                allowed: units.iter().map(|(u, _)| *u).collect::<Vec<_>>().join(", "),
            })
        };
        let time_scale = unit_of(0, TIME_UNITS, "s")?;
        let force_scale = unit_of(1, FORCE_UNITS, "n")?;
        let (mut times, mut forces) = (Vec::new(), Vec::new());
        let mut record = csv::StringRecord::new();
        let mut last_line = header_line;
        while let Some(line) = next_record(&mut reader, &mut record, &mut last_line)
            .map_err(|(at, e)| unreadable(at, &e))?
        {
            if record.len() != 2 {
                return Err(GustFileError::Columns {
                    file,
                    line,
                    found: record.len(),
                });
            }
            if times.len() >= MAX_GUST_ROWS {
                return Err(GustFileError::TooLarge {
                    file,
                    limit: format!("{MAX_GUST_ROWS} data rows"),
                });
            }
            let cell = |i: usize, column: &'static str| -> Result<f64, GustFileError> {
                let text = record.get(i).unwrap_or("");
                let value: f64 = text.parse().map_err(|_| GustFileError::NotANumber {
                    file: file.clone(),
                    line,
                    column,
                    value: shorten(text),
                })?;
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(GustFileError::NotFinite {
                        file: file.clone(),
                        line,
                        column,
                        value: shorten(text),
                    })
                }
            };
            let time = cell(0, "time_s")? * time_scale;
            let force = cell(1, "force_n")? * force_scale;
            check_row(&file, line, time, force, times.last().copied())?;
            times.push(time);
            forces.push(force);
        }
        if times.len() < 2 {
            return Err(GustFileError::TooFewRows {
                file,
                found: times.len(),
            });
        }
        Self::checked(times, forces, file)
    }

    /// Reads the gust file `path`: a regular file only, within the size and time bounds of
    /// every input ([`crate::input`]).
    ///
    /// # Errors
    /// The file cannot be read ([`EmaError::Io`]) or is not a gust ([`EmaError::Gust`]).
    pub fn from_path(path: &Path) -> Result<Self, EmaError> {
        let file = crate::input::open_regular_file(path, "gust file")?;
        let name = path.display().to_string();
        let mut text = String::new();
        crate::input::DeadlineReader::new(file)
            .take(MAX_GUST_BYTES + 1)
            .read_to_string(&mut text)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::InvalidData => EmaError::Gust(GustFileError::Unreadable {
                    file: name.clone(),
                    line: 0,
                    reason: "not UTF-8 text".into(),
                }),
                _ => EmaError::Io {
                    path: format!("gust file {name}"),
                    source: e,
                },
            })?;
        if text.len() as u64 > MAX_GUST_BYTES {
            return Err(EmaError::Gust(GustFileError::TooLarge {
                file: name,
                limit: format!("{MAX_GUST_BYTES} bytes"),
            }));
        }
        let mut gust = Self::from_csv_str(&text, &name)?;
        gust.path = Some(path.to_path_buf());
        Ok(gust)
    }

    /// The file it was read from ([`Gust::from_path`]), or `None` for a table.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// The force `time_since_onset` s after the onset, N (the first value before the first row,
    /// the last after the last).
    #[inline]
    pub fn force_at(&self, time_since_onset: f64) -> f64 {
        self.table.value_and_rate(time_since_onset).0
    }

    /// The force at the onset itself, N: the jump the solver must know about when not zero.
    pub fn initial_force(&self) -> f64 {
        self.force_at(0.0)
    }

    /// The largest |force|, N.
    pub fn peak_force(&self) -> f64 {
        self.table
            .positions()
            .iter()
            .fold(0.0, |peak: f64, f| peak.max(f.abs()))
    }

    /// The rows' times from the onset, s.
    pub fn times(&self) -> &[f64] {
        self.table.times()
    }

    /// The rows' forces, N.
    pub fn forces(&self) -> &[f64] {
        self.table.positions()
    }

    /// Where it came from (the file, or `(table)`).
    pub fn source(&self) -> &str {
        &self.source
    }
}

/// The units a gust file's time column may name, with their factor to s.
const TIME_UNITS: &[(&str, f64)] = &[("s", 1.0), ("ms", 1e-3)];
/// The units its force column may name, with their factor to N.
const FORCE_UNITS: &[(&str, f64)] = &[("n", 1.0), ("kn", 1e3)];

/// The factor of the unit a header cell names last, after its quantity (`time_ms`,
/// `force (kN)`, `time_from_onset_s`; none: `default`), or `None` for a unit not in `units`.
fn column_unit(name: &str, units: &[(&str, f64)], default: &str) -> Option<f64> {
    let lower = name.to_ascii_lowercase();
    let unit = lower
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .skip(1)
        .last()
        .unwrap_or(default);
    units.iter().find(|(u, _)| *u == unit).map(|(_, f)| *f)
}

fn check_row(
    file: &str,
    line: u64,
    time: f64,
    force: f64,
    previous: Option<f64>,
) -> Result<(), GustFileError> {
    let file = file.to_owned();
    for (column, value) in [("time_s", time), ("force_n", force)] {
        if !value.is_finite() {
            return Err(GustFileError::NotFinite {
                file,
                line,
                column,
                value: format_number(value),
            });
        }
    }
    if time < 0.0 {
        return Err(GustFileError::NegativeTime { file, line, time });
    }
    if let Some(previous) = previous.filter(|&p| time <= p) {
        return Err(GustFileError::TimeNotIncreasing {
            file,
            line,
            time,
            previous,
        });
    }
    if force.abs() > MAX_GUST_FORCE_N {
        return Err(GustFileError::ForceOutOfRange { file, line, force });
    }
    Ok(())
}

/// At most 60 characters of `text`, control characters escaped, for quoting the file's text.
fn shorten(text: &str) -> String {
    let escaped: String = text.chars().flat_map(char::escape_default).collect();
    match escaped.char_indices().nth(60) {
        Some((cut, _)) => format!("{}…", &escaped[..cut]),
        None => escaped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Gust, GustFileError> {
        Gust::from_csv_str(text, "g.csv")
    }

    #[test]
    fn interpolates_linearly_and_holds_its_ends() {
        let g = parse("time_s,force_n\n0.1,1000\n0.3,-1000\n").unwrap();
        assert_eq!(g.force_at(0.0), 1000.0);
        assert_eq!(g.force_at(0.2), 0.0);
        assert_eq!(g.force_at(0.25), -500.0);
        assert_eq!(g.force_at(5.0), -1000.0);
        assert_eq!(g.initial_force(), 1000.0);
        assert_eq!(g.peak_force(), 1000.0);
    }

    #[test]
    fn bad_files_name_the_file_line_column_and_value() {
        let cases: [(&str, GustFileError); 8] = [
            (
                "",
                GustFileError::Empty {
                    file: "g.csv".into(),
                },
            ),
            (
                "time_s,position_mm\n0,1\n1,2\n",
                GustFileError::Header {
                    file: "g.csv".into(),
                    line: 1,
                    found: "time_s,position_mm".into(),
                },
            ),
            (
                "time_s,force_n\n0,1\n1\n",
                GustFileError::Columns {
                    file: "g.csv".into(),
                    line: 3,
                    found: 1,
                },
            ),
            (
                "time_s,force_n\n0,1\n1,abc\n",
                GustFileError::NotANumber {
                    file: "g.csv".into(),
                    line: 3,
                    column: "force_n",
                    value: "abc".into(),
                },
            ),
            (
                "time_s,force_n\n0,1\nNaN,2\n",
                GustFileError::NotFinite {
                    file: "g.csv".into(),
                    line: 3,
                    column: "time_s",
                    value: "NaN".into(),
                },
            ),
            (
                "time_s,force_n\n0,1\n0.5,2\n0.5,3\n",
                GustFileError::TimeNotIncreasing {
                    file: "g.csv".into(),
                    line: 4,
                    time: 0.5,
                    previous: 0.5,
                },
            ),
            (
                "time_s,force_n\n-0.1,1\n0.5,2\n",
                GustFileError::NegativeTime {
                    file: "g.csv".into(),
                    line: 2,
                    time: -0.1,
                },
            ),
            (
                "time_s,force_n\n0,1\n",
                GustFileError::TooFewRows {
                    file: "g.csv".into(),
                    found: 1,
                },
            ),
        ];
        for (text, expected) in cases {
            assert_eq!(parse(text).unwrap_err(), expected, "{text:?}");
        }
        let message = parse("time_s,force_n\n0,1\n1,inf\n")
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("g.csv") && message.contains("line 3") && message.contains("force_n"),
            "{message}"
        );
        let message = parse("time_s,force_n\n0,1\n1,2e8\n")
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("line 3") && message.contains("2e8"),
            "{message}"
        );
    }

    #[test]
    fn a_header_that_names_its_units_is_read_in_them_or_refused() {
        let si = parse("time_s,force_n\n0,0\n0.1,2000\n").unwrap();
        for header in [
            "time_ms,force_kN",
            "Time (ms),Force [kN]",
            "time_from_onset_ms,force_kn",
        ] {
            let scaled = parse(&format!("{header}\n0,0\n100,2\n")).unwrap();
            assert_eq!(scaled.times(), si.times(), "{header}");
            assert_eq!(scaled.forces(), si.forces(), "{header}");
        }
        for (header, column) in [
            ("time_min,force_n", "time_min"),
            ("time_s,force_lbf", "force_lbf"),
        ] {
            let error = parse(&format!("{header}\n0,0\n1,2\n")).unwrap_err();
            assert!(
                matches!(&error, GustFileError::Unit { column: c, line: 1, .. } if c == column),
                "{error}"
            );
            assert!(error.to_string().contains("names a unit that is not read"));
        }
        // The force limit applies to the value in N.
        let error = parse("time_s,force_kn\n0,0\n1,2e4\n").unwrap_err();
        assert!(error.to_string().contains("2e7"), "{error}");
    }

    #[test]
    fn tables_are_checked_as_files_are() {
        assert!(Gust::new(vec![0.0, 1.0], vec![0.0, 1.0]).is_ok());
        assert!(matches!(
            Gust::new(vec![0.0, 0.0], vec![0.0, 1.0]),
            Err(GustFileError::TimeNotIncreasing { line: 2, .. })
        ));
        assert!(matches!(
            Gust::new(vec![0.0], vec![0.0]),
            Err(GustFileError::TooFewRows { .. })
        ));
    }
}
