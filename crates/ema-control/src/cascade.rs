//! The cascade controller: position loop → speed loop → current loop, with clamping
//! anti-windup and the optional force feedback.

use ema_solver::ParameterError;
use ema_solver::ports::{Current, Voltage};
use ema_solver::scalar::{Scalar, clamp_symmetric, constant};

use crate::faults::ControllerFaults;
use crate::parameters::{ControllerParameters, PlantScaling};
use crate::sensor::PositionSensor;
use crate::signals::{ControllerCommand, ControllerMeasurements};

/// The state names, in the order of the controller's slice of the state vector.
pub const STATE_NAMES: [&str; CascadeController::STATE_COUNT] =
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
    faults: ControllerFaults,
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
            faults: ControllerFaults::default(),
        })
    }

    /// The same controller with the `faults` of its sensors and limits (declared with it).
    pub fn with_faults(mut self, faults: ControllerFaults) -> Self {
        self.faults = faults;
        self
    }

    /// The faults it is declared with.
    pub fn faults(&self) -> &ControllerFaults {
        &self.faults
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
    pub fn measured_position<S: Scalar>(&self, measurements: &ControllerMeasurements<S>) -> S {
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
    pub fn speed_demand<S: Scalar>(&self, measurements: &ControllerMeasurements<S>) -> S {
        self.speed_demand_for_error(self.position_error(measurements), measurements.command_rate)
    }

    /// The position error `x_cmd − xm`, m.
    #[inline(always)]
    pub fn position_error<S: Scalar>(&self, measurements: &ControllerMeasurements<S>) -> S {
        measurements.position_command - self.measured_position(measurements)
    }

    /// The speed demand for a given position error and command slope: `Kp·e`, plus
    /// `ẋ_cmd / r` with velocity feed-forward, rad/s.
    #[inline(always)]
    pub fn speed_demand_for_error<S: Scalar>(&self, position_error: S, command_rate: S) -> S {
        let feedback = position_error * self.parameters.position_gain;
        if self.parameters.velocity_feedforward {
            // The motor speed at which the nut would follow the command's slope exactly.
            feedback + command_rate / self.scaling.travel_per_radian
        } else {
            feedback
        }
    }

    /// The same controller with its current and voltage limits removed (the linear model's),
    /// keeping every other constant.
    pub fn unsaturated(&self) -> Self {
        let mut parameters = self.parameters;
        parameters.current_limit = f64::MAX;
        parameters.voltage_limit = f64::MAX;
        Self {
            parameters,
            scaling: self.scaling,
            faults: self.faults,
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
    pub fn inner_loops<S: Scalar>(
        &self,
        state: &[S],
        measurements: &ControllerMeasurements<S>,
        speed_demand: S,
        derivative: &mut [S],
    ) -> ControllerCommand<S> {
        let p = &self.parameters;
        self.inner_loops_with_limits(
            state,
            measurements,
            speed_demand,
            derivative,
            p.current_limit,
            p.voltage_limit,
        )
    }

    /// [`CascadeController::inner_loops`] with the current limit `current_limit` (A) and the
    /// voltage limit `voltage_limit` (V) in place of the parameters' (a derated drive, a
    /// sagging DC bus).
    #[inline]
    pub fn inner_loops_with_limits<S: Scalar>(
        &self,
        state: &[S],
        measurements: &ControllerMeasurements<S>,
        speed_demand: S,
        derivative: &mut [S],
        current_limit: f64,
        voltage_limit: f64,
    ) -> ControllerCommand<S> {
        let p = &self.parameters;
        let speed_integrator = state[Self::SPEED_INTEGRATOR];
        let current_integrator = state[Self::CURRENT_INTEGRATOR];
        let filtered_force = state[Self::FILTERED_FORCE];

        // Speed loop (output: current demand, A).
        let speed_error = speed_demand - measurements.motor_speed;
        let force_compensation = if p.force_feedback {
            filtered_force * self.scaling.force_to_current
        } else {
            constant(0.0)
        };
        let current_pre_clamp = speed_error * p.speed_kp + speed_integrator + force_compensation;
        let current_demand = clamp_symmetric(current_pre_clamp, current_limit);
        let speed_integrator_rate =
            unless_winding_up(current_pre_clamp, current_limit, speed_error * p.speed_ki);

        // Current loop (output: motor voltage, V).
        let current_error = current_demand - measurements.current.value();
        let voltage_pre_clamp = current_error * p.current_kp + current_integrator;
        let voltage = clamp_symmetric(voltage_pre_clamp, voltage_limit);
        let current_integrator_rate = unless_winding_up(
            voltage_pre_clamp,
            voltage_limit,
            current_error * p.current_ki,
        );

        // Force filter: the article's b0/(a1·s + a0) with b0 = 1, a1 = 1/(2π f_F), a0 = 1.
        let filtered_force_rate = if p.force_feedback {
            (measurements.transmission_force.value() - filtered_force)
                * p.force_filter_angular_frequency()
        } else {
            constant(0.0)
        };

        derivative[Self::SPEED_INTEGRATOR] = speed_integrator_rate;
        derivative[Self::CURRENT_INTEGRATOR] = current_integrator_rate;
        derivative[Self::FILTERED_FORCE] = filtered_force_rate;

        ControllerCommand {
            voltage: Voltage(voltage),
            current_demand: Current(current_demand),
            speed_demand,
            current_pre_clamp,
            voltage_pre_clamp,
        }
    }

    /// The position loop feeding the inner loops: the command and the derivatives of the
    /// controller's states (`state` and `derivative` hold [`Self::STATE_COUNT`] values).
    #[inline]
    pub fn evaluate<S: Scalar>(
        &self,
        state: &[S],
        measurements: &ControllerMeasurements<S>,
        derivative: &mut [S],
    ) -> ControllerCommand<S> {
        self.inner_loops(
            state,
            measurements,
            self.speed_demand(measurements),
            derivative,
        )
    }
}

/// `value` limited to `[−limit, limit]`; a NaN stays NaN so that a broken signal is not hidden.
/// The integrator's rate, or zero while the output it feeds is beyond its limit in the
/// direction the rate would push it further (clamping anti-windup).
#[inline(always)]
fn unless_winding_up<S: Scalar>(pre_clamp: S, limit: f64, rate: S) -> S {
    let (pre, r) = (pre_clamp.re(), rate.re());
    let winding_up = (pre > limit && r > 0.0) || (pre < -limit && r < 0.0);
    if winding_up { constant(0.0) } else { rate }
}
