//! The errors of the reference system: bad parameters, bad files, failed solves.

use ema_solver::ParameterError;
use ema_solver::integrate::SolverError;
use thiserror::Error;

/// Everything that can go wrong while setting up or running the reference EMA.
#[derive(Debug, Error)]
pub enum EmaError {
    /// A parameter outside its allowed range.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// A key that the parameter set does not have.
    #[error("unknown parameter `{key}`{}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    UnknownKey {
        /// The key given.
        key: String,
        /// The nearest valid key.
        suggestion: Option<String>,
    },
    /// A `--set KEY=VALUE` that cannot be applied.
    #[error("cannot apply `{setting}`: {reason}")]
    Setting {
        /// The setting as given.
        setting: String,
        /// Why.
        reason: String,
    },
    /// A TOML document that does not parse or does not fit the parameter set.
    #[error("parameter file: {message}")]
    Toml {
        /// The parser's message, with line and column where known.
        message: String,
    },
    /// A command-profile file that cannot be used.
    #[error("command profile{}: line {line}: {reason}", source_name.as_ref().map(|s| format!(" {s}")).unwrap_or_default())]
    Profile {
        /// File name, where there is one.
        source_name: Option<String>,
        /// 1-based line number in the file (0 when the problem is the file as a whole).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The solver failed.
    #[error("simulation failed: {0}")]
    Solver(#[from] SolverError),
    /// An option of a scenario or analysis out of range.
    #[error("option `{name}` = {value} is out of range: allowed {allowed}")]
    InvalidOption {
        /// The option.
        name: String,
        /// Its value.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A linear analysis failed.
    #[error("linear analysis: {0}")]
    Linear(#[from] ema_solver::linear::LinearError),
    /// Writing CSV output failed.
    #[error("writing CSV: {0}")]
    Csv(#[from] csv::Error),
}
