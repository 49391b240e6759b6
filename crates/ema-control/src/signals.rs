//! The signals the controller reads and the command it gives.

use ema_solver::ports::{Current, Force, Voltage};

/// What the speed and current loops read at one instant, SI.
///
/// The position loop reads no measurement here: the model's sensing part selects the position
/// sensor and forms the position error, which the loops part reads as a signal (see
/// [`crate::part`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerMeasurements<S = f64> {
    /// The slope of the command dx_cmd/dt, m/s (zero for a step); used only with velocity
    /// feed-forward.
    pub command_rate: S,
    /// The motor speed ωm, rad/s.
    pub motor_speed: S,
    /// The measured winding current i.
    pub current: Current<S>,
    /// The transmission force Ft between rod and control surface (positive when the rod
    /// pushes the surface towards extension); used only with force feedback.
    pub transmission_force: Force<S>,
}

/// What the controller commands at one instant, with the intermediate demands for reporting.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerCommand<S = f64> {
    /// The motor voltage V after the ±Vmax clamp.
    pub voltage: Voltage<S>,
    /// The current demand id after the ±Imax clamp.
    pub current_demand: Current<S>,
    /// The motor-speed demand ωd from the position loop, rad/s (not limited).
    pub speed_demand: S,
    /// The speed loop's current demand before the current limit, A.
    pub current_pre_clamp: S,
    /// The current loop's voltage before the voltage limit, V.
    pub voltage_pre_clamp: S,
}
