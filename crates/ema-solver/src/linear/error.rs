//! The one error type of linear analysis, and the small enums it uses to name things.

use std::fmt;

/// Which kind of signal a name or index refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SignalKind {
    /// A state `x`.
    State,
    /// An input `u`.
    Input,
    /// An output `y`.
    Output,
}

impl SignalKind {
    /// The plural noun, for "valid inputs are …" messages.
    fn plural(self) -> &'static str {
        match self {
            Self::State => "states",
            Self::Input => "inputs",
            Self::Output => "outputs",
        }
    }
}

impl fmt::Display for SignalKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::State => "state",
            Self::Input => "input",
            Self::Output => "output",
        })
    }
}

/// One of the four matrices of a state-space model `dx/dt = A x + B u`, `y = C x + D u`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateSpaceMatrix {
    /// `A = ∂f/∂x` (states × states).
    A,
    /// `B = ∂f/∂u` (states × inputs).
    B,
    /// `C = ∂g/∂x` (outputs × states).
    C,
    /// `D = ∂g/∂u` (outputs × inputs).
    D,
}

impl fmt::Display for StateSpaceMatrix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::A => "A",
            Self::B => "B",
            Self::C => "C",
            Self::D => "D",
        })
    }
}

/// Formats a list of names as `` `a`, `b`, `c` `` (or "none" when empty).
fn name_list(names: &[String]) -> String {
    if names.is_empty() {
        return "none".to_owned();
    }
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Everything that can go wrong in [`crate::linear`]; each variant names the offending item.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinearError {
    /// A state, input or output name that the model does not have.
    #[error("unknown {kind} `{name}`; valid {} are: {}", kind.plural(), name_list(valid))]
    UnknownName {
        /// What the name was looked up as.
        kind: SignalKind,
        /// The name asked for.
        name: String,
        /// The names that exist, in model order.
        valid: Vec<String>,
    },

    /// An index past the end of the states, inputs or outputs.
    #[error("{kind} index {index} is out of range: the model has {count} {}", kind.plural())]
    IndexOutOfRange {
        /// What the index refers to.
        kind: SignalKind,
        /// The index given.
        index: usize,
        /// How many there are.
        count: usize,
    },

    /// The same index given twice where a set of distinct indices is required.
    #[error("{kind} index {index} appears more than once")]
    DuplicateIndex {
        /// What the index refers to.
        kind: SignalKind,
        /// The repeated index.
        index: usize,
    },

    /// Two sizes that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which quantity has the wrong size (e.g. "rows of B", "operating-point state vector").
        what: String,
        /// The size required.
        expected: usize,
        /// The size found.
        found: usize,
    },

    /// The operating point (or a scale) contains NaN or infinity.
    #[error("{kind} `{name}` of the operating point is not finite ({value})")]
    NonFiniteOperatingPoint {
        /// State or input.
        kind: SignalKind,
        /// Its name.
        name: String,
        /// The value found.
        value: f64,
    },

    /// A finite-difference step that is zero, negative or not finite.
    #[error(
        "finite-difference step for {kind} `{name}` is {step}; \
         give it a positive scale or a positive absolute_step"
    )]
    InvalidStep {
        /// State or input being perturbed.
        kind: SignalKind,
        /// Its name.
        name: String,
        /// The step that came out.
        step: f64,
    },

    /// Options that make no sense (negative relative step, scale vector of the wrong length …).
    #[error("invalid linearisation options: {reason}")]
    InvalidOptions {
        /// What is wrong.
        reason: String,
    },

    /// A Jacobian entry that is NaN or infinite: `matrix[row, column]`, i.e. the partial
    /// derivative of `row_name` with respect to `column_name`.
    #[error(
        "non-finite Jacobian entry {matrix}[{row}, {column}] = {value}: \
         derivative of `{row_name}` with respect to `{column_name}`"
    )]
    NonFiniteJacobian {
        /// Which of A, B, C, D.
        matrix: StateSpaceMatrix,
        /// Row index.
        row: usize,
        /// Column index.
        column: usize,
        /// Name of the row (a state derivative for A and B, an output for C and D).
        row_name: String,
        /// Name of the column (a state for A and C, an input for B and D).
        column_name: String,
        /// The value found.
        value: f64,
    },

    /// A model matrix that contains NaN or infinity (checked before any decomposition, since
    /// iterative eigen-solvers do not terminate sensibly on such input).
    #[error("matrix {matrix} has a non-finite entry at [{row}, {column}] ({value})")]
    NonFiniteMatrix {
        /// Which of A, B, C, D.
        matrix: StateSpaceMatrix,
        /// Row index.
        row: usize,
        /// Column index.
        column: usize,
        /// The value found.
        value: f64,
    },

    /// The eigen-solver did not converge.
    #[error("eigen-decomposition of A ({size}×{size}) failed: {reason}")]
    EigenDecomposition {
        /// Size of A.
        size: usize,
        /// What the solver reported.
        reason: String,
    },

    /// An energy term for participation that cannot be evaluated.
    #[error("invalid energy term for part `{part}`: {reason}")]
    InvalidEnergyTerm {
        /// The term's part name.
        part: String,
        /// What is wrong.
        reason: String,
    },

    /// A frequency range that is empty, non-positive or not finite.
    #[error(
        "invalid frequency range [{} Hz, {} Hz]: need 0 < f_min < f_max ≤ 1e12 Hz",
        crate::params::exact(*f_min),
        crate::params::exact(*f_max)
    )]
    InvalidFrequencyRange {
        /// Lower end given.
        f_min: f64,
        /// Upper end given.
        f_max: f64,
    },

    /// A single frequency that is negative or not finite.
    #[error(
        "invalid frequency {} Hz: need a value from 0 to 1e12 Hz",
        crate::params::exact(*freq_hz)
    )]
    InvalidFrequency {
        /// The value given.
        freq_hz: f64,
    },

    /// Too few points for a frequency grid.
    #[error("a frequency grid needs at least 2 points, {points} requested")]
    InvalidPointCount {
        /// The number requested.
        points: usize,
    },

    /// A matrix that must be inverted is singular (to working precision).
    #[error("singular matrix: {what}")]
    SingularMatrix {
        /// Which matrix, and where (e.g. "jωI − A at 12.5 Hz (an eigenvalue of A lies on it)").
        what: String,
    },
}
