//! A measured trace: time, the inputs that drove the rig and the channels measured, as read
//! from a CSV file or given as arrays, checked before anything runs.
//!
//! A trace is a header and rows: `time_s` first (or `time`, as `ema simulate --out` writes it,
//! so that a simulated trace reads back as it is; strictly increasing, finite), then one
//! column per input of the model that the trace drives (`position_command` in m,
//! `external_force` in N; linear between rows), then every measured channel, named as
//! `ema simulate --out` names it (`rod_position`, `motor_current`, `transmission_force`), SI
//! units. Which column is an input and which a channel is decided against a model
//! ([`Trace::columns_for`]): a name the model has neither as an input nor as a quantity is
//! refused with the nearest it has.

use crate::error::{EmaError, format_number, shown};
use crate::input::{csv_error_reason, limited_csv_reader, next_record};
use ema_solver::model::{Model, Quantity};
use std::io::Read;

/// Most data rows a trace may have: an hour at 1 kHz; a larger file is refused at the row
/// over the limit.
pub const MAX_TRACE_ROWS: usize = 3_600_000;
/// Most bytes read from a trace file (512 MiB).
pub const MAX_TRACE_BYTES: u64 = 512 << 20;
/// The name of the time column, the first of every trace.
pub const TIME_COLUMN: &str = "time_s";
/// The time column's name in what `ema simulate --out` writes, read as [`TIME_COLUMN`].
pub const SIMULATION_TIME_COLUMN: &str = "time";

/// One column of a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceColumn {
    /// Its header.
    pub name: String,
    /// Its values, one per row, SI.
    pub values: Vec<f64>,
}

/// A measured trace, checked: at least two rows, times strictly increasing, every value
/// finite, every column named once (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    source_name: Option<String>,
    times: Vec<f64>,
    columns: Vec<TraceColumn>,
}

/// Where a problem of a trace is: a line of its file, or a row of its arrays.
#[derive(Debug, Clone, Copy)]
enum Row {
    Line(u64),
    Index(usize),
}

impl Row {
    fn text(self) -> String {
        match self {
            Row::Line(line) => format!("line {line}"),
            Row::Index(index) => format!("row {index}"),
        }
    }
}

/// How the columns of a trace serve a model.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceRoles {
    /// The columns that drive the model's inputs: (column index, input index).
    pub inputs: Vec<(usize, usize)>,
    /// The measured channels: (column index, the model's quantity).
    pub channels: Vec<(usize, Quantity)>,
}

impl Trace {
    /// A trace from its time column and its other columns (name, values), as Python or a
    /// program gives them.
    ///
    /// # Errors
    /// [`EmaError::Trace`] naming the column and the 0-based row: fewer than two rows,
    /// columns of unequal length, a time that does not increase, a value that is not finite,
    /// a column named twice or named like the time.
    pub fn from_columns(
        times: Vec<f64>,
        columns: Vec<(String, Vec<f64>)>,
    ) -> Result<Self, EmaError> {
        let columns: Vec<TraceColumn> = columns
            .into_iter()
            .map(|(name, values)| TraceColumn { name, values })
            .collect();
        for column in &columns {
            if column.values.len() != times.len() {
                return Err(Self::error(
                    None,
                    None,
                    Some(&column.name),
                    format!(
                        "{} values where the time has {}: every column needs one per row",
                        column.values.len(),
                        times.len()
                    ),
                ));
            }
        }
        Self::checked(None, times, columns, Row::Index)
    }

    /// Reads a trace from CSV text (see the module documentation); `source_name` names it in
    /// messages. Streamed within [`MAX_TRACE_ROWS`] rows and [`MAX_TRACE_BYTES`] bytes.
    ///
    /// # Errors
    /// [`EmaError::Trace`] with the 1-based line and the column: no header, a first column
    /// that is not `time_s`, an empty or repeated header, a row of the wrong width, a cell
    /// that is not a number or not finite, a time that does not increase, fewer than two
    /// rows, a file beyond the limits.
    pub fn from_csv_reader<R: Read>(
        reader: R,
        source_name: Option<&str>,
    ) -> Result<Self, EmaError> {
        let source = source_name.map(str::to_owned);
        let bad = |line: u64, column: Option<&str>, reason: String| {
            Self::error(source.as_deref(), Some(Row::Line(line)), column, reason)
        };
        let csv_error = |fallback: u64, what: &str, e: &csv::Error| {
            let (line, reason) = csv_error_reason(fallback, e);
            bad(line, None, format!("{what}: {reason}"))
        };
        let mut csv_reader = limited_csv_reader(reader, MAX_TRACE_BYTES);
        let header = csv_reader
            .headers()
            .map_err(|e| csv_error(1, "unreadable header", &e))?
            .clone();
        let header_line = header.position().map_or(1, |p| p.line());
        if header.iter().all(str::is_empty) {
            return Err(bad(
                header_line,
                None,
                format!(
                    "the trace is empty: expected a header `{TIME_COLUMN},<inputs>,<channels>` \
                     and at least two rows"
                ),
            ));
        }
        let names: Vec<String> = header.iter().map(str::to_owned).collect();
        Self::checked_header(source.as_deref(), names.first().map(String::as_str))?;
        let width = names.len();
        let mut times = Vec::new();
        let mut lines: Vec<u64> = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); width.saturating_sub(1)];
        let mut record = csv::StringRecord::new();
        let mut last_line = header_line;
        while let Some(line) = next_record(&mut csv_reader, &mut record, &mut last_line)
            .map_err(|(at, e)| csv_error(at, "unreadable row", &e))?
        {
            lines.push(line);
            if record.len() != width {
                return Err(bad(
                    line,
                    None,
                    format!(
                        "{} cells where the header has {width} columns",
                        record.len()
                    ),
                ));
            }
            if times.len() >= MAX_TRACE_ROWS {
                return Err(bad(
                    line,
                    None,
                    format!("more than {MAX_TRACE_ROWS} data rows, the limit for a trace"),
                ));
            }
            for (i, text) in record.iter().enumerate() {
                let value: f64 = text.parse().map_err(|_| {
                    bad(
                        line,
                        names.get(i).map(String::as_str),
                        format!("`{}` is not a number", shown(text)),
                    )
                })?;
                if i == 0 {
                    times.push(value);
                } else if let Some(column) = values.get_mut(i - 1) {
                    column.push(value);
                }
            }
        }
        let columns = names
            .iter()
            .skip(1)
            .cloned()
            .zip(values)
            .map(|(name, values)| TraceColumn { name, values })
            .collect();
        Self::checked(source, times, columns, |row| {
            Row::Line(lines.get(row).copied().unwrap_or(0))
        })
    }

    /// Reads a trace file: a regular file only, within [`crate::input::MAX_READ_SECONDS`].
    ///
    /// # Errors
    /// As [`Trace::from_csv_reader`]; the file cannot be opened or is not a regular file.
    pub fn from_path(path: &std::path::Path) -> Result<Self, EmaError> {
        let file = crate::input::open_regular_file(path, "trace")?;
        Self::from_csv_reader(
            std::io::BufReader::new(crate::input::DeadlineReader::new(file)),
            Some(&path.display().to_string()),
        )
    }

    fn error(
        source: Option<&str>,
        row: Option<Row>,
        column: Option<&str>,
        reason: String,
    ) -> EmaError {
        EmaError::Trace {
            source_name: source.map(str::to_owned),
            location: row.map(Row::text),
            column: column.map(str::to_owned),
            reason,
        }
    }

    fn checked_header(source: Option<&str>, first: Option<&str>) -> Result<(), EmaError> {
        match first {
            Some(TIME_COLUMN | SIMULATION_TIME_COLUMN) => Ok(()),
            other => Err(Self::error(
                source,
                Some(Row::Line(1)),
                other,
                format!(
                    "the first column must be `{TIME_COLUMN}` (time in s; or \
                     `{SIMULATION_TIME_COLUMN}`, as `ema simulate --out` writes it)"
                ),
            )),
        }
    }

    /// The checks every trace passes, its rows located by `row`.
    fn checked(
        source: Option<String>,
        times: Vec<f64>,
        columns: Vec<TraceColumn>,
        row: impl Fn(usize) -> Row,
    ) -> Result<Self, EmaError> {
        let source_ref = source.as_deref();
        let bad = |at: Option<Row>, column: Option<&str>, reason: String| {
            Self::error(source_ref, at, column, reason)
        };
        if times.len() < 2 {
            return Err(bad(
                None,
                None,
                format!(
                    "{} data rows: a trace needs at least two (a header and rows of \
                     `{TIME_COLUMN}`, inputs and channels)",
                    times.len()
                ),
            ));
        }
        if columns.is_empty() {
            return Err(bad(
                None,
                None,
                "no column beside the time: give the inputs that drove the rig and at least \
                 one measured channel"
                    .into(),
            ));
        }
        for (k, column) in columns.iter().enumerate() {
            if column.name.is_empty() {
                return Err(bad(
                    None,
                    None,
                    format!("column {} has an empty header", k + 2),
                ));
            }
            if [TIME_COLUMN, SIMULATION_TIME_COLUMN].contains(&column.name.as_str())
                || columns[..k].iter().any(|c| c.name == column.name)
            {
                return Err(bad(
                    None,
                    Some(&column.name),
                    "named twice: every column of a trace has its own name".into(),
                ));
            }
        }
        for (i, &t) in times.iter().enumerate() {
            if !t.is_finite() {
                return Err(bad(
                    Some(row(i)),
                    Some(TIME_COLUMN),
                    format!("time {} is not finite", format_number(t)),
                ));
            }
            if i > 0 && t <= times[i - 1] {
                return Err(bad(
                    Some(row(i)),
                    Some(TIME_COLUMN),
                    format!(
                        "time {} s does not increase (previous {} s): times must be strictly \
                         increasing",
                        format_number(t),
                        format_number(times[i - 1])
                    ),
                ));
            }
        }
        for column in &columns {
            if let Some(i) = column.values.iter().position(|v| !v.is_finite()) {
                return Err(bad(
                    Some(row(i)),
                    Some(&column.name),
                    format!(
                        "value {} is not finite: every value of a trace must be a finite \
                         number (drop or interpolate the missing samples)",
                        format_number(column.values[i])
                    ),
                ));
            }
        }
        Ok(Self {
            source_name: source,
            times,
            columns,
        })
    }

    /// Where it came from (a file name), if anywhere.
    pub fn source_name(&self) -> Option<&str> {
        self.source_name.as_deref()
    }

    /// Its times, s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Its columns beside the time.
    pub fn columns(&self) -> &[TraceColumn] {
        &self.columns
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&TraceColumn> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// Its first and last time, s.
    pub fn span(&self) -> (f64, f64) {
        (
            self.times.first().copied().unwrap_or(0.0),
            self.times.last().copied().unwrap_or(0.0),
        )
    }

    /// Which columns drive `model`'s inputs and which are quantities of it (every column).
    ///
    /// # Errors
    /// [`EmaError::Trace`] for a column the model has neither as an input nor as a quantity,
    /// with the nearest name it has.
    pub fn roles(&self, model: &Model) -> Result<TraceRoles, EmaError> {
        let bad = |column: &str, reason: String| {
            Self::error(self.source_name.as_deref(), None, Some(column), reason)
        };
        let mut inputs = Vec::new();
        let mut channels = Vec::new();
        for (k, column) in self.columns.iter().enumerate() {
            match model.quantity(&column.name) {
                Ok(Quantity::Input(i)) => inputs.push((k, i)),
                Ok(quantity) => channels.push((k, quantity)),
                Err(_) => {
                    let nearest = ema_solver::names::nearest_name(&column.name, model.names());
                    return Err(bad(
                        &column.name,
                        format!(
                            "the model has no input or quantity of this name{}: a column is \
                             an input ({}) or a channel named as `ema simulate --out` names it",
                            nearest
                                .map(|n| format!(" (did you mean `{n}`?)"))
                                .unwrap_or_default(),
                            model.input_names().join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(TraceRoles { inputs, channels })
    }

    /// Which columns drive `model`'s inputs and which are measured channels of it, the
    /// channels restricted to `selected` when it is not empty.
    ///
    /// # Errors
    /// [`EmaError::Trace`] for a column the model has neither as an input nor as a quantity,
    /// and for a selected channel the trace has no column for (each with the nearest name);
    /// a trace with no channel left.
    pub fn columns_for(&self, model: &Model, selected: &[String]) -> Result<TraceRoles, EmaError> {
        let bad = |column: &str, reason: String| {
            Self::error(self.source_name.as_deref(), None, Some(column), reason)
        };
        let TraceRoles {
            inputs,
            mut channels,
        } = self.roles(model)?;
        if !selected.is_empty() {
            for name in selected {
                if !channels.iter().any(|&(k, _)| &self.columns[k].name == name) {
                    let names = channels.iter().map(|&(k, _)| self.columns[k].name.as_str());
                    let nearest = ema_solver::names::nearest_name(name, names.clone());
                    return Err(bad(
                        name,
                        format!(
                            "asked for as a channel, but the trace has no measured column of \
                             this name{}; its channels: {}",
                            nearest
                                .map(|n| format!(" (did you mean `{n}`?)"))
                                .unwrap_or_default(),
                            names.collect::<Vec<_>>().join(", ")
                        ),
                    ));
                }
            }
            channels.retain(|&(k, _)| selected.contains(&self.columns[k].name));
        }
        if channels.is_empty() {
            return Err(Self::error(
                self.source_name.as_deref(),
                None,
                None,
                "no measured channel: every column is an input of the model; add a column \
                 named after a quantity (`rod_position`, `motor_current`, …)"
                    .into(),
            ));
        }
        Ok(TraceRoles { inputs, channels })
    }

    /// The trace as CSV text: the header, then one row per time, every value written so that
    /// it reads back to the bit.
    pub fn to_csv(&self) -> String {
        let mut text = String::from(TIME_COLUMN);
        for column in &self.columns {
            text.push(',');
            text.push_str(&column.name);
        }
        text.push('\n');
        for (i, t) in self.times.iter().enumerate() {
            text.push_str(&format!("{t:e}"));
            for column in &self.columns {
                text.push_str(&format!(",{:e}", column.values[i]));
            }
            text.push('\n');
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Trace, EmaError> {
        Trace::from_csv_reader(text.as_bytes(), Some("t.csv"))
    }

    #[test]
    fn a_trace_reads_back_from_its_csv_to_the_bit() {
        let trace = Trace::from_columns(
            vec![0.0, 1e-3, 2e-3],
            vec![
                ("position_command".into(), vec![0.0, 1.0 / 3.0, 2e-3]),
                ("rod_position".into(), vec![0.0, 1e-7, -0.1]),
            ],
        )
        .unwrap();
        assert_eq!(read(&trace.to_csv()).unwrap().columns(), trace.columns());
        assert_eq!(trace.span(), (0.0, 2e-3));
    }

    #[test]
    fn the_time_column_of_a_simulated_run_reads_as_the_time() {
        let measured = read("time_s,rod_position\n0,1\n1,2\n").unwrap();
        let simulated = read("time,rod_position\n0,1\n1,2\n").unwrap();
        assert_eq!(simulated.columns(), measured.columns());
        assert_eq!(simulated.span(), measured.span());
        let message = read("time,time_s\n0,1\n1,2\n").unwrap_err().to_string();
        assert!(message.contains("named twice"), "{message}");
    }

    #[test]
    fn every_bad_trace_is_refused_naming_where() {
        let cases = [
            ("", "empty"),
            ("time_s,rod_position\n", "0 data rows"),
            ("time_s,rod_position\n0,1\n", "1 data rows"),
            (
                "t,rod_position\n0,1\n1,2\n",
                "first column must be `time_s`",
            ),
            ("time_s,rod_position\n0,1\n0,2\n", "line 3, column `time_s`"),
            (
                "time_s,rod_position\n0,1\n1,NaN\n",
                "line 3, column `rod_position`",
            ),
            ("time_s,rod_position\n0,1\n1,inf\n", "not finite"),
            ("time_s,rod_position\n0,1\n1,x\n", "`x` is not a number"),
            ("time_s,rod_position\n0,1\n1,2,3\n", "3 cells"),
            ("time_s,a,a\n0,1,1\n1,2,2\n", "named twice"),
            ("time_s\n0\n1\n", "no column beside the time"),
        ];
        for (text, expected) in cases {
            let message = read(text).unwrap_err().to_string();
            assert!(message.contains(expected), "{text:?}: {message}");
            assert!(message.contains("t.csv"), "{message}");
        }
        let message = Trace::from_columns(vec![0.0, 1.0], vec![("x".into(), vec![0.0])])
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("1 values where the time has 2"),
            "{message}"
        );
        let message = Trace::from_columns(vec![0.0, 1.0, 0.5], vec![("x".into(), vec![0.0; 3])])
            .unwrap_err()
            .to_string();
        assert!(message.contains("row 2"), "{message}");
    }
}
