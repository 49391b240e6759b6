//! The errors of the reference system: bad parameters, bad files, failed solves.
//!
//! Every message names what is wrong (the parameter's dotted key, the file and line, the
//! option), the value given and what is allowed, on one line. Numbers are printed compactly
//! ([`format_number`]) so that `1e-300` does not become three hundred zeros.

use ema_solver::ParameterError;
use ema_solver::integrate::SolverError;
use thiserror::Error;

pub use crate::number_format::{format_distinct, format_number};
pub use crate::parameter_layout::SECTIONS;

/// `a ± bi` for an eigenvalue, 1/s.
pub fn eigenvalue_text(re: f64, im: f64) -> String {
    if im == 0.0 {
        format_number(re)
    } else {
        format!("{} ± {}i", format_number(re), format_number(im.abs()))
    }
}

/// "1 pole", "2 poles", …, from the imaginary parts of the unstable eigenvalues, counting a
/// complex pair (given by its `Im λ > 0` member) as two.
pub fn count_poles(imaginary_parts: impl Iterator<Item = f64>) -> String {
    let count: usize = imaginary_parts
        .map(|im| if im == 0.0 { 1 } else { 2 })
        .sum();
    if count == 1 {
        "1 pole".to_owned()
    } else {
        format!("{count} poles")
    }
}

/// The name among `candidates` nearest to `name`, when it is a likely typo of it.
pub use ema_solver::names::nearest_name as nearest;

/// Everything that can go wrong while setting up or running the reference EMA.
#[derive(Debug, Error)]
pub enum EmaError {
    /// A parameter outside its allowed range.
    #[error(
        "parameter `{}` = {} is out of range: allowed {}",
        .0.key,
        format_number(.0.value),
        .0.allowed.trim_end()
    )]
    Parameter(#[from] ParameterError),
    /// A key that the parameter set does not have.
    #[error("{}", unknown_key_message(key, suggestion.as_deref()))]
    UnknownKey {
        /// The key given.
        key: String,
        /// The nearest valid key, when one is close enough to be a likely typo.
        suggestion: Option<String>,
    },
    /// A `KEY=VALUE` setting (or a key of a parameter file) that cannot be applied: no `=`,
    /// an empty value, a value of the wrong type, a name that is not one of the choices.
    #[error("cannot apply `{}`: {}", shown(setting), one_line(reason))]
    Setting {
        /// The setting as given.
        setting: String,
        /// Why.
        reason: String,
    },
    /// A TOML document that does not parse (the message carries the parser's reason).
    #[error("invalid TOML: {}", one_line(message))]
    Toml {
        /// The parser's message.
        message: String,
    },
    /// An error in a parameter file or TOML document, with where it is: the file (when there
    /// is one) and the 1-based line and column (when the error belongs to one place).
    #[error(
        "parameter file{}{}: {error}",
        path.as_ref().map(|p| format!(" {}", shown(p))).unwrap_or_default(),
        location(*line, *column)
    )]
    ParameterFile {
        /// The file, when the document came from one.
        path: Option<String>,
        /// 1-based line of the offending key or syntax error.
        line: Option<usize>,
        /// 1-based column (in characters) on that line.
        column: Option<usize>,
        /// What is wrong there.
        #[source]
        error: Box<EmaError>,
    },
    /// An error in a model file, with where it is: the file (when there is one), the 1-based
    /// line and column, and the key (its path in the document, `part[3].surface`).
    #[error(
        "model file{}{}{}: {error}",
        path.as_ref().map(|p| format!(" {}", shown(p))).unwrap_or_default(),
        location(*line, *column),
        if key.is_empty() { String::new() } else { format!(", `{}`", shown(key)) }
    )]
    ModelFile {
        /// The file, when the document came from one.
        path: Option<String>,
        /// 1-based line of the offending key.
        line: Option<usize>,
        /// 1-based column (in characters) on that line.
        column: Option<usize>,
        /// The key's path in the document (`part[3].surface`; empty for the document).
        key: String,
        /// What is wrong there.
        #[source]
        error: Box<EmaError>,
    },
    /// A command-profile file that cannot be used.
    #[error(
        "command profile{}{}: {}",
        source_name.as_ref().map(|s| format!(" {}", shown(s))).unwrap_or_default(),
        if *line > 0 { format!(": line {line}") } else { String::new() },
        one_line(reason)
    )]
    Profile {
        /// File name, where there is one.
        source_name: Option<String>,
        /// 1-based line number in the file (0 when the problem is the file as a whole).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A measured trace that cannot be fitted to (`crate::calibration::trace`): where (the
    /// file, its 1-based line or the row, the column) and why.
    #[error(
        "trace{}{}{}: {}",
        source_name.as_ref().map(|s| format!(" {}", shown(s))).unwrap_or_default(),
        location.as_ref().map(|l| format!(", {l}")).unwrap_or_default(),
        column.as_ref().map(|c| format!(", column `{}`", shown(c))).unwrap_or_default(),
        one_line(reason)
    )]
    Trace {
        /// File name, where there is one.
        source_name: Option<String>,
        /// `line N` of a file, `row N` of arrays (0-based), when the problem is in one.
        location: Option<String>,
        /// The column, when the problem is in one.
        column: Option<String>,
        /// What is wrong, and what is allowed.
        reason: String,
    },
    /// The solver failed: a budget was spent, the step size underflowed or a state became
    /// non-finite. The message says which, when, and in which state.
    #[error("simulation failed: {}", solver_message(.0))]
    Solver(#[from] SolverError),
    /// A run whose state left every plausible bound ([`crate::sanity::state_bounds`]): a
    /// numerical divergence (a step too large for the method), not a result.
    #[error(
        "simulation diverged: state `{}` = {} {unit} at t = {} s, beyond the plausible bound \
         of {} {unit} ({}); a smaller step or the stiff method (rosenbrock) may help",
        shown(state),
        format_number(*value),
        format_number(*time),
        format_number(*bound),
        one_line(basis)
    )]
    Diverged {
        /// The state.
        state: String,
        /// When it crossed its bound, s.
        time: f64,
        /// Its value there, SI.
        value: f64,
        /// The bound, SI.
        bound: f64,
        /// The state's unit.
        unit: &'static str,
        /// What the bound is made of.
        basis: String,
    },
    /// Margins asked of a loop that is unstable closed: they mean nothing there.
    #[error(
        "the closed {} is unstable: {} with Re λ > 0 ({} 1/s), so gain and phase margins are \
         not meaningful (see the closed-loop modes)",
        shown(loop_name),
        count_poles(poles.iter().map(|p| p.1)),
        poles.iter().map(|p| eigenvalue_text(p.0, p.1)).collect::<Vec<_>>().join(", ")
    )]
    UnstableLoop {
        /// The loop (`position loop`, `position loop of left`).
        loop_name: String,
        /// Its growing eigenvalues `(Re, Im)`, 1/s (a complex pair by its `Im > 0` member).
        poles: Vec<(f64, f64)>,
    },
    /// A computed result that is not a finite number.
    #[error(
        "result `{}` is not finite ({}): it is beyond the floating-point range, so there is \
         no result to report",
        shown(quantity),
        format_number(*value)
    )]
    NonFiniteResult {
        /// The quantity, by its reported name.
        quantity: String,
        /// Its value (NaN or ±inf).
        value: f64,
    },
    /// An option of a scenario or analysis out of range.
    #[error(
        "option `{}` = {} is out of range: allowed {}",
        shown(name),
        shown(value),
        one_line(allowed)
    )]
    InvalidOption {
        /// The option.
        name: String,
        /// Its value.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {}", shown(path), one_line(&source.to_string()))]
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
    /// A gust file that cannot be used (`crate::gust`).
    #[error("{0}")]
    Gust(#[from] crate::gust::GustFileError),
    /// Declaring, evaluating or linearising a model failed (a name it does not have, a point
    /// where it is not differentiable, …).
    #[error("model: {0}")]
    Model(ema_solver::model::ModelError),
}

impl From<ema_solver::model::ModelError> for EmaError {
    /// A parameter error stays a parameter error (with its scoped key); a linear-analysis error
    /// stays one; the rest are model errors.
    fn from(error: ema_solver::model::ModelError) -> Self {
        use ema_solver::model::ModelError;
        match error {
            ModelError::Parameter(p) => EmaError::Parameter(p),
            ModelError::Linear(l) => EmaError::Linear(l),
            other => EmaError::Model(other),
        }
    }
}

impl EmaError {
    /// The error itself, with any [`EmaError::ParameterFile`] location wrapper removed: what a
    /// caller matches on to learn the kind of problem.
    pub fn root(&self) -> &EmaError {
        match self {
            EmaError::ParameterFile { error, .. } | EmaError::ModelFile { error, .. } => {
                error.root()
            }
            other => other,
        }
    }

    /// The same error with the parameter keys it names in the scope `scope` (`right` makes
    /// `prsm.lead` into `right.prsm.lead`); unchanged for the empty scope.
    pub fn scoped(self, scope: &str) -> Self {
        if scope.is_empty() {
            return self;
        }
        let prefixed = |key: &str| {
            if key.starts_with(&format!("{scope}.")) {
                key.to_owned()
            } else {
                format!("{scope}.{key}")
            }
        };
        match self {
            EmaError::Parameter(p) => EmaError::Parameter(ParameterError {
                key: prefixed(&p.key),
                ..p
            }),
            EmaError::UnknownKey { key, suggestion } => EmaError::UnknownKey {
                key: prefixed(&key),
                suggestion: suggestion.map(|s| prefixed(&s)),
            },
            EmaError::Setting { setting, reason } => EmaError::Setting {
                setting: prefixed(&setting),
                reason,
            },
            EmaError::Model(ema_solver::model::ModelError::Parameter(p)) => {
                EmaError::Parameter(ParameterError {
                    key: prefixed(&p.key),
                    ..p
                })
            }
            // An option named by a parameter key (`thermal.enabled`).
            EmaError::InvalidOption {
                name,
                value,
                allowed,
            } if SECTIONS.iter().any(|s| name.starts_with(&format!("{s}."))) => {
                EmaError::InvalidOption {
                    name: prefixed(&name),
                    value,
                    allowed,
                }
            }
            other => other,
        }
    }

    /// The solver's error, when the run failed in the solver.
    pub fn solver_error(&self) -> Option<&SolverError> {
        match self.root() {
            EmaError::Solver(error) => Some(error),
            _ => None,
        }
    }
}

/// User text for a message: control characters (a newline in a quoted TOML key, in a `--set`
/// argument, in a CSV cell) escaped so that the message stays on one line, and at most 120
/// characters.
pub fn shown(text: &str) -> String {
    escaped(text, 120)
}

/// A message part on one line: control characters escaped, at most 2000 characters.
fn one_line(text: &str) -> String {
    escaped(text, 2000)
}

fn escaped(text: &str, max_chars: usize) -> String {
    let mut out = String::with_capacity(text.len().min(max_chars + 8));
    for (count, c) in text.chars().enumerate() {
        if count == max_chars {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

fn location(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(line), Some(column)) => format!(", line {line}, column {column}"),
        (Some(line), None) => format!(", line {line}"),
        _ => String::new(),
    }
}

fn unknown_key_message(key: &str, suggestion: Option<&str>) -> String {
    if SECTIONS.contains(&key) {
        return format!(
            "`{key}` is a section, not a parameter: give SECTION.FIELD, such as `{key}.{}` \
             (`ema params` lists the section's keys)",
            first_field(key)
        );
    }
    format!(
        "unknown parameter `{}`{}",
        shown(key),
        unknown_key_hint(suggestion)
    )
}

/// The first field of `section`, for an example.
fn first_field(section: &str) -> &'static str {
    crate::parameter_layout::sections()
        .iter()
        .find(|(name, _)| *name == section)
        .and_then(|(_, fields)| fields.first().map(|declaration| declaration.key))
        .unwrap_or("FIELD")
}

fn unknown_key_hint(suggestion: Option<&str>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => format!(
            ": keys are SECTION.FIELD with SECTION one of {} (`ema params` lists every key)",
            SECTIONS.join(", ")
        ),
    }
}

/// The solver's message with compact numbers; which limit was hit is in the first words.
fn solver_message(error: &SolverError) -> String {
    let n = |v: f64| format_number(v);
    match error {
        SolverError::StepSizeUnderflow { time, step, state } => format!(
            "step size underflow at t = {} s: the step {} s needed for the tolerances is too \
             small to resolve; the error is dominated by state `{state}`",
            n(*time),
            n(*step)
        ),
        SolverError::NonFiniteState { time, step, state } => format!(
            "non-finite value in state `{state}` at t = {} s (step {} s)",
            n(*time),
            n(*step)
        ),
        SolverError::StepBudgetExceeded {
            time,
            step,
            max_steps,
        } if is_round_off_stall(error) => format!(
            "step size underflow at t = {} s: the step {} s is at the round-off of t, so the \
             run could not advance (it stopped when the step budget of {max_steps} steps ran \
             out)",
            n(*time),
            n(*step)
        ),
        SolverError::StepBudgetExceeded {
            time,
            step,
            max_steps,
        } => format!(
            "step budget of {max_steps} steps exceeded at t = {} s (last step {} s)",
            n(*time),
            n(*step)
        ),
        SolverError::WallClockExceeded {
            time,
            step,
            limit_s,
        } => format!(
            "wall-clock budget of {} s exceeded at t = {} s (last step {} s)",
            n(*limit_s),
            n(*time),
            n(*step)
        ),
        SolverError::Interrupted { time, step } => format!(
            "interrupted at t = {} s (last step {} s)",
            n(*time),
            n(*step)
        ),
        SolverError::InvalidOption {
            name,
            value,
            allowed,
        } => format!(
            "solver option `{name}` = {} is out of range: allowed {allowed}",
            n(*value)
        ),
        other => other.to_string(),
    }
}

/// The solver's step-budget error when the last step had shrunk to the round-off of the time
/// reached: then the run was not short of steps, it could not advance.
pub fn is_round_off_stall(error: &SolverError) -> bool {
    match error {
        SolverError::StepBudgetExceeded { time, step, .. } => {
            *step <= ROUND_OFF_STEPS * f64::EPSILON * time.abs().max(f64::MIN_POSITIVE)
        }
        _ => false,
    }
}

/// A step within this many units of round-off of `t` cannot advance the run in any useful way.
const ROUND_OFF_STEPS: f64 = 16.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn user_text_stays_on_one_line() {
        let error = EmaError::UnknownKey {
            key: "a\nb".into(),
            suggestion: None,
        };
        assert!(!error.to_string().contains('\n'));
        assert!(error.to_string().contains("a\\nb"));
        assert_eq!(shown(&"x".repeat(500)).chars().count(), 121);
    }

    #[test]
    fn located_errors_name_file_line_and_column_and_unwrap_to_the_root() {
        let error = EmaError::ParameterFile {
            path: Some("p.toml".into()),
            line: Some(3),
            column: Some(1),
            error: Box::new(EmaError::UnknownKey {
                key: "prsm.clearence".into(),
                suggestion: Some("prsm.clearance".into()),
            }),
        };
        assert_eq!(
            error.to_string(),
            "parameter file p.toml, line 3, column 1: unknown parameter `prsm.clearence` \
             (did you mean `prsm.clearance`?)"
        );
        assert!(matches!(error.root(), EmaError::UnknownKey { .. }));
        assert!(error.solver_error().is_none());
    }

    #[test]
    fn solver_messages_say_which_limit() {
        let error = EmaError::from(SolverError::StepBudgetExceeded {
            time: 5e-294,
            step: 1e-300,
            max_steps: 10,
        });
        assert_eq!(
            error.to_string(),
            "simulation failed: step budget of 10 steps exceeded at t = 5e-294 s (last step \
             1e-300 s)"
        );
        assert!(error.solver_error().is_some());
    }

    #[test]
    fn a_step_at_the_round_off_of_t_is_a_stall() {
        let stall = SolverError::StepBudgetExceeded {
            time: 0.1,
            step: 1e-17,
            max_steps: 10,
        };
        assert!(is_round_off_stall(&stall));
        let short = SolverError::StepBudgetExceeded {
            time: 0.1,
            step: 1e-6,
            max_steps: 10,
        };
        assert!(!is_round_off_stall(&short));
    }
}
