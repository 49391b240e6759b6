//! Divergence: the first state seen beyond its bound, watched for at every sample and step,
//! and the error that stops the run.

use super::bounds::StateBound;
use crate::error::EmaError;
use ema_solver::integrate::Observer;

/// The first state seen beyond its bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// The bound crossed.
    pub bound: StateBound,
    /// When, s.
    pub time: f64,
    /// The value there, SI.
    pub value: f64,
}

impl Divergence {
    /// The error reporting it.
    pub fn into_error(self) -> EmaError {
        EmaError::Diverged {
            state: self.bound.name,
            time: self.time,
            value: self.value,
            bound: self.bound.bound,
            unit: self.bound.unit,
            basis: self.bound.basis,
        }
    }
}

/// An observer that passes every sample on to `inner` and remembers the first state beyond
/// its [`StateBound`]; [`DivergenceWatch::verdict`] then turns a run that diverged into
/// [`EmaError::Diverged`], whether the solver finished or stopped on a non-finite value.
pub struct DivergenceWatch<O> {
    inner: O,
    bounds: Vec<StateBound>,
    /// Each state's bound by state index (infinite where none): one pass over the state per
    /// sample, which the compiler vectorises; `bounds` is read only when it fails.
    limits: Vec<f64>,
    divergence: Option<Divergence>,
}

impl<O: Observer> DivergenceWatch<O> {
    /// Watches the states of `bounds` ([`state_bounds`](super::state_bounds)) while `inner`
    /// observes.
    pub fn new(bounds: Vec<StateBound>, inner: O) -> Self {
        let size = bounds.iter().map(|b| b.index + 1).max().unwrap_or(0);
        let mut limits = vec![f64::INFINITY; size];
        for bound in &bounds {
            if let Some(limit) = limits.get_mut(bound.index) {
                *limit = limit.min(bound.bound);
            }
        }
        Self {
            inner,
            bounds,
            limits,
            divergence: None,
        }
    }

    /// The first bound, in the order of `bounds`, that `state` is beyond (or NaN at).
    fn first_crossed(&self, state: &[f64]) -> Option<(&StateBound, f64)> {
        // NaN is beyond every bound too: `!(|x| ≤ b)` holds for it.
        let within = state
            .iter()
            .zip(&self.limits)
            .fold(true, |within, (x, limit)| within & (x.abs() <= *limit));
        if within {
            return None;
        }
        self.bounds.iter().find_map(|bound| {
            let value = *state.get(bound.index)?;
            (value.is_nan() || value.abs() > bound.bound).then_some((bound, value))
        })
    }

    /// The first divergence seen, if any.
    pub fn divergence(&self) -> Option<&Divergence> {
        self.divergence.as_ref()
    }

    /// `result`, unless a state left its bound: then the divergence, which explains a later
    /// non-finite state better than the solver can.
    pub fn verdict<T>(self, result: Result<T, EmaError>) -> Result<T, EmaError> {
        match self.divergence {
            Some(divergence) => match &result {
                Ok(_) => Err(divergence.into_error()),
                Err(error) if matches!(error.root(), EmaError::Solver(_)) => {
                    Err(divergence.into_error())
                }
                Err(_) => result,
            },
            None => result,
        }
    }
}

impl<O: Observer> Observer for DivergenceWatch<O> {
    fn observe(&mut self, time: f64, state: &[f64]) {
        // A NaN stops the solver too; the divergence names the state first.
        if self.divergence.is_none()
            && let Some((bound, value)) = self.first_crossed(state)
        {
            self.divergence = Some(Divergence {
                bound: bound.clone(),
                time,
                value,
            });
        }
        self.inner.observe(time, state);
    }

    fn observe_step(&mut self, time: f64, state: &[f64]) {
        self.inner.observe_step(time, state);
    }
}
