//! The documents the front ends print (`--json`) and hand to Python, each one struct that
//! serialises under the contract's names and SI units, so that the CLI and the bindings give
//! the same thing. A front end prints a document through `serde_json::Value`, whose objects
//! keep their keys in sorted order (the order the CLI prints) and whose numbers that are not
//! finite are `null`.

mod fit;
mod modes;
mod monte_carlo;
mod run;
mod sweep;

pub use fit::FitSummary;
pub use modes::{Eigenvalue, ModesSummary, PerAnalysis};
pub use monte_carlo::{MonteCarloSummary, SampleFailure, Spread};
pub use run::RunSummary;
pub use sweep::{SweepRowSummary, SweepSummary};
