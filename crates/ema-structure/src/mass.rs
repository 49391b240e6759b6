//! A rigid translating mass: two states, position and velocity.

use ema_solver::ParameterError;
use ema_solver::block::Inertial;
use ema_solver::params::check_positive;
use ema_solver::ports::{Force, TranslationalMotion};

/// A point mass on the actuator axis, states `[position (m), velocity (m/s)]`:
/// `dx/dt = v`, `dv/dt = F/m` with F the net force on it (N).
///
/// As an [`Inertial`] part it shows its [`TranslationalMotion`] read from its states and takes
/// the net [`Force`] that the system has summed from its neighbours.
///
/// ```
/// use ema_solver::block::Inertial;
/// use ema_solver::ports::Force;
/// use ema_structure::Mass;
/// let nut = Mass::new(3.0, "structure.nut_mass", &["nut_position", "nut_velocity"])?;
/// let mut derivative = [0.0; 2];
/// nut.derivatives(&[0.0, 0.5], &Force(6.0), &mut derivative);
/// assert_eq!(derivative, [0.5, 2.0]);
/// # Ok::<(), ema_solver::ParameterError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mass {
    mass: f64,
    state_names: &'static [&'static str; 2],
}

impl Mass {
    /// A mass of `mass` kg (> 0, checked under `key`, e.g. `structure.nut_mass`) whose states
    /// are called `state_names` (position first, then velocity).
    pub fn new(
        mass: f64,
        key: &str,
        state_names: &'static [&'static str; 2],
    ) -> Result<Self, ParameterError> {
        check_positive(key, mass, "kg")?;
        Ok(Self { mass, state_names })
    }

    /// The mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Kinetic energy `½·m·v²`, J, at velocity `velocity` (m/s).
    pub fn kinetic_energy(&self, velocity: f64) -> f64 {
        0.5 * self.mass * velocity * velocity
    }
}

impl Inertial for Mass {
    type Ports = TranslationalMotion;
    type Efforts = Force;

    fn state_names(&self) -> &'static [&'static str] {
        self.state_names
    }

    /// Position and velocity from the part's slice; a slice shorter than two states (a wiring
    /// error) gives NaN, which the solver reports as a non-finite state rather than a panic.
    #[inline]
    fn ports(&self, state: &[f64]) -> TranslationalMotion {
        match state {
            [position, velocity, ..] => TranslationalMotion {
                position: *position,
                velocity: *velocity,
            },
            _ => TranslationalMotion {
                position: f64::NAN,
                velocity: f64::NAN,
            },
        }
    }

    /// `[v, F/m]`; slices shorter than two states are left untouched (see [`Mass::ports`]).
    #[inline]
    fn derivatives(&self, state: &[f64], net_force: &Force, derivative: &mut [f64]) {
        if let ([_, velocity, ..], [position_rate, velocity_rate, ..]) = (state, derivative) {
            *position_rate = *velocity;
            *velocity_rate = net_force.value() / self.mass;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: &[&str; 2] = &["x", "v"];

    #[test]
    fn invalid_mass_names_the_key() {
        for bad in [0.0, -3.0, f64::NAN] {
            let err = Mass::new(bad, "structure.rod_mass", NAMES).unwrap_err();
            assert_eq!(err.key, "structure.rod_mass");
        }
    }

    #[test]
    fn ports_states_and_energy() {
        let m = Mass::new(4.0, "m", NAMES).unwrap();
        assert_eq!(m.state_names(), ["x", "v"]);
        let ports = m.ports(&[1.5, -2.0]);
        assert_eq!(ports.position, 1.5);
        assert_eq!(ports.velocity, -2.0);
        assert_eq!(m.kinetic_energy(-2.0), 8.0);
        assert_eq!(m.mass(), 4.0);
    }

    #[test]
    fn newton_second_law() {
        let m = Mass::new(2.0, "m", NAMES).unwrap();
        let mut d = [f64::NAN; 2];
        m.derivatives(&[0.3, -0.7], &Force(-5.0), &mut d);
        assert_eq!(d, [-0.7, -2.5]);
    }

    #[test]
    fn short_slices_do_not_panic() {
        let m = Mass::new(2.0, "m", NAMES).unwrap();
        assert!(m.ports(&[1.0]).velocity.is_nan());
        let mut d = [7.0];
        m.derivatives(&[1.0], &Force(1.0), &mut d);
        assert_eq!(d, [7.0]);
    }
}
