//! # ema-fmi — the reference EMA as an FMI 2.0 or 3.0 FMU
//!
//! The shared library built from this crate (`libema_fmi.so`) implements the FMI 3.0 and the
//! FMI 2.0 C APIs (their function names differ, so one binary exports both) for Model
//! Exchange (the host integrates the 14 states) and Co-Simulation (`fmi3DoStep` and
//! `fmi2DoStep` run ema's TR-BDF2 over the host's step). Both are thin layers over one
//! [`instance::Instance`]. [`archive::write_fmu`] packs the library with the
//! `modelDescription.xml` of the version asked for ([`description::FmiVersion`]) into an
//! `.fmu`; `ema fmu [--fmi-version 2|3]` calls it. Units, with their base-unit exponents and
//! display units, come from one table, [`units::UNITS`].
//!
//! Variables: inputs `position_command` (m), `command_rate` (m/s, read only by the velocity
//! feed-forward) and `external_force` (N); every state and signal of the model as an output;
//! every parameter of `ema params` as a parameter under its dotted key. See docs/fmi.md.
//!
//! ```
//! use ema_fmi::instance::{Instance, Interface};
//! use ema_system::EmaParameters;
//!
//! let mut fmu = Instance::with_parameters(Interface::CoSimulation, EmaParameters::default())?;
//! let command = fmu.catalogue().by_name("position_command").map(|v| v.value_reference);
//! fmu.enter_initialization(None, 0.0)?;
//! fmu.exit_initialization()?;
//! fmu.set_float64(command.unwrap_or_default(), 1e-3)?;
//! fmu.do_step(0.0, 0.01)?;
//! # Ok::<(), ema_fmi::FmuError>(())
//! ```
#![warn(missing_docs)]

pub mod archive;
pub mod description;
pub mod error;
#[allow(unsafe_code)]
mod ffi;
pub mod instance;
pub mod model;
pub mod ranges;
pub mod units;
pub mod variables;
pub mod version;

pub use error::FmuError;
