//! Placeholder: being written.
#![allow(missing_docs, clippy::all)]
use super::*;
#[derive(Debug, Clone)]
pub struct FixedStepOptions { pub step: f64, pub max_steps: usize, pub wall_clock_limit_s: Option<f64> }
#[derive(Debug, Clone)]
pub struct Rk4 { pub options: FixedStepOptions }
impl Rk4 { pub fn new(options: FixedStepOptions) -> Result<Self, SolverError> { Ok(Self { options }) } }
impl Integrator for Rk4 {
    fn solve<S: OdeSystem + ?Sized, O: Observer + ?Sized>(&self, _system: &S, _problem: &Problem<'_>, _sampling: &Sampling, _observer: &mut O) -> Result<Solution, SolverError> { unimplemented!() }
}
