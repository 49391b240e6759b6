//! The cascade controller: position loop → speed loop → current loop, with clamping
//! anti-windup and the optional force feedback.

use ema_solver::ParameterError;
use ema_solver::ports::{Current, Voltage};
use ema_solver::scalar::{Scalar, clamp_symmetric, constant};

use crate::faults::ControllerFaults;
use crate::parameters::{ControllerParameters, PlantScaling};
use crate::signals::{ControllerCommand, ControllerMeasurements};

/// The current and voltage limits the loops clamp their demands to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The current demand's limit Imax, A.
    pub current: f64,
    /// The voltage's limit Vmax, V.
    pub voltage: f64,
}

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

    /// The position loop: `ωd = Kp·e` for the position error `e = x_cmd − xm` (m), plus
    /// `ẋ_cmd / r` with velocity feed-forward for the command's slope `command_rate` (m/s);
    /// rad/s.
    ///
    /// The error is an argument, not a measurement: the model's sensing part forms it (from
    /// the sensor [`ControllerParameters::position_sensor`] selects), so that a linear
    /// analysis can cut the loop there.
    #[inline(always)]
    pub fn speed_demand<S: Scalar>(&self, position_error: S, command_rate: S) -> S {
        let feedback = position_error * self.parameters.position_gain;
        if self.parameters.velocity_feedforward {
            // The motor speed at which the nut would follow the command's slope exactly.
            feedback + command_rate / self.scaling.travel_per_radian
        } else {
            feedback
        }
    }

    /// The parameters' limits (a fault may lower them, see [`crate::faults`]).
    pub fn limits(&self) -> Limits {
        Limits {
            current: self.parameters.current_limit,
            voltage: self.parameters.voltage_limit,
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

    /// The speed and current loops and the force filter for a given speed demand (rad/s),
    /// under `limits` (the parameters' [`CascadeController::limits`], or lower ones under a
    /// fault: a derated drive, a sagging DC bus).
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
        limits: Limits,
        derivative: &mut [S],
    ) -> ControllerCommand<S> {
        let Limits {
            current: current_limit,
            voltage: voltage_limit,
        } = limits;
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
}

/// The integrator's rate, or zero while the output it feeds is beyond its limit in the
/// direction the rate would push it further (clamping anti-windup).
#[inline(always)]
fn unless_winding_up<S: Scalar>(pre_clamp: S, limit: f64, rate: S) -> S {
    let (pre, r) = (pre_clamp.re(), rate.re());
    let winding_up = (pre > limit && r > 0.0) || (pre < -limit && r < 0.0);
    if winding_up { constant(0.0) } else { rate }
}
