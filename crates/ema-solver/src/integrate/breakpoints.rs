//! Breakpoints, where the right-hand side is discontinuous: the floats either side of one,
//! and the walk over those inside the span.

/// The largest float below `time`. A step that lands on a breakpoint evaluates its last stages
/// here, so that they see the right-hand side before the jump whichever way the system writes
/// its comparison (`t < b` or `t <= b`).
pub(super) fn just_before(time: f64) -> f64 {
    if !time.is_finite() {
        time
    } else if time > 0.0 {
        f64::from_bits(time.to_bits() - 1)
    } else if time == 0.0 {
        -f64::from_bits(1)
    } else {
        f64::from_bits(time.to_bits() + 1)
    }
}

/// The smallest float above `time`: where the derivative is re-evaluated after a breakpoint, so
/// that it sees the right-hand side after the jump.
pub(super) fn just_after(time: f64) -> f64 {
    -just_before(-time)
}

/// Walks the sorted breakpoints strictly inside the time span.
#[derive(Debug)]
pub(super) struct Breakpoints<'a> {
    times: &'a [f64],
    next: usize,
}

impl<'a> Breakpoints<'a> {
    pub(super) fn new(times: &'a [f64]) -> Self {
        Self { times, next: 0 }
    }

    /// The next time the method must land on after `time`: the first breakpoint after it, or
    /// `end`; and whether that is a breakpoint.
    pub(super) fn next_stop(&mut self, time: f64, end: f64) -> (f64, bool) {
        while self.times.get(self.next).is_some_and(|&b| b <= time) {
            self.next += 1;
        }
        match self.times.get(self.next) {
            Some(&b) if b < end => (b, true),
            _ => (end, false),
        }
    }
}
