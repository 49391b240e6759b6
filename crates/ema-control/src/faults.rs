//! Faults the controller sees: of the position sensor, an offset (a bias step, a drift
//! `bias + rate·(t − onset)`) and a freeze at the last value; of the force sensor, an offset
//! and a freeze;
//! of the drive, a derated current limit and a sagging DC bus (the voltage limit), each a
//! factor on the parameter's limit.
//!
//! Both enter as inputs the driver sets from time (0 before the fault's onset), so the model
//! stays time-invariant and the onset is a breakpoint of the solver. A frozen sensor is a
//! sample-and-hold state: its derivative follows the measured rate while the freeze is
//! inactive (so it equals the reading) and is zero from the onset on:
//!
//! ```text
//! d(hold)/dt = (1 − a)·d(reading)/dt,   measured = (1 − a)·reading + a·hold + offset
//! ```
//!
//! A frozen force sensor holds an input instead, the reading the driver sampled at the onset:
//! the transmission force's rate involves the rod's and the surface's accelerations, which a
//! part of the chain cannot know (other loads act on the surface). The reading is
//! `(1 − a)·(Ft + offset) + a·held`, which for a = 1 is the held value to the bit.

use core::fmt::Debug;
use ema_solver::model::{Handles, Input, Length, SlotVisitor};
use ema_solver::ports::Force;

pub use ema_solver::quantity::Activation;

/// Marker: a factor on a limit (1 healthy).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LimitFactor;

impl ema_solver::quantity::PhysicalQuantity for LimitFactor {
    const UNIT: ema_solver::params::Unit = ema_solver::params::Unit::DIMENSIONLESS;
}

/// The controller's faults a run declares (none by default: the controller is the spec's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControllerFaults {
    /// An offset added to the position reading, m (bias and drift).
    pub position_offset: Option<Input<Length>>,
    /// The activation of a freeze of the position reading at its last value.
    pub position_frozen: Option<Input<Activation>>,
    /// An offset added to the force sensor's reading (force feedback), N.
    pub force_offset: Option<Input<Force>>,
    /// The activation of a freeze of the force reading, and the held reading (N) the driver
    /// sampled at its onset.
    pub force_frozen: Option<(Input<Activation>, Input<Force>)>,
    /// A factor on `controller.current_limit` (derating).
    pub current_limit_factor: Option<Input<LimitFactor>>,
    /// A factor on `controller.voltage_limit` (DC-bus sag).
    pub voltage_limit_factor: Option<Input<LimitFactor>>,
}

impl ControllerFaults {
    /// Whether the position sensor has a fault (an offset or a freeze).
    pub fn position_sensor(&self) -> bool {
        self.position_offset.is_some() || self.position_frozen.is_some()
    }

    /// Whether the force sensor has a fault (its reading is then the signal `measured_force`).
    pub fn force_sensor(&self) -> bool {
        self.force_offset.is_some() || self.force_frozen.is_some()
    }
}

/// The faults a controller part is built for: none ([`NoFaults`], whose checks compile away,
/// so the healthy controller evaluates as if faults did not exist), or those a run declares
/// ([`ControllerFaults`]). The physics is the same code for both.
pub trait FaultSet: Copy + Debug + PartialEq + Send + Sync + Handles + 'static {
    /// The declared faults (`None`: a healthy controller).
    fn declared(&self) -> Option<&ControllerFaults>;
}

/// A healthy controller: no fault can be declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoFaults;

impl Handles for NoFaults {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, _visitor: &mut V) {}
}

impl FaultSet for NoFaults {
    #[inline(always)]
    fn declared(&self) -> Option<&ControllerFaults> {
        None
    }
}

impl Handles for ControllerFaults {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor;
            position_offset, position_frozen, force_offset, force_frozen,
            current_limit_factor, voltage_limit_factor);
    }
}

impl FaultSet for ControllerFaults {
    #[inline(always)]
    fn declared(&self) -> Option<&ControllerFaults> {
        Some(self)
    }
}
