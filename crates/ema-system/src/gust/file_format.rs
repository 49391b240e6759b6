//! What a gust file must be (its header, its size and force limits) and what is wrong with
//! one that is not.

use crate::number_format::{format_distinct, format_number};

/// Most data rows a gust file may have (1000 s at 1 ms).
pub const MAX_GUST_ROWS: usize = 1_000_000;
/// Most bytes read from a gust file (64 MiB).
pub const MAX_GUST_BYTES: u64 = 64 << 20;
/// Largest |force| in a gust file, N (10 MN): far beyond any actuator's load, so a larger
/// value is a file in other units.
pub const MAX_GUST_FORCE_N: f64 = 1e7;
/// The header a gust file is expected to have.
pub const GUST_HEADER: &str = "time_s,force_n";

/// What is wrong with a gust file: each names the file, and where there is one the line
/// (1-based, the header is line 1), the column and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GustFileError {
    /// No header, no rows.
    #[error("gust file {file}: empty: expected the header `{GUST_HEADER}` and at least two rows")]
    Empty {
        /// The file.
        file: String,
    },
    /// A header that is not `time…,force…`.
    #[error(
        "gust file {file}: line {line}: the header must be two columns, time in s from the \
         onset and force in N (`{GUST_HEADER}`), found `{found}`"
    )]
    Header {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// The header found.
        found: String,
    },
    /// A header naming a unit that is not read.
    #[error(
        "gust file {file}: line {line}: column `{column}` names a unit that is not read \
         (allowed: {allowed}; none means s and N): convert the file, or name its unit"
    )]
    Unit {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// The header cell.
        column: String,
        /// The units read.
        allowed: String,
    },
    /// A row without its two cells (a column missing, or one too many).
    #[error("gust file {file}: line {line}: expected 2 columns (time_s, force_n), found {found}")]
    Columns {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// Cells on that line.
        found: usize,
    },
    /// A cell that is not a number.
    #[error("gust file {file}: line {line}, column {column}: `{value}` is not a number")]
    NotANumber {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// `time_s` or `force_n`.
        column: &'static str,
        /// The cell.
        value: String,
    },
    /// NaN or infinite.
    #[error("gust file {file}: line {line}, column {column}: `{value}` is not finite")]
    NotFinite {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// `time_s` or `force_n`.
        column: &'static str,
        /// The cell.
        value: String,
    },
    /// A time before the onset.
    #[error(
        "gust file {file}: line {line}, column time_s: {} s is negative: times count from the \
         gust's onset, ≥ 0 s", format_number(*time)
    )]
    NegativeTime {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// The time, s.
        time: f64,
    },
    /// A time not after the one before.
    #[error(
        "gust file {file}: line {line}, column time_s: {} s does not increase (previous {} s)",
        format_distinct(*time, *previous), format_number(*previous)
    )]
    TimeNotIncreasing {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// The time, s.
        time: f64,
        /// The previous row's, s.
        previous: f64,
    },
    /// A force beyond [`MAX_GUST_FORCE_N`].
    #[error(
        "gust file {file}: line {line}, column force_n: {} N is beyond ±{} N, more than any \
         actuator carries (is the file in another unit?)",
        format_distinct(*force, MAX_GUST_FORCE_N), format_number(MAX_GUST_FORCE_N)
    )]
    ForceOutOfRange {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// The force, N.
        force: f64,
    },
    /// Fewer than two rows.
    #[error("gust file {file}: needs at least two data rows, found {found}")]
    TooFewRows {
        /// The file.
        file: String,
        /// Rows found.
        found: usize,
    },
    /// Beyond [`MAX_GUST_ROWS`] or [`MAX_GUST_BYTES`].
    #[error("gust file {file}: larger than the limit of {limit}")]
    TooLarge {
        /// The file.
        file: String,
        /// Which limit.
        limit: String,
    },
    /// Not CSV text.
    #[error("gust file {file}: line {line}: unreadable: {reason}")]
    Unreadable {
        /// The file.
        file: String,
        /// Line.
        line: u64,
        /// Why.
        reason: String,
    },
}
