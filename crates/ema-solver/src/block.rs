//! The block traits: one per causal role, each small.
//!
//! * [`Inertial`] — a part with states whose port outputs are read from those states alone
//!   (rotor, masses, winding): no direct feedthrough, so it can be read before any effort is
//!   known.
//! * [`Compliant`] — a part without states that turns kinematics into efforts (springs,
//!   dampers, the clearance contact, friction, the gear's losses, the aerodynamic load).
//! * [`Controller`] — a part with states *and* direct feedthrough from measured signals to its
//!   command (integrators of a cascade controller, a filter).
//!
//! A system evaluates them in that order: read every inertial part, evaluate the compliant parts,
//! evaluate the controllers, then hand every inertial part its efforts. No block calls another;
//! the system holds the order. Each stateful block sees only its own slice of the flat state
//! vector, so the hot path allocates nothing.

/// A part with states; its outputs depend on its states only.
pub trait Inertial {
    /// What the part shows to its neighbours (kinematics), read from its states.
    type Ports: Copy;
    /// What the part takes from its neighbours (efforts) to compute its derivatives.
    type Efforts;

    /// Names of the part's states, in the order of its slice of the state vector.
    fn state_names(&self) -> &'static [&'static str];

    /// The kinematics the part shows, from its own slice of the state vector.
    fn ports(&self, state: &[f64]) -> Self::Ports;

    /// Writes the time derivatives of the part's states into `derivative` (same length as
    /// `state`).
    fn derivatives(&self, state: &[f64], efforts: &Self::Efforts, derivative: &mut [f64]);
}

/// A part without states that maps kinematics to efforts.
pub trait Compliant {
    /// The kinematics the part takes (for a two-flange element, the relative motion).
    type Kinematics;
    /// The effort the part gives.
    type Effort;

    /// The effort for the given kinematics.
    fn effort(&self, kinematics: &Self::Kinematics) -> Self::Effort;
}

/// A part with states and direct feedthrough from its measurements to its command.
pub trait Controller {
    /// The signals the controller reads (commands and sensors).
    type Measurements;
    /// What the controller commands (and reports) at this instant.
    type Command: Copy;

    /// Names of the controller's states, in the order of its slice of the state vector.
    fn state_names(&self) -> &'static [&'static str];

    /// Computes the command and writes the derivatives of the controller's own states.
    fn evaluate(
        &self,
        state: &[f64],
        measurements: &Self::Measurements,
        derivative: &mut [f64],
    ) -> Self::Command;
}
