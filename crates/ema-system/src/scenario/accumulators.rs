//! A scenario's metrics accumulated sample by sample from the metric grid, in constant memory.

use super::metrics::{MetricStates, Metrics, ProfileMetrics, StepMetrics};
use super::setup::{RESIDUAL_WINDOW, SETTLING_BAND, STEP_AMPLITUDE, STEP_TIME, Scenario};
use crate::command::Command;

/// A scenario's metrics, accumulated sample by sample from the metric grid (constant memory).
pub struct MetricAccumulator {
    states: MetricStates,
    kind: AccumulatorKind,
}

enum AccumulatorKind {
    Step(StepAccumulator),
    Profile(ProfileAccumulator),
}

impl MetricAccumulator {
    /// An empty accumulator for `scenario` following `command`, reading `states`.
    pub fn new(scenario: Scenario, command: &Command, states: MetricStates) -> Self {
        let kind = match scenario {
            Scenario::Step => AccumulatorKind::Step(StepAccumulator::new()),
            Scenario::Profile => AccumulatorKind::Profile(ProfileAccumulator::new(command.range())),
        };
        Self { states, kind }
    }

    /// One sample: the state at `time` and the command there (m).
    pub fn add(&mut self, time: f64, state: &[f64], position_command: f64) {
        let read = |i: usize| state.get(i).copied().unwrap_or(f64::NAN);
        let s = self.states;
        match &mut self.kind {
            AccumulatorKind::Step(a) => a.add(time, read(s.surface_position)),
            AccumulatorKind::Profile(a) => a.add(
                position_command - read(s.rod_position),
                read(s.current),
                read(s.motor_speed),
            ),
        }
    }

    /// The end of an accepted step between grid points: only the maxima see it (overshoot,
    /// the residual window's extremes, max error, peak current and speed), not the grid's
    /// crossings, settling or RMS.
    pub fn add_peaks(&mut self, time: f64, state: &[f64], position_command: f64) {
        let read = |i: usize| state.get(i).copied().unwrap_or(f64::NAN);
        let s = self.states;
        match &mut self.kind {
            AccumulatorKind::Step(a) => a.add_peak(time, read(s.surface_position)),
            AccumulatorKind::Profile(a) => a.add_peaks(
                position_command - read(s.rod_position),
                read(s.current),
                read(s.motor_speed),
            ),
        }
    }

    /// The metrics.
    pub fn finish(self) -> Metrics {
        match self.kind {
            AccumulatorKind::Step(a) => Metrics::Step(a.finish()),
            AccumulatorKind::Profile(a) => Metrics::Profile(a.finish()),
        }
    }
}

/// Step metrics from the surface travel, sample by sample.
#[derive(Debug, Clone)]
pub struct StepAccumulator {
    maximum: f64,
    residual_min: f64,
    residual_max: f64,
    previous: Option<(f64, f64)>,
    rise_start: Option<f64>,
    rise_end: Option<f64>,
    /// Time of the first sample back inside the band after the last one outside it.
    settled_since: Option<f64>,
}

impl StepAccumulator {
    fn new() -> Self {
        Self {
            maximum: f64::NEG_INFINITY,
            residual_min: f64::INFINITY,
            residual_max: f64::NEG_INFINITY,
            previous: None,
            rise_start: None,
            rise_end: None,
            settled_since: None,
        }
    }

    fn add_peak(&mut self, time: f64, surface: f64) {
        self.maximum = self.maximum.max(surface);
        if time >= RESIDUAL_WINDOW.0 - 1e-12 && time <= RESIDUAL_WINDOW.1 + 1e-12 {
            self.residual_min = self.residual_min.min(surface);
            self.residual_max = self.residual_max.max(surface);
        }
    }

    fn add(&mut self, time: f64, surface: f64) {
        self.maximum = self.maximum.max(surface);
        if time >= RESIDUAL_WINDOW.0 - 1e-12 && time <= RESIDUAL_WINDOW.1 + 1e-12 {
            self.residual_min = self.residual_min.min(surface);
            self.residual_max = self.residual_max.max(surface);
        }
        if let Some((t0, x0)) = self.previous {
            let crossing = |level: f64| -> Option<f64> {
                (x0 < level && surface >= level)
                    .then(|| t0 + (level - x0) / (surface - x0) * (time - t0))
            };
            if self.rise_start.is_none() {
                self.rise_start = crossing(0.1 * STEP_AMPLITUDE);
            }
            if self.rise_end.is_none() {
                self.rise_end = crossing(0.9 * STEP_AMPLITUDE);
            }
        }
        let inside = (surface - STEP_AMPLITUDE).abs() <= SETTLING_BAND * STEP_AMPLITUDE;
        if !inside {
            self.settled_since = None;
        } else if self.settled_since.is_none() {
            self.settled_since = Some(time);
        }
        self.previous = Some((time, surface));
    }

    fn finish(self) -> StepMetrics {
        StepMetrics {
            overshoot_percent: (self.maximum - STEP_AMPLITUDE) / STEP_AMPLITUDE * 100.0,
            residual_p2p_m: (self.residual_max - self.residual_min).max(0.0),
            rise_time_s: match (self.rise_start, self.rise_end) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            },
            settling_time_s: self.settled_since.map(|t| (t - STEP_TIME).max(0.0)),
        }
    }
}

/// Profile metrics from the rod position, current and speed, sample by sample.
#[derive(Debug, Clone)]
pub struct ProfileAccumulator {
    command_range: f64,
    max_error: f64,
    sum_squared_error: f64,
    samples: usize,
    peak_current: f64,
    peak_speed: f64,
}

impl ProfileAccumulator {
    fn new((low, high): (f64, f64)) -> Self {
        Self {
            command_range: high - low,
            max_error: 0.0,
            sum_squared_error: 0.0,
            samples: 0,
            peak_current: 0.0,
            peak_speed: 0.0,
        }
    }

    fn add(&mut self, error: f64, current: f64, speed: f64) {
        self.sum_squared_error += error * error;
        self.samples += 1;
        self.add_peaks(error, current, speed);
    }

    fn add_peaks(&mut self, error: f64, current: f64, speed: f64) {
        self.max_error = self.max_error.max(error.abs());
        self.peak_current = self.peak_current.max(current.abs());
        self.peak_speed = self.peak_speed.max(speed.abs());
    }

    fn finish(self) -> ProfileMetrics {
        ProfileMetrics {
            max_error_m: self.max_error,
            relative_error: if self.command_range > 0.0 {
                self.max_error / self.command_range
            } else {
                f64::NAN
            },
            rms_error_m: (self.sum_squared_error / self.samples.max(1) as f64).sqrt(),
            peak_current_a: self.peak_current,
            peak_speed_rad_s: self.peak_speed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{STEP_DURATION, STEP_SAMPLE_INTERVAL};

    #[test]
    fn step_accumulator_on_a_known_trace() {
        // A first-order rise x = A(1 − e^{−(t−0.1)/τ}) has no overshoot, rise time τ·ln 9 and
        // settling time τ·ln 20.
        let tau = 0.05;
        let mut acc = StepAccumulator::new();
        let mut k = 0;
        loop {
            let t = k as f64 * STEP_SAMPLE_INTERVAL;
            if t > STEP_DURATION + 1e-12 {
                break;
            }
            let x = if t < STEP_TIME {
                0.0
            } else {
                STEP_AMPLITUDE * (1.0 - (-(t - STEP_TIME) / tau).exp())
            };
            acc.add(t, x);
            k += 1;
        }
        let m = acc.finish();
        assert!(m.overshoot_percent <= 0.0 && m.overshoot_percent > -1e-6);
        assert!((m.rise_time_s.unwrap() - tau * 9f64.ln()).abs() < 2e-6);
        assert!((m.settling_time_s.unwrap() - tau * 20f64.ln()).abs() < 1.1e-4);
        assert!(m.residual_p2p_m < 1e-15);
    }

    #[test]
    fn maxima_see_the_step_ends_between_grid_points_and_nothing_else_does() {
        // A surface that peaks between two grid samples: the grid alone misses the peak.
        let mut grid_only = StepAccumulator::new();
        let mut with_steps = StepAccumulator::new();
        for (t, x) in [(0.0, 0.0), (1.6, STEP_AMPLITUDE), (1.7, STEP_AMPLITUDE)] {
            grid_only.add(t, x);
            with_steps.add(t, x);
        }
        with_steps.add_peak(1.65, 1.2 * STEP_AMPLITUDE);
        let (a, b) = (grid_only.finish(), with_steps.finish());
        assert!(a.overshoot_percent.abs() < 1e-9);
        assert!((b.overshoot_percent - 20.0).abs() < 1e-9);
        assert!((b.residual_p2p_m - 0.2 * STEP_AMPLITUDE).abs() < 1e-15);
        // Crossings and settling come from the grid alone.
        assert_eq!(a.rise_time_s, b.rise_time_s);
        assert_eq!(a.settling_time_s, b.settling_time_s);

        let mut profile = ProfileAccumulator::new((0.0, 1.0));
        profile.add(0.1, 2.0, 3.0);
        profile.add_peaks(-0.4, -5.0, 1.0);
        let m = profile.finish();
        assert_eq!(
            (m.max_error_m, m.peak_current_a, m.peak_speed_rad_s),
            (0.4, 5.0, 3.0)
        );
        // The RMS is over the grid: one sample of 0.1.
        assert!((m.rms_error_m - 0.1).abs() < 1e-15);
    }

    #[test]
    fn unsettled_step_reports_none() {
        let mut acc = StepAccumulator::new();
        acc.add(0.0, 0.0);
        acc.add(1.0, 2.0 * STEP_AMPLITUDE);
        let m = acc.finish();
        assert_eq!(m.settling_time_s, None);
        assert!((m.overshoot_percent - 100.0).abs() < 1e-9);
    }
}
