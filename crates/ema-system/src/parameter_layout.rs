//! The layout of the parameter file: its sections in file order, the fields of each (from
//! the crate of its part), and the name of the fault tables beside them. The parameter set
//! reads and writes it, the errors name it, the fault schedule reads its own tables from it.

use ema_control::ControllerParameters;
use ema_motor::{MotorParameters, ThermalParameters};
use ema_prsm::{GearParameters, PrsmParameters};
use ema_structure::{LoadParameters, StructureParameters};

/// The sections of the parameter file, in file order.
pub const SECTIONS: [&str; 7] = [
    "motor",
    "controller",
    "gear",
    "prsm",
    "structure",
    "load",
    "thermal",
];

/// The name of the parameter file's fault tables (`[[fault]]`).
pub const FAULT_TABLE: &str = "fault";

/// The sections of the parameter file, each with the (field, unit and meaning) list of its
/// crate.
pub(crate) fn sections() -> [(&'static str, &'static [(&'static str, &'static str)]); 7] {
    [
        ("motor", MotorParameters::describe()),
        ("controller", ControllerParameters::describe()),
        ("gear", GearParameters::describe()),
        ("prsm", PrsmParameters::describe()),
        ("structure", StructureParameters::describe()),
        ("load", LoadParameters::describe()),
        ("thermal", ThermalParameters::describe()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_constant_matches_the_file_layout() {
        let names: Vec<&str> = sections().iter().map(|(name, _)| *name).collect();
        assert_eq!(names, SECTIONS);
    }
}
