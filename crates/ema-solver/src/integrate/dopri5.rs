//! Placeholder: being written.
#![allow(missing_docs, clippy::all)]
use super::*;
#[derive(Debug, Clone)]
pub struct AdaptiveOptions { pub relative_tolerance: f64, pub absolute_tolerance: f64, pub max_step: f64, pub initial_step: Option<f64>, pub max_steps: usize, pub wall_clock_limit_s: Option<f64> }
impl Default for AdaptiveOptions { fn default() -> Self { Self { relative_tolerance: 1e-6, absolute_tolerance: 1e-9, max_step: f64::INFINITY, initial_step: None, max_steps: 10_000_000, wall_clock_limit_s: None } } }
#[derive(Debug, Clone)]
pub struct DormandPrince { pub options: AdaptiveOptions }
impl DormandPrince { pub fn new(options: AdaptiveOptions) -> Result<Self, SolverError> { Ok(Self { options }) } }
impl Integrator for DormandPrince {
    fn solve<S: OdeSystem + ?Sized, O: Observer + ?Sized>(&self, _system: &S, _problem: &Problem<'_>, _sampling: &Sampling, _observer: &mut O) -> Result<Solution, SolverError> { unimplemented!() }
}
