//! The cascade controller: position loop → speed loop → current loop, with clamping
//! anti-windup and the optional force feedback.

use ema_solver::ParameterError;
use ema_solver::block::Controller;
use ema_solver::ports::{Current, Voltage};

use crate::parameters::{ControllerParameters, PlantScaling};
use crate::sensor::PositionSensor;
use crate::signals::{ControllerCommand, ControllerMeasurements};

/// The state names, in the order of the controller's slice of the state vector.
const STATE_NAMES: [&str; CascadeController::STATE_COUNT] =
    ["speed_integrator", "current_integrator", "filtered_force"];

/// The position/speed/current cascade with validated tuning and plant scaling.
///
/// States, in order: the speed-loop integrator zv (A), the current-loop integrator zi (V) and
/// the low-pass-filtered transmission force zf (N). The layout is the same whatever the options:
/// with force feedback off, zf is held at its initial value (its derivative is zero) and does
/// not enter the command, so that a state vector, its names and any saved result keep one
/// meaning for every configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct CascadeController {
    parameters: ControllerParameters,
    scaling: PlantScaling,
}

impl CascadeController {
    /// The number of states (zv, zi, zf).
    pub const STATE_COUNT: usize = 3;
    /// Index of the speed-loop integrator zv (A) in the controller's state slice.
    pub const SPEED_INTEGRATOR: usize = 0;
    /// Index of the current-loop integrator zi (V) in the controller's state slice.
    pub const CURRENT_INTEGRATOR: usize = 1;
    /// Index of the filtered force zf (N) in the controller's state slice.
    pub const FILTERED_FORCE: usize = 2;

    /// A controller with `parameters` and the drivetrain `scaling`, after validating both.
    pub fn new(
        parameters: ControllerParameters,
        scaling: PlantScaling,
    ) -> Result<Self, ParameterError> {
        parameters.validate()?;
        scaling.validate()?;
        Ok(Self {
            parameters,
            scaling,
        })
    }

    /// The controller's tuning.
    pub fn parameters(&self) -> &ControllerParameters {
        &self.parameters
    }

    /// The drivetrain scaling the controller was built with.
    pub fn scaling(&self) -> &PlantScaling {
        &self.scaling
    }

    /// The position that closes the outer loop, m: the resolver's `r·θm` or the LVDT's
    /// `xr − xh`, per [`ControllerParameters::position_sensor`].
    #[inline]
    pub fn measured_position(&self, measurements: &ControllerMeasurements) -> f64 {
        match self.parameters.position_sensor {
            PositionSensor::Motor => measurements.motor_position,
            PositionSensor::Lvdt => measurements.lvdt_position,
        }
    }

    /// The position loop: `ωd = Kp·(x_cmd − xm)`, plus `ẋ_cmd / r` with velocity feed-forward,
    /// rad/s.
    ///
    /// Public so that a linear analysis can break the loop at the position error.
    #[inline]
    pub fn speed_demand(&self, measurements: &ControllerMeasurements) -> f64 {
        let position_error = measurements.position_command - self.measured_position(measurements);
        let feedback = self.parameters.position_gain * position_error;
        if self.parameters.velocity_feedforward {
            // The motor speed at which the nut would follow the command's slope exactly.
            feedback + measurements.command_rate / self.scaling.travel_per_radian
        } else {
            feedback
        }
    }

    /// The speed and current loops and the force filter for a given speed demand (rad/s).
    ///
    /// Writes the derivatives of `state` (length [`CascadeController::STATE_COUNT`]) into
    /// `derivative` and returns the command:
    ///
    /// ```text
    /// i_pre = Kv·(ωd − ωm) + zv (+ zf·force_to_current with force feedback)
    /// id    = clamp(i_pre, ±Imax),       zv' = Kvi·(ωd − ωm)   unless winding up
    /// v_pre = Kip·(id − i) + zi
    /// V     = clamp(v_pre, ±Vmax),       zi' = Kii·(id − i)    unless winding up
    /// zf'   = 2π·f_F·(Ft − zf) with force feedback, else 0
    /// ```
    ///
    /// An integrator is winding up when its loop's pre-clamp output is beyond the limit and its
    /// rate would push it further in that direction; its rate is then zero. It still moves when
    /// the rate reverses, so it unwinds as soon as the error changes sign.
    #[inline(always)]
    pub fn inner_loops(
        &self,
        state: &[f64],
        measurements: &ControllerMeasurements,
        speed_demand: f64,
        derivative: &mut [f64],
    ) -> ControllerCommand {
        let p = &self.parameters;
        let speed_integrator = state[Self::SPEED_INTEGRATOR];
        let current_integrator = state[Self::CURRENT_INTEGRATOR];
        let filtered_force = state[Self::FILTERED_FORCE];

        // Speed loop (output: current demand, A).
        let speed_error = speed_demand - measurements.motor_speed;
        let force_compensation = if p.force_feedback {
            filtered_force * self.scaling.force_to_current
        } else {
            0.0
        };
        let current_pre_clamp = p.speed_kp * speed_error + speed_integrator + force_compensation;
        let current_demand = clamp_symmetric(current_pre_clamp, p.current_limit);
        let speed_integrator_rate =
            unless_winding_up(current_pre_clamp, p.current_limit, p.speed_ki * speed_error);

        // Current loop (output: motor voltage, V).
        let current_error = current_demand - measurements.current.value();
        let voltage_pre_clamp = p.current_kp * current_error + current_integrator;
        let voltage = clamp_symmetric(voltage_pre_clamp, p.voltage_limit);
        let current_integrator_rate = unless_winding_up(
            voltage_pre_clamp,
            p.voltage_limit,
            p.current_ki * current_error,
        );

        // Force filter: the article's b0/(a1·s + a0) with b0 = 1, a1 = 1/(2π f_F), a0 = 1.
        let filtered_force_rate = if p.force_feedback {
            (measurements.transmission_force.value() - filtered_force)
                * p.force_filter_angular_frequency()
        } else {
            0.0
        };

        derivative[Self::SPEED_INTEGRATOR] = speed_integrator_rate;
        derivative[Self::CURRENT_INTEGRATOR] = current_integrator_rate;
        derivative[Self::FILTERED_FORCE] = filtered_force_rate;

        ControllerCommand {
            voltage: Voltage(voltage),
            current_demand: Current(current_demand),
            speed_demand,
        }
    }
}

/// `value` limited to `[−limit, limit]`; a NaN stays NaN so that a broken signal is not hidden.
#[inline]
fn clamp_symmetric(value: f64, limit: f64) -> f64 {
    // `f64::clamp` only panics if the bounds are NaN or reversed; `limit` is a validated,
    // finite, positive parameter, so neither can happen.
    value.clamp(-limit, limit)
}

/// Clamping anti-windup: the integrator's `rate`, or zero while the loop output before the
/// clamp is beyond `limit` and the rate points further out.
#[inline]
fn unless_winding_up(pre_clamp: f64, limit: f64, rate: f64) -> f64 {
    let winding_up = (pre_clamp > limit && rate > 0.0) || (pre_clamp < -limit && rate < 0.0);
    if winding_up { 0.0 } else { rate }
}

impl Controller for CascadeController {
    type Measurements = ControllerMeasurements;
    type Command = ControllerCommand;

    fn state_names(&self) -> &'static [&'static str] {
        &STATE_NAMES
    }

    /// The full cascade: [`CascadeController::speed_demand`] feeding
    /// [`CascadeController::inner_loops`].
    #[inline]
    fn evaluate(
        &self,
        state: &[f64],
        measurements: &ControllerMeasurements,
        derivative: &mut [f64],
    ) -> ControllerCommand {
        self.inner_loops(
            state,
            measurements,
            self.speed_demand(measurements),
            derivative,
        )
    }
}
