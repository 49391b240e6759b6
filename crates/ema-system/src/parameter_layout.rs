//! The layout of the parameter file: its sections in file order, the fields of each (from
//! the crate of its part), and the name of the fault tables beside them. The parameter set
//! reads and writes it, the errors name it, the fault schedule reads its own tables from it.

use ema_control::ControllerParameters;
use ema_motor::{MotorParameters, ThermalParameters};
use ema_prsm::{GearParameters, PrsmParameters};
use ema_solver::params::{Declaration, Section};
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

/// The sections of the parameter file, in file order, each with the declarations of its
/// fields (from the crate of its part): what `ema params` comments, the FMU describes and
/// bounds, and the Python docstrings state.
pub fn sections() -> [(&'static str, Vec<&'static Declaration>); 7] {
    fn of<P: Section>() -> (&'static str, Vec<&'static Declaration>) {
        (P::NAME, P::declarations().collect())
    }
    [
        of::<MotorParameters>(),
        of::<ControllerParameters>(),
        of::<GearParameters>(),
        of::<PrsmParameters>(),
        of::<StructureParameters>(),
        of::<LoadParameters>(),
        of::<ThermalParameters>(),
    ]
}

/// The declaration of the parameter at dotted `key` (`prsm.clearance`), if there is one.
pub fn declaration(key: &str) -> Option<&'static Declaration> {
    let (section, field) = key.split_once('.')?;
    sections()
        .into_iter()
        .find(|(name, _)| *name == section)?
        .1
        .into_iter()
        .find(|declaration| declaration.key == field)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_constant_matches_the_file_layout() {
        let names: Vec<&str> = sections().iter().map(|(name, _)| *name).collect();
        assert_eq!(names, SECTIONS);
    }

    /// Every field of every section struct has exactly one declaration: the keys of the
    /// default set as serde writes them are the declared keys, none twice. (The order is each
    /// section's own test's.)
    #[test]
    fn every_serialised_field_has_exactly_one_declaration() {
        let table = toml::Table::try_from(crate::EmaParameters::default()).unwrap();
        let serialised: Vec<&str> = table.keys().map(String::as_str).collect();
        let mut sorted_sections = SECTIONS.to_vec();
        sorted_sections.sort_unstable();
        let mut serialised_sorted = serialised.clone();
        serialised_sorted.sort_unstable();
        assert_eq!(serialised_sorted, sorted_sections);
        for (section, declarations) in sections() {
            let fields = table[section].as_table().unwrap();
            let written = toml::to_string(&table[section]).unwrap();
            let in_order: Vec<&str> = written
                .lines()
                .filter_map(|line| line.split_once(" = ").map(|(key, _)| key))
                .collect();
            let declared: Vec<&str> = declarations.iter().map(|d| d.key).collect();
            assert_eq!(fields.len(), declared.len(), "{section}");
            let mut a = in_order.clone();
            let mut b = declared.clone();
            a.sort_unstable();
            b.sort_unstable();
            b.dedup();
            assert_eq!(a, b, "{section}: one declaration per field");
            assert_eq!(declared.len(), b.len(), "{section}: a key declared twice");
        }
    }

    /// Each declared unit's spelling says the dimensions it carries, read from the SI
    /// definitions of its symbols.
    #[test]
    fn every_declared_unit_s_spelling_parses_to_its_dimensions() {
        let mut numbers = 0;
        for (section, declarations) in sections() {
            for declaration in declarations {
                let Some(unit) = declaration.unit() else {
                    continue;
                };
                numbers += 1;
                assert_eq!(
                    ema_solver::params::unit::parse(unit.name),
                    Some(unit.dimension),
                    "{section}.{}: `{}`",
                    declaration.key,
                    unit.name
                );
            }
        }
        assert_eq!(numbers, 47);
    }

    #[test]
    fn a_declaration_is_found_by_its_dotted_key() {
        assert_eq!(declaration("prsm.clearance").unwrap().key, "clearance");
        assert_eq!(
            declaration("motor.resistance")
                .unwrap()
                .unit()
                .unwrap()
                .name,
            "Ω"
        );
        assert!(declaration("prsm.nothing").is_none());
        assert!(declaration("clearance").is_none());
    }
}
