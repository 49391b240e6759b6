//! Calibration: the model's parameters estimated from a measured trace, with exact
//! sensitivities, confidence intervals and what the data do not determine.
//!
//! Contract: [`fit()`] takes any [`crate::Design`], a [`Trace`] (time, the inputs that drove
//! the rig, the measured channels) and a [`FitRequest`] (the keys and their bounds, the
//! channels, their weights, the starts), and gives a [`FitReport`]: the estimates with their
//! standard errors, 95 % intervals and correlations, the residuals per channel, whether the
//! optimiser converged and why it stopped. Every bad input is refused before a run, naming
//! what, where and what is allowed.
//!
//! - [`trace`]: the trace, read and checked;
//! - [`inputs`]: the model's inputs from its columns;
//! - [`simulation`]: a run over the trace, with the forward sensitivities of the channels
//!   (exact: dual numbers through the blocks' own equations, TR-BDF2 carrying them);
//! - [`exactness`](self): the check that each key's dual derivative is the model's whole
//!   derivative;
//! - [`request`]: what is asked, checked against the design;
//! - [`fit`](mod@fit): the weighted least squares by Levenberg–Marquardt with bounds;
//! - [`statistics`]: errors, intervals, correlations, identifiability;
//! - [`synthetic`]: traces the model makes itself, for studies and tests;
//! - [`study`]: the calibration study of the report, the benchmark and the tests.

mod exactness;
pub mod fit;
pub mod inputs;
pub mod request;
pub mod simulation;
pub mod statistics;
pub mod study;
pub mod synthetic;
pub mod trace;

pub use fit::{Estimate, FitReport, FittedChannel, WeightSource, fit};
pub use request::{ChannelWeight, FitKey, FitRequest};
pub use study::{CalibrationStudy, run_calibration_study};
pub use synthetic::{SyntheticTrace, synthetic_trace};
pub use trace::Trace;
