//! Faults of the position sensor, as the sensing part sees them: an offset (a bias step, a
//! drift `bias + rate·(t − onset)`) and a freeze at the last value.
//!
//! Both enter as inputs the driver sets from time (0 before the fault's onset), so the model
//! stays time-invariant and the onset is a breakpoint of the solver. A frozen sensor is a
//! sample-and-hold state: its derivative follows the measured rate while the freeze is
//! inactive (so it equals the reading) and is zero from the onset on:
//!
//! ```text
//! d(hold)/dt = (1 − a)·d(reading)/dt,   measured = reading + offset + a·(hold − reading)
//! ```

use ema_solver::model::{Input, Length};

/// Marker: a fault's activation, 0 before its onset and 1 from it on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Activation;

/// The position sensor's faults a run declares (none by default: the sensing is the spec's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SensorFaults {
    /// An offset added to the reading, m (bias and drift).
    pub position_offset: Option<Input<Length>>,
    /// The activation of a freeze at the last value.
    pub position_frozen: Option<Input<Activation>>,
}

impl SensorFaults {
    /// Whether any fault is declared.
    pub fn any(&self) -> bool {
        self.position_offset.is_some() || self.position_frozen.is_some()
    }
}
