//! A roller-screw jam: from its onset the nut can no longer travel along the screw, and is held
//! where it was by a stiff stop to the airframe.
//!
//! ```text
//! F_jam = a·(k_j·(xn − x_hold) + c_j·vn)      on the nut: −F_jam; the airframe takes +F_jam
//! dx_hold/dt = (1 − a)·vn                      (sample and hold: x_hold = xn at the onset)
//! ```
//!
//! `a` is the fault's activation (0 before the onset, 1 from it on), an input the driver sets
//! from time, so the model stays time-invariant and the onset is a breakpoint of the solver.
//! The hold state follows the nut while the fault is inactive, so the stop engages with no
//! force jump at the onset.
//!
//! The load path is the one a jammed actuator loads: the motor, through the gear and the
//! screw's mechanical advantage, pushes the nut (the clearance contact) against the stop, and
//! the reaction returns through the screw's thrust bearing, the housing and the anchorage to
//! the airframe. Once the loop has saturated the current at `I_max` and the motion has died
//! out (ωm = 0, so the regularised screw friction is zero), the contact force is the stall
//! thrust `(2π/l)·N·Kt·I_max` over the gear's factor at standstill, `(1/η + η)/2` (the
//! regularised gear cannot tell the direction of power flow at zero speed):
//! `F = (2π/l)·N·Kt·I_max·2η/(1 + η²)`, which is the hand formula `η·N·(2π/l)·Kt·I_max`
//! times `2/(1 + η²)` (2.0 % above it for η = 0.98). The hand formula takes the driving
//! efficiency: the lower edge of the band `[η, 1/η]·stall` in which a real gear holds at
//! standstill, where the regularised model settles in the middle. While the motor still
//! drives into the stop (ωm ≫ ε), the screw friction `|TL|·(c + d)` takes its share as well,
//! and the force is near `η·stall/(1 + c + d)`.
//!
//! Default stiffness and damping (`fault.stiffness`, `fault.damping`): those of the thread
//! contact (`prsm.contact_stiffness`, `prsm.contact_damping`, the article's 1e8 N/m and
//! 8944 N·s/m), since the jammed rollers carry the load on the same flanks.

use ema_solver::ParameterError;
use ema_solver::model::{
    Component, Frame, Input, Length, ModelBuilder, ModelError, Part, PowerTerm, Role, Signal,
    StateId, TranslationalNode,
};
use ema_solver::params::{check_non_negative, check_positive};
use ema_solver::ports::Force;
use ema_solver::scalar::{Scalar, constant};

pub use ema_solver::quantity::Activation;

/// The jam's stop, with validated stiffness and damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JamStop {
    stiffness: f64,
    damping: f64,
}

impl JamStop {
    /// A stop of `stiffness` (N/m, > 0) and `damping` (N·s/m, ≥ 0).
    ///
    /// # Errors
    /// A value out of range, named `fault.stiffness` or `fault.damping`.
    pub fn new(stiffness: f64, damping: f64) -> Result<Self, ParameterError> {
        check_positive("fault.stiffness", stiffness, "N/m")?;
        check_non_negative("fault.damping", damping, "N·s/m")?;
        Ok(Self { stiffness, damping })
    }

    /// Stiffness, N/m.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// Damping, N·s/m.
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// The force the stop holds the nut with (positive when it pushes the nut back from a
    /// positive travel), N: `a·(k·(xn − x_hold) + c·vn)`.
    #[inline]
    pub fn force<S: Scalar>(&self, activation: S, travel_since_onset: S, nut_velocity: S) -> S {
        activation * (travel_since_onset * self.stiffness + nut_velocity * self.damping)
    }

    /// The energy its spring holds at `travel_since_onset` (m), J, when active.
    #[inline]
    pub fn strain_energy<S: Scalar>(&self, activation: S, travel_since_onset: S) -> S {
        activation * travel_since_onset * travel_since_onset * (0.5 * self.stiffness)
    }

    /// The power its damper dissipates at the nut's velocity `nut_velocity`, W, when active.
    #[inline]
    pub fn dissipated_power<S: Scalar>(&self, activation: S, nut_velocity: S) -> S {
        activation * nut_velocity * nut_velocity * self.damping
    }
}

/// What a jam attaches to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JamConnections {
    /// The nut.
    pub nut: TranslationalNode,
    /// The fault's activation.
    pub activation: Input<Activation>,
}

/// What a jam gives back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JamHandle {
    /// The nut's position at the onset (it follows the nut before), m.
    pub hold: StateId,
    /// The force on the airframe, N.
    pub force: Signal<Force>,
}

/// A [`JamStop`] in a model.
#[derive(Debug, Clone, PartialEq)]
pub struct JamPart {
    stop: JamStop,
    connections: JamConnections,
    handle: JamHandle,
}

impl Part for JamPart {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_written(&self) -> Vec<usize> {
        vec![self.handle.force.index()]
    }

    #[inline]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let nut = frame.motion(self.connections.nut);
        let activation = frame.input(self.connections.activation);
        let hold = frame.state(self.handle.hold);
        let force = self
            .stop
            .force(activation, nut.position - hold, nut.velocity);
        frame.apply_force(self.connections.nut, Force(-force));
        frame.set_derivative(
            self.handle.hold,
            (constant::<S>(1.0) - activation) * nut.velocity,
        );
        frame.set_signal(self.handle.force, force);
    }

    fn stored_energy<S: Scalar>(&self, frame: &Frame<'_, S>) -> S {
        let nut = frame.motion(self.connections.nut);
        let activation = frame.input(self.connections.activation);
        self.stop
            .strain_energy(activation, nut.position - frame.state(self.handle.hold))
    }

    fn power_terms(&self) -> Vec<PowerTerm> {
        vec![PowerTerm::dissipated("stop")]
    }

    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        let nut = frame.motion(self.connections.nut);
        let activation = frame.input(self.connections.activation);
        if let Some(slot) = powers.first_mut() {
            *slot = self.stop.dissipated_power(activation, nut.velocity);
        }
    }
}

/// Declared as the state `{name}_hold_position` and the signal `{name}_force`.
impl Component for JamStop {
    type Connections = JamConnections;
    type Handle = JamHandle;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        connections: JamConnections,
    ) -> Result<JamHandle, ModelError> {
        let handle = JamHandle {
            hold: model.state::<Length>(name, "hold_position"),
            force: model.signal(name, "force"),
        };
        model.part(
            name,
            JamPart {
                stop: self,
                connections,
                handle,
            },
        );
        Ok(handle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inactive_stop_carries_nothing_and_active_one_is_a_spring_damper() {
        let stop = JamStop::new(1e8, 8944.0).unwrap();
        assert_eq!(stop.force(0.0, 1e-3, 0.2), 0.0);
        assert!((stop.force(1.0, 1e-6, 1e-3) - (100.0 + 8.944)).abs() < 1e-9);
        assert_eq!(JamStop::new(0.0, 1.0).unwrap_err().key, "fault.stiffness");
        assert_eq!(JamStop::new(1.0, -1.0).unwrap_err().key, "fault.damping");
    }
}
