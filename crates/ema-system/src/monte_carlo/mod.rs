//! Tolerance Monte Carlo: parameters drawn from their manufacturing tolerances, one scenario
//! run and one modal analysis per sample, in parallel.
//!
//! Each sample's draw is a pure function of `(seed, sample index, key)`: a counter-based hash
//! (SplitMix64's finaliser chained over the three, plus a draw counter) gives its uniform
//! numbers, and there is no generator state. A sample therefore comes out the same whichever
//! thread, process or machine of one build runs it, and in whatever order or batch; the
//! batches of a distributed run (the Python package's Dask path) join into exactly the local
//! run. Rows come back in index order and a failing sample carries its error's message.
//!
//! ```
//! use ema_system::EmaParameters;
//! use ema_system::monte_carlo::{MonteCarloOptions, ToleranceSet, run_monte_carlo};
//!
//! let base = EmaParameters::default();
//! let tolerances = ToleranceSet::from_toml_str(
//!     "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0.0\nupper = 2e-5\n",
//!     &base,
//! )?;
//! let options = MonteCarloOptions { scenario: ema_system::Scenario::Step, ..Default::default() };
//! let samples = run_monte_carlo(&base, &tolerances, &options, 0..2, &|_, _| {})?;
//! assert!(samples.iter().all(|s| (0.0..2e-5).contains(&s.values[0])));
//! # Ok::<(), ema_system::EmaError>(())
//! ```

mod distributions;
mod rng;
mod runner;
mod samples;
mod tolerances;

pub use distributions::{Distribution, DistributionSpec, MAX_TRUNCATION_ATTEMPTS};
pub(crate) use rng::mix;
pub use runner::{
    MAX_SAMPLES, MonteCarloOptions, run_design_monte_carlo, run_design_sample, run_monte_carlo,
    run_sample,
};
pub use samples::{
    MonteCarloSample, SURFACE_PART, SampleMetrics, metric_names, mode_of_part, sample_metrics,
    surface_mode,
};
pub use tolerances::{Tolerance, ToleranceSet};
