//! The signals the controller reads and the command it gives.

use ema_solver::ports::{Current, Force, Voltage};

/// What the controller reads at one instant: the command and every sensor, SI.
///
/// Both position sensors are always supplied; [`crate::ControllerParameters::position_sensor`]
/// chooses which one closes the loop, so the wiring does not change with the option.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerMeasurements<S = f64> {
    /// The position command x_cmd (rod extension), m.
    pub position_command: S,
    /// The slope of the command dx_cmd/dt, m/s (zero for a step); used only with velocity
    /// feed-forward.
    pub command_rate: S,
    /// The resolver's position, the kinematic nut travel `r·θm`, m.
    pub motor_position: S,
    /// The LVDT's position, the rod relative to the housing `xr − xh`, m.
    pub lvdt_position: S,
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
