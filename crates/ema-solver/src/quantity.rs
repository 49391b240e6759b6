//! What a signal, an input or a state carries: one type per physical quantity, each with its
//! SI unit stated once.
//!
//! A [`crate::model::Signal`], [`crate::model::Input`] or state is declared with a quantity
//! type, so the wiring is checked by the compiler and the model knows each variable's unit:
//! what the FMU's model description, a trace's header or a plot's axis says comes from here,
//! never from the variable's name. The effort types of [`crate::ports`] are quantities too.
//!
//! Contract: `Q::UNIT` is the SI unit of every value of quantity `Q` the model holds, one
//! of the workspace's table of units ([`crate::params::unit::UNITS`], checked when the
//! program is compiled), with its dimensions.

use crate::params::Unit;

/// A physical quantity a model variable carries, and its SI unit.
pub trait PhysicalQuantity {
    /// The SI unit (`m`, `N·m`; [`Unit::DIMENSIONLESS`] for a pure number).
    const UNIT: Unit;
}

/// Declares the marker types: a quantity with no value type of its own (the value is the
/// model's scalar), only its unit.
macro_rules! marker {
    ($(#[$doc:meta])* $name:ident, dimensionless) => {
        $(#[$doc])*
        #[doc = "\n\nDimensionless."]
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct $name;

        impl PhysicalQuantity for $name {
            const UNIT: Unit = Unit::DIMENSIONLESS;
        }
    };
    ($(#[$doc:meta])* $name:ident, $unit:literal) => {
        $(#[$doc])*
        #[doc = concat!("\n\nUnit: ", $unit, ".")]
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct $name;

        impl PhysicalQuantity for $name {
            const UNIT: Unit = crate::unit!($unit);
        }
    };
}

marker!(
    /// A length (a position, a deflection, a position error).
    Length,
    "m"
);
marker!(
    /// A translational velocity.
    Velocity,
    "m/s"
);
marker!(
    /// An angle.
    Angle,
    "rad"
);
marker!(
    /// An angular speed.
    AngularSpeed,
    "rad/s"
);
marker!(
    /// A power (a power term, a meter's reading).
    Power,
    "W"
);
marker!(
    /// An energy (a power term's integral since the start).
    Energy,
    "J"
);
marker!(
    /// An electrical resistance.
    Resistance,
    "Ω"
);
marker!(
    /// A dimensionless factor (a scale on a constant).
    Ratio,
    dimensionless
);
marker!(
    /// An activation: 0 before an event's onset (a fault's), 1 from it on.
    Activation,
    dimensionless
);
marker!(
    /// A temperature on the Celsius scale (a winding's or a housing's).
    Temperature,
    "°C"
);
marker!(
    /// A temperature difference (a node's rise above ambient).
    TemperatureDifference,
    "K"
);
marker!(
    /// The time integral of a current squared (what an RMS current is computed from).
    CurrentSquaredTime,
    "A²·s"
);
