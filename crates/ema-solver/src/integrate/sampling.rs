//! When the observer is shown the state: the sampling a caller asks for, and the cursor over
//! the sample times still to be shown.

use super::error::SolverError;
use super::observer::Observer;

/// When the observer is shown the state.
#[derive(Debug, Clone, PartialEq)]
pub enum Sampling {
    /// Every `interval` seconds from the start time, `start + k·interval ≤ end` (k = 0, 1, …),
    /// computed as `start + k·interval` (no accumulated round-off). The end time is a sample
    /// when it lies on the grid to within `1e-9·interval`.
    Uniform {
        /// Sampling interval, s (> 0).
        interval: f64,
    },
    /// At the given times (strictly ascending, inside the closed time span).
    Times(Vec<f64>),
    /// At the start and after every accepted step.
    EveryStep,
    /// The uniform grid of [`Sampling::Uniform`] through [`Observer::observe`], and the end of
    /// every accepted step that is not a grid point through [`Observer::observe_step`]: for
    /// metrics such as maxima that must see every accepted step as well as the grid.
    UniformAndSteps {
        /// Sampling interval of the grid, s (> 0).
        interval: f64,
    },
}

/// Relative slack with which the end time counts as a point of a uniform sampling grid.
pub(super) const GRID_END_SLACK: f64 = 1e-9;

/// The sample times still to be shown to the observer.
#[derive(Debug)]
pub(super) enum SampleCursor<'s> {
    Uniform {
        start: f64,
        end: f64,
        interval: f64,
        /// Index of the last grid point (`start + last·interval ≲ end`).
        last: u64,
        next: u64,
        /// Whether every accepted step end is shown too ([`Sampling::UniformAndSteps`]).
        steps: bool,
    },
    Times {
        times: &'s [f64],
        next: usize,
    },
    EveryStep,
}

impl<'s> SampleCursor<'s> {
    pub(super) fn new(sampling: &'s Sampling, start: f64, end: f64) -> Result<Self, SolverError> {
        match sampling {
            Sampling::Uniform { interval } | Sampling::UniformAndSteps { interval } => {
                let interval = *interval;
                let points = (end - start) / interval + GRID_END_SLACK;
                // The grid index is kept exact in f64 arithmetic (≤ 2^53).
                if !(interval.is_finite() && interval > 0.0 && points < 9.0e15) {
                    return Err(SolverError::InvalidOption {
                        name: "sampling interval",
                        value: interval,
                        allowed: "finite, > 0 and at most 9e15 samples over the time span",
                    });
                }
                Ok(Self::Uniform {
                    start,
                    end,
                    interval,
                    // `points` is finite, non-negative and below 2^53: the cast is exact.
                    last: points.floor() as u64,
                    next: 0,
                    steps: matches!(sampling, Sampling::UniformAndSteps { .. }),
                })
            }
            Sampling::Times(times) => {
                let mut previous = f64::NEG_INFINITY;
                for &time in times {
                    if !(time > previous && time >= start && time <= end) {
                        return Err(SolverError::InvalidOption {
                            name: "sampling times",
                            value: time,
                            allowed: "strictly ascending, within [start_time, end_time]",
                        });
                    }
                    previous = time;
                }
                Ok(Self::Times { times, next: 0 })
            }
            Sampling::EveryStep => Ok(Self::EveryStep),
        }
    }

    /// The next sample time not yet shown (`None` when done, and always for `EveryStep`).
    pub(super) fn peek(&self) -> Option<f64> {
        match *self {
            Self::Uniform {
                start,
                end,
                interval,
                last,
                next,
                ..
            } => {
                if next > last {
                    return None;
                }
                // Multiplied, not accumulated, so the grid carries no round-off drift.
                let time = start + next as f64 * interval;
                if next == last && (end - time).abs() <= GRID_END_SLACK * interval {
                    Some(end)
                } else {
                    Some(time.min(end))
                }
            }
            Self::Times { times, next } => times.get(next).copied(),
            Self::EveryStep => None,
        }
    }

    pub(super) fn advance(&mut self) {
        match self {
            Self::Uniform { next, .. } => *next += 1,
            Self::Times { next, .. } => *next += 1,
            Self::EveryStep => {}
        }
    }

    /// Shows the samples at the start time.
    pub(super) fn emit_start<O: Observer + ?Sized>(
        &mut self,
        observer: &mut O,
        time: f64,
        state: &[f64],
    ) {
        if matches!(self, Self::EveryStep) {
            observer.observe(time, state);
            return;
        }
        while let Some(sample) = self.peek() {
            if sample > time {
                break;
            }
            observer.observe(time, state);
            self.advance();
        }
    }

    /// Shows the samples in `(t0, end]` of an accepted step ending at `end` in `state`;
    /// `interpolate(time, out)` writes the method's interpolant into `out`.
    pub(super) fn emit_step<O: Observer + ?Sized>(
        &mut self,
        observer: &mut O,
        end: f64,
        state: &[f64],
        out: &mut [f64],
        mut interpolate: impl FnMut(f64, &mut [f64]),
    ) {
        if matches!(self, Self::EveryStep) {
            observer.observe(end, state);
            return;
        }
        let mut end_shown = false;
        while let Some(sample) = self.peek() {
            if sample > end {
                break;
            }
            if sample == end {
                // The step end itself is exact: no interpolation round-off.
                observer.observe(end, state);
                end_shown = true;
            } else {
                interpolate(sample, out);
                observer.observe(sample, out);
            }
            self.advance();
        }
        if !end_shown && matches!(self, Self::Uniform { steps: true, .. }) {
            observer.observe_step(end, state);
        }
    }
}
