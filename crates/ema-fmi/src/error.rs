//! What can go wrong between a host and the FMU, each variant naming what it is about.

use ema_system::EmaError;
use thiserror::Error;

/// Why an FMI call, or writing the FMU, failed.
#[derive(Debug, Error)]
pub enum FmuError {
    /// A parameter or its combination with the others is refused by the model.
    #[error("{0}")]
    Model(#[from] EmaError),
    /// The host named a value reference the FMU does not have.
    #[error("unknown value reference {value_reference}")]
    UnknownReference {
        /// The reference given.
        value_reference: u32,
    },
    /// A variable was read or written with the wrong FMI type.
    #[error("variable `{name}` is of type {actual}, not {requested}")]
    WrongType {
        /// The variable.
        name: String,
        /// Its type in the model description.
        actual: &'static str,
        /// The type the host used.
        requested: &'static str,
    },
    /// A variable cannot be set in the instance's current mode.
    #[error("variable `{name}` ({causality}, {variability}) cannot be set in {mode}")]
    NotSettable {
        /// The variable.
        name: String,
        /// Its causality.
        causality: &'static str,
        /// Its variability.
        variability: &'static str,
        /// The instance's mode.
        mode: &'static str,
    },
    /// A value that must be finite is not.
    #[error("{name} = {value}: allowed a finite value{unit}")]
    NotFinite {
        /// The variable.
        name: String,
        /// The value given.
        value: f64,
        /// ` in UNIT`, or nothing.
        unit: String,
    },
    /// A value outside the physical range the FMU accepts.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The variable or parameter.
        name: String,
        /// The value given.
        value: String,
        /// The allowed range with its unit.
        allowed: String,
    },
    /// The model computed a non-finite derivative or output.
    #[error("{what} is {value} at t = {time} s, from the state {state}")]
    NonFinite {
        /// Which derivative or output.
        what: String,
        /// The value computed.
        value: f64,
        /// The instance's time, s.
        time: f64,
        /// The states and inputs it was computed from, by name.
        state: String,
    },
    /// A call that this mode does not allow.
    #[error("{function} is not allowed in {mode}")]
    WrongMode {
        /// The FMI function.
        function: &'static str,
        /// The instance's mode.
        mode: &'static str,
    },
    /// An array argument has the wrong length.
    #[error("{function}: {what} has {given} entries, expected {expected}")]
    WrongLength {
        /// The FMI function.
        function: &'static str,
        /// Which argument.
        what: &'static str,
        /// Entries given.
        given: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A communication step or time argument is not usable.
    #[error("{name} = {value}: allowed {allowed}")]
    InvalidArgument {
        /// The argument.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The integrator failed inside `fmi3DoStep`.
    #[error("step from t = {time} s over {step} s failed: {source}")]
    Step {
        /// Start of the communication step, s.
        time: f64,
        /// The communication step, s.
        step: f64,
        /// The integrator's error.
        source: ema_solver::integrate::SolverError,
    },
    /// The function is part of FMI but not of what this FMU provides.
    #[error("{function} is not supported by this FMU ({reason})")]
    Unsupported {
        /// The FMI function.
        function: &'static str,
        /// What the FMU provides instead.
        reason: &'static str,
    },
    /// The host gave no resource directory, so the FMU's parameter file cannot be read.
    #[error(
        "no resource path given: the start values are in resources/parameters.toml of the \
         FMU (resources/model.toml for a model's FMU), and the defaults are not taken in their \
         place (pass the resources directory of the extracted FMU)"
    )]
    MissingResources,
    /// The resource directory holds the files of two kinds of FMU.
    #[error(
        "the resource directory {directory} holds both parameters.toml (the reference's FMU) \
         and model.toml (a model's FMU): an FMU written by `ema fmu` carries one of them"
    )]
    AmbiguousResources {
        /// The directory.
        directory: String,
    },
    /// The host's instantiation token is not that of the FMU the resources are of.
    #[error(
        "instantiation token {given} does not match this FMU's {expected} (the model \
         description, the binary and resources/ come from different builds)"
    )]
    TokenMismatch {
        /// The token the host passed.
        given: String,
        /// The token of the FMU the resources are of.
        expected: String,
    },
    /// A variable's unit is not in the FMU's table of units, so no description can define it.
    #[error(
        "variable `{variable}` has the unit `{unit}`, which the FMU's table of units \
         (ema_fmi::units::UNITS) does not define"
    )]
    UndefinedUnit {
        /// The variable.
        variable: String,
        /// Its unit.
        unit: String,
    },
    /// An option of the FMU's writer has a value it does not take.
    #[error("{name} = {value}: allowed {allowed}")]
    InvalidOption {
        /// The option.
        name: String,
        /// The value given.
        value: String,
        /// The values allowed.
        allowed: &'static str,
    },
    /// The FMU's shared library was not found.
    #[error(
        "the FMU's shared library {searched} was not found; build it with \
         `cargo build --release -p ema-fmi` (it is written to target/release/libema_fmi.so) \
         or give its path with --library"
    )]
    LibraryMissing {
        /// Where it was looked for.
        searched: String,
    },
    /// Reading the library or writing the archive failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The zip writer failed.
    #[error("writing the FMU archive {path}: {source}")]
    Zip {
        /// The archive.
        path: String,
        /// The cause.
        source: zip::result::ZipError,
    },
}
