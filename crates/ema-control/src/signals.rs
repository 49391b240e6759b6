//! The signals the controller reads and the command it gives.

use ema_solver::ports::{Current, Force, Voltage};

/// What the controller reads at one instant: the command and every sensor, SI.
///
/// Both position sensors are always supplied; [`crate::ControllerParameters::position_sensor`]
/// chooses which one closes the loop, so the wiring does not change with the option.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerMeasurements {
    /// The position command x_cmd (rod extension), m.
    pub position_command: f64,
    /// The slope of the command dx_cmd/dt, m/s (zero for a step); used only with velocity
    /// feed-forward.
    pub command_rate: f64,
    /// The resolver's position, the kinematic nut travel `r·θm`, m.
    pub motor_position: f64,
    /// The LVDT's position, the rod relative to the housing `xr − xh`, m.
    pub lvdt_position: f64,
    /// The motor speed ωm, rad/s.
    pub motor_speed: f64,
    /// The measured winding current i.
    pub current: Current,
    /// The transmission force Ft between rod and control surface (positive when the rod
    /// pushes the surface towards extension); used only with force feedback.
    pub transmission_force: Force,
}

/// What the controller commands at one instant, with the intermediate demands for reporting.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerCommand {
    /// The motor voltage V after the ±Vmax clamp.
    pub voltage: Voltage,
    /// The current demand id after the ±Imax clamp.
    pub current_demand: Current,
    /// The motor-speed demand ωd from the position loop, rad/s (not limited).
    pub speed_demand: f64,
}
