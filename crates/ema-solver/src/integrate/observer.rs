//! What receives the sampled trajectory, and every attempted step with what limited it.

/// Receives the sampled trajectory.
pub trait Observer {
    /// Called once per sample with the time and the state there.
    fn observe(&mut self, time: f64, state: &[f64]);

    /// Called, with [`Sampling::UniformAndSteps`](super::Sampling::UniformAndSteps) only, with the
    /// end of every accepted step that is not also a grid point (so no time is shown twice). By
    /// default it is ignored: an observer that wants the step ends overrides it.
    fn observe_step(&mut self, time: f64, state: &[f64]) {
        let _ = (time, state);
    }

    /// Called by the adaptive methods after every attempted step from `time` of size `step`,
    /// with its outcome: what limits the step size, for diagnostics. By default it is ignored.
    fn observe_attempt(&mut self, time: f64, step: f64, outcome: StepOutcome) {
        let _ = (time, step, outcome);
    }
}

/// What became of an attempted step of an adaptive method (see [`Observer::observe_attempt`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// Accepted with the weighted error norm `error` (at most 1), dominated by state
    /// `dominant` (its index).
    Accepted {
        /// The weighted RMS error norm.
        error: f64,
        /// The state with the largest weighted error.
        dominant: usize,
    },
    /// Rejected for its error (above 1, or NaN), dominated by state `dominant`.
    Rejected {
        /// The weighted RMS error norm.
        error: f64,
        /// The state with the largest weighted error.
        dominant: usize,
    },
    /// Not computed: the implicit stages did not converge or the iteration matrix was
    /// singular.
    NotSolved,
}

impl<F: FnMut(f64, &[f64])> Observer for F {
    fn observe(&mut self, time: f64, state: &[f64]) {
        self(time, state)
    }
}
