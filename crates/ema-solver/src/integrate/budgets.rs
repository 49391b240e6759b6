//! The budgets every method takes: the step count, the wall clock and the interruption
//! request, checked as the run goes.

use super::error::SolverError;
use super::interrupt;

/// The wall-clock budget, read only every [`WallClock::CHECK_EVERY`] steps because
/// `Instant::now` is a system call on some platforms.
#[derive(Debug)]
pub(super) struct WallClock {
    started: std::time::Instant,
    limit_s: f64,
}

impl WallClock {
    pub(super) const CHECK_EVERY: usize = 256;

    pub(super) fn new(limit_s: Option<f64>) -> Option<Self> {
        limit_s.map(|limit_s| Self {
            started: std::time::Instant::now(),
            limit_s,
        })
    }

    /// Fails when the budget is spent or an interruption was requested; `steps` is the number
    /// of steps taken so far.
    pub(super) fn check(
        clock: Option<&Self>,
        steps: usize,
        time: f64,
        step: f64,
    ) -> Result<(), SolverError> {
        if steps.is_multiple_of(Self::CHECK_EVERY) && interrupt::requested() {
            return Err(SolverError::Interrupted { time, step });
        }
        match clock {
            Some(clock)
                if steps.is_multiple_of(Self::CHECK_EVERY)
                    && clock.started.elapsed().as_secs_f64() > clock.limit_s =>
            {
                Err(SolverError::WallClockExceeded {
                    time,
                    step,
                    limit_s: clock.limit_s,
                })
            }
            _ => Ok(()),
        }
    }
}

/// Checks an optional positive limit such as a wall-clock budget.
pub(super) fn check_positive(
    name: &'static str,
    value: f64,
    allowed: &'static str,
) -> Result<(), SolverError> {
    if value > 0.0 && !value.is_nan() {
        Ok(())
    } else {
        Err(SolverError::InvalidOption {
            name,
            value,
            allowed,
        })
    }
}

/// The budgets every method takes: at least one step, and a positive wall-clock limit if any.
pub(super) fn check_budgets(
    max_steps: usize,
    wall_clock_limit_s: Option<f64>,
) -> Result<(), SolverError> {
    if max_steps == 0 {
        return Err(SolverError::InvalidOption {
            name: "max_steps",
            value: 0.0,
            allowed: ">= 1",
        });
    }
    if let Some(limit) = wall_clock_limit_s {
        check_positive("wall_clock_limit_s", limit, "> 0")?;
    }
    Ok(())
}
