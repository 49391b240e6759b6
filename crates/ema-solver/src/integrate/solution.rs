//! What a solve gives: its final time and state, and what it cost.

/// What a solve cost (serialised as a plain solve's counts, the accepted steps as `steps`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Statistics {
    /// Accepted steps.
    #[serde(rename = "steps")]
    pub accepted_steps: usize,
    /// Rejected steps (adaptive methods only): attempts not accepted, for their error or
    /// for stages not solved.
    pub rejected_steps: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: usize,
    /// Evaluations of the Jacobian (implicit methods only; those by finite differences also
    /// count their right-hand-side evaluations in `rhs_evaluations`).
    pub jacobian_evaluations: usize,
    /// Factorisations of the iteration matrix `I − γhJ` (implicit methods only).
    pub factorisations: usize,
    /// Of those, the factorisations by the sparse LU (see [`LinearSolver`](super::LinearSolver)).
    pub sparse_factorisations: usize,
    /// Evaluations of a sensitivity equation's right-hand side
    /// ([`crate::system::OdeSystem::sensitivity_rhs`], one per parameter and stage
    /// iteration; none without sensitivities).
    #[serde(skip)]
    pub sensitivity_evaluations: usize,
    /// Factorisations of `I − γhJ` with the exact Jacobian at a stage point, for the
    /// sensitivity stages the state's iteration matrix did not solve (their Jacobians are
    /// counted in `jacobian_evaluations`).
    #[serde(skip)]
    pub sensitivity_factorisations: usize,
}

/// The end of a successful solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// What the solve cost.
    pub statistics: Statistics,
    /// Time reached (= the problem's end time).
    pub final_time: f64,
    /// State at `final_time`.
    pub final_state: Vec<f64>,
}
