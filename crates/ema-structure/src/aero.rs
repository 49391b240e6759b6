//! The aerodynamic hinge load on the control surface, referred to the rod travel.

use ema_solver::ParameterError;
use ema_solver::params::check_non_negative;
use ema_solver::ports::{Force, TranslationalMotion};

/// The hinge load `Faero = k_aero·xs + F_ext` (N) that resists the surface's travel: it acts
/// on the surface as `−Faero` (`ms·vs' = Ft − Faero`). A positive `F_ext` resists extension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AerodynamicLoad {
    stiffness: f64,
}

impl AerodynamicLoad {
    /// A load of aerodynamic stiffness `stiffness` N/m (≥ 0, checked as
    /// `structure.aero_stiffness`).
    pub fn new(stiffness: f64) -> Result<Self, ParameterError> {
        check_non_negative("structure.aero_stiffness", stiffness, "N/m")?;
        Ok(Self { stiffness })
    }

    /// Aerodynamic stiffness k_aero, N/m.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// `Faero = k_aero·xs + F_ext`: the load resisting the surface at `surface.position`.
    #[inline]
    pub fn force(&self, surface: TranslationalMotion, external_force: Force) -> Force {
        Force(self.stiffness * surface.position) + external_force
    }

    /// Energy stored in the aerodynamic spring, `½·k_aero·xs²`, J.
    pub fn strain_energy(&self, surface_position: f64) -> f64 {
        0.5 * self.stiffness * surface_position * surface_position
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_is_stiffness_times_travel_plus_external_force() {
        let load = AerodynamicLoad::new(1e5).unwrap();
        let surface = TranslationalMotion {
            position: 2e-3,
            velocity: 5.0,
        };
        assert_eq!(load.force(surface, Force(-50.0)).value(), 150.0);
        assert_eq!(
            load.force(TranslationalMotion::GROUND, Force::ZERO).value(),
            0.0
        );
        assert_eq!(load.strain_energy(2e-3), 0.2);
        assert_eq!(load.stiffness(), 1e5);
        assert_eq!(
            AerodynamicLoad::new(-1.0).unwrap_err().key,
            "structure.aero_stiffness"
        );
        assert!(AerodynamicLoad::new(0.0).is_ok());
    }
}
