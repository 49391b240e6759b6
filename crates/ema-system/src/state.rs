//! The flat state vector of the reference EMA: 14 named states, each owned by one block.

/// Index of each state in the flat state vector (`state[StateIndex::RodPosition as usize]`).
///
/// The blocks own contiguous slices: motor `[Current, MotorAngle, MotorSpeed]`, then one
/// `[position, velocity]` pair per mass (housing, nut, rod, surface), then the controller's
/// `[SpeedIntegrator, CurrentIntegrator, FilteredForce]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(usize)]
pub enum StateIndex {
    /// Motor current i, A.
    Current = 0,
    /// Motor angle θm, rad.
    MotorAngle,
    /// Motor speed ωm, rad/s.
    MotorSpeed,
    /// Housing position xh, m.
    HousingPosition,
    /// Housing velocity vh, m/s.
    HousingVelocity,
    /// Nut position xn, m.
    NutPosition,
    /// Nut velocity vn, m/s.
    NutVelocity,
    /// Output rod position xr, m.
    RodPosition,
    /// Output rod velocity vr, m/s.
    RodVelocity,
    /// Control surface travel at the arm xs, m (surface angle = xs / arm).
    SurfacePosition,
    /// Control surface velocity at the arm vs, m/s.
    SurfaceVelocity,
    /// Speed-loop integrator zv, A.
    SpeedIntegrator,
    /// Current-loop integrator zi, V.
    CurrentIntegrator,
    /// Low-pass-filtered transmission force zf, N.
    FilteredForce,
}

/// Number of states.
pub const STATE_COUNT: usize = 14;

/// Names of the states in vector order; the CSV columns and the linear model use them.
pub const STATE_NAMES: [&str; STATE_COUNT] = [
    "current",
    "motor_angle",
    "motor_speed",
    "housing_position",
    "housing_velocity",
    "nut_position",
    "nut_velocity",
    "rod_position",
    "rod_velocity",
    "surface_position",
    "surface_velocity",
    "speed_integrator",
    "current_integrator",
    "filtered_force",
];

impl StateIndex {
    /// Every state in vector order.
    pub const ALL: [StateIndex; STATE_COUNT] = [
        StateIndex::Current,
        StateIndex::MotorAngle,
        StateIndex::MotorSpeed,
        StateIndex::HousingPosition,
        StateIndex::HousingVelocity,
        StateIndex::NutPosition,
        StateIndex::NutVelocity,
        StateIndex::RodPosition,
        StateIndex::RodVelocity,
        StateIndex::SurfacePosition,
        StateIndex::SurfaceVelocity,
        StateIndex::SpeedIntegrator,
        StateIndex::CurrentIntegrator,
        StateIndex::FilteredForce,
    ];

    /// Position in the state vector.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The state's name (`"rod_position"`).
    pub const fn name(self) -> &'static str {
        STATE_NAMES[self as usize]
    }

    /// The state called `name`, if there is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|s| s.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_indices_agree() {
        for (i, state) in StateIndex::ALL.iter().enumerate() {
            assert_eq!(state.index(), i);
            assert_eq!(StateIndex::from_name(state.name()), Some(*state));
        }
        assert_eq!(StateIndex::RodPosition.name(), "rod_position");
        assert_eq!(StateIndex::from_name("x7"), None);
    }
}
