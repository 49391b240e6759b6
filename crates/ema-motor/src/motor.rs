//! The motor block: winding and rotor dynamics as an [`Inertial`] part.

use ema_solver::ParameterError;
use ema_solver::block::Inertial;
use ema_solver::ports::{Current, RotationalMotion, Torque, Voltage};

use crate::parameters::MotorParameters;

/// The kinematics the motor shows to its neighbours, read from its states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorPorts {
    /// The rotor shaft: angle θm (rad) and speed ωm (rad/s), positive in the direction that
    /// extends the rod.
    pub shaft: RotationalMotion,
    /// The winding current i, A (positive produces positive torque).
    pub current: Current,
}

/// The efforts the motor takes to compute its derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorEfforts {
    /// The terminal voltage V applied by the drive, V.
    pub voltage: Voltage,
    /// The torque the gear demands from the shaft (Tin), N·m. It acts *against* positive
    /// rotation: a positive value brakes a rotor that turns in the positive direction.
    pub load_torque: Torque,
}

/// A permanent-magnet DC motor with validated parameters.
///
/// States, in order: the current i (A), the rotor angle θm (rad), the rotor speed ωm (rad/s).
#[derive(Debug, Clone, PartialEq)]
pub struct Motor {
    parameters: MotorParameters,
}

/// The state names, in the order of the motor's slice of the state vector.
const STATE_NAMES: [&str; Motor::STATE_COUNT] = ["current", "motor_angle", "motor_speed"];

impl Motor {
    /// The number of states (current, angle, speed).
    pub const STATE_COUNT: usize = 3;
    /// Index of the current i (A) in the motor's state slice.
    pub const CURRENT: usize = 0;
    /// Index of the rotor angle θm (rad) in the motor's state slice.
    pub const ANGLE: usize = 1;
    /// Index of the rotor speed ωm (rad/s) in the motor's state slice.
    pub const SPEED: usize = 2;

    /// A motor with `parameters`, after checking them with [`MotorParameters::validate`].
    pub fn new(parameters: MotorParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        Ok(Self { parameters })
    }

    /// The motor's parameters.
    pub fn parameters(&self) -> &MotorParameters {
        &self.parameters
    }

    /// The electromagnetic torque Tm = Kt·i, N·m.
    #[inline]
    pub fn torque(&self, current: Current) -> Torque {
        Torque(self.parameters.torque_constant * current.value())
    }

    /// The back-EMF Ke·ωm, V, at the rotor speed `speed` (rad/s).
    #[inline]
    pub fn back_emf(&self, speed: f64) -> Voltage {
        Voltage(self.parameters.back_emf_constant * speed)
    }
}

impl Inertial for Motor {
    type Ports = MotorPorts;
    type Efforts = MotorEfforts;

    fn state_names(&self) -> &'static [&'static str] {
        &STATE_NAMES
    }

    /// Reads the shaft motion and the current from `state` (length [`Motor::STATE_COUNT`]).
    #[inline]
    fn ports(&self, state: &[f64]) -> MotorPorts {
        MotorPorts {
            shaft: RotationalMotion {
                angle: state[Self::ANGLE],
                speed: state[Self::SPEED],
            },
            current: Current(state[Self::CURRENT]),
        }
    }

    /// `L di/dt = V − R i − Ke ωm`, `dθm/dt = ωm`, `Jm dωm/dt = Kt i − Bm ωm − T_load`.
    #[inline]
    fn derivatives(&self, state: &[f64], efforts: &MotorEfforts, derivative: &mut [f64]) {
        let p = &self.parameters;
        let current = Current(state[Self::CURRENT]);
        let speed = state[Self::SPEED];

        let winding_voltage =
            efforts.voltage.value() - p.resistance * current.value() - self.back_emf(speed).value();
        let net_torque =
            self.torque(current).value() - p.viscous_friction * speed - efforts.load_torque.value();

        derivative[Self::CURRENT] = winding_voltage / p.inductance;
        derivative[Self::ANGLE] = speed;
        derivative[Self::SPEED] = net_torque / p.rotor_inertia;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn motor() -> Motor {
        Motor::new(MotorParameters::default()).unwrap()
    }

    #[test]
    fn new_rejects_invalid_parameters() {
        let err = Motor::new(MotorParameters {
            inductance: 0.0,
            ..MotorParameters::default()
        })
        .unwrap_err();
        assert_eq!(err.key, "motor.inductance");
    }

    #[test]
    fn state_names_are_the_contract() {
        let m = motor();
        assert_eq!(m.state_names(), ["current", "motor_angle", "motor_speed"]);
        assert_eq!(m.state_names().len(), Motor::STATE_COUNT);
    }

    #[test]
    fn ports_read_the_states() {
        let ports = motor().ports(&[3.0, -2.0, 7.5]);
        assert_eq!(ports.current, Current(3.0));
        assert_eq!(ports.shaft.angle, -2.0);
        assert_eq!(ports.shaft.speed, 7.5);
    }

    #[test]
    fn torque_and_back_emf_are_linear() {
        let m = motor();
        assert_relative_eq!(m.torque(Current(10.0)).value(), 1.79, max_relative = 1e-15);
        assert_relative_eq!(m.back_emf(100.0).value(), 25.0, max_relative = 1e-15);
    }

    #[test]
    fn derivatives_match_hand_formulas() {
        let m = motor();
        let p = *m.parameters();
        let (i, theta, omega, v, tl) = (4.0, 0.3, 120.0, 48.0, 0.2);
        let mut d = [0.0; 3];
        m.derivatives(
            &[i, theta, omega],
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque(tl),
            },
            &mut d,
        );
        assert_relative_eq!(
            d[0],
            (v - p.resistance * i - p.back_emf_constant * omega) / p.inductance,
            max_relative = 1e-14
        );
        assert_eq!(d[1], omega);
        assert_relative_eq!(
            d[2],
            (p.torque_constant * i - p.viscous_friction * omega - tl) / p.rotor_inertia,
            max_relative = 1e-14
        );
    }

    #[test]
    fn locked_rotor_current_settles_at_v_over_r() {
        let m = motor();
        let p = *m.parameters();
        let v = 24.0;
        let mut d = [0.0; 3];
        // At standstill with i = V/R, the winding is in equilibrium.
        m.derivatives(
            &[v / p.resistance, 0.0, 0.0],
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque(p.torque_constant * v / p.resistance),
            },
            &mut d,
        );
        assert_eq!(d, [0.0, 0.0, 0.0]);
        // At i = 0 the slope is V/L, the start of the exponential V/R·(1 − exp(−t R/L)).
        m.derivatives(
            &[0.0, 0.0, 0.0],
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque::ZERO,
            },
            &mut d,
        );
        assert_relative_eq!(d[0], v / p.inductance, max_relative = 1e-15);
    }
}
