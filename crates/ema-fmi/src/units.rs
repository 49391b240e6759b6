//! The units of the FMU's variables: one table, from which both model descriptions (FMI 2.0
//! and 3.0) write their `UnitDefinitions`, and against which every variable's `unit` and
//! `displayUnit` are checked when the catalogue is made.
//!
//! Each unit has one spelling (exponents as superscripts: `m/s²`, `kg·m²`) and its SI
//! base-unit exponents (`N` is kg·m·s⁻²; `rad` counts as a base unit, as FMI allows, so that
//! angles and lengths stay apart), both taken from the workspace's one table of units
//! ([`ema_solver::params::unit::UNITS`], which the parameters' declarations use too); here are
//! the factor and offset that take a value in it to the base units
//! (only `°C` has an offset), and the display units engineers read it in. FMI's conversion
//! is the same in both versions: base = factor · value + offset, and a display unit's value is
//! factor · value + offset of the unit's value.

/// SI base-unit exponents, as FMI's `BaseUnit` element has them: the workspace's one
/// definition, [`ema_solver::params::unit`].
pub use ema_solver::params::Dimension;

/// A display unit of a unit: its value is `factor · value + offset` of the unit's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayUnit {
    /// Its name (`mm`, `rpm`).
    pub name: &'static str,
    /// Display value per unit value.
    pub factor: f64,
    /// Added after the factor.
    pub offset: f64,
}

/// A unit of the FMU's variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// Its one spelling (`N·m/A`).
    pub name: &'static str,
    /// Its base-unit exponents.
    pub dimension: Dimension,
    /// Base-unit value per value in this unit.
    pub factor: f64,
    /// Added after the factor (`°C` to K: 273.15).
    pub offset: f64,
    /// The display units it is read in; the first is every variable's `displayUnit`.
    pub display: &'static [DisplayUnit],
}

/// The workspace's `unit`, with display units and no conversion.
const fn si(unit: ema_solver::params::Unit, display: &'static [DisplayUnit]) -> Unit {
    Unit {
        name: unit.name,
        dimension: unit.dimension,
        factor: 1.0,
        offset: 0.0,
        display,
    }
}

const fn scaled(name: &'static str, factor: f64) -> DisplayUnit {
    DisplayUnit {
        name,
        factor,
        offset: 0.0,
    }
}

const DEGREES_PER_RADIAN: f64 = 180.0 / std::f64::consts::PI;
const RPM_PER_RADIAN_PER_SECOND: f64 = 30.0 / std::f64::consts::PI;

/// Every unit a variable of the FMU may have (exponents: kg, m, s, A, K, rad).
pub const UNITS: &[Unit] = &[
    si(ema_solver::unit!("s"), &[scaled("ms", 1e3)]),
    si(ema_solver::unit!("Hz"), &[]),
    si(
        ema_solver::unit!("m"),
        &[scaled("mm", 1e3), scaled("µm", 1e6)],
    ),
    si(ema_solver::unit!("m/s"), &[scaled("mm/s", 1e3)]),
    si(ema_solver::unit!("m/s²"), &[scaled("mm/s²", 1e3)]),
    si(
        ema_solver::unit!("rad"),
        &[scaled("deg", DEGREES_PER_RADIAN)],
    ),
    si(
        ema_solver::unit!("rad/s"),
        &[
            scaled("rpm", RPM_PER_RADIAN_PER_SECOND),
            scaled("deg/s", DEGREES_PER_RADIAN),
        ],
    ),
    si(
        ema_solver::unit!("rad/s²"),
        &[scaled("deg/s²", DEGREES_PER_RADIAN)],
    ),
    si(ema_solver::unit!("rad/(s·m)"), &[]),
    si(ema_solver::unit!("kg"), &[]),
    si(ema_solver::unit!("kg·m²"), &[scaled("kg·cm²", 1e4)]),
    si(ema_solver::unit!("N"), &[scaled("kN", 1e-3)]),
    si(ema_solver::unit!("N/s"), &[scaled("kN/s", 1e-3)]),
    si(
        ema_solver::unit!("N/m"),
        &[scaled("N/mm", 1e-3), scaled("kN/mm", 1e-6)],
    ),
    si(ema_solver::unit!("N·s/m"), &[scaled("N·s/mm", 1e-3)]),
    si(ema_solver::unit!("N·m"), &[scaled("kN·m", 1e-3)]),
    si(ema_solver::unit!("N·m/A"), &[]),
    si(ema_solver::unit!("N·m·s/rad"), &[]),
    si(ema_solver::unit!("A"), &[]),
    si(ema_solver::unit!("A/s"), &[]),
    si(ema_solver::unit!("A·s"), &[]),
    si(ema_solver::unit!("A/rad"), &[]),
    si(ema_solver::unit!("A·s/rad"), &[]),
    si(ema_solver::unit!("V"), &[]),
    si(ema_solver::unit!("V/s"), &[]),
    si(ema_solver::unit!("V/A"), &[]),
    si(ema_solver::unit!("V/(A·s)"), &[]),
    si(ema_solver::unit!("V·s/rad"), &[]),
    si(ema_solver::unit!("Ω"), &[]),
    si(ema_solver::unit!("H"), &[]),
    si(ema_solver::unit!("1/K"), &[]),
    si(ema_solver::unit!("J/K"), &[]),
    si(ema_solver::unit!("K/W"), &[]),
    Unit {
        name: "°C",
        dimension: ema_solver::unit!("°C").dimension,
        factor: 1.0,
        offset: 273.15,
        display: &[
            DisplayUnit {
                name: "K",
                factor: 1.0,
                offset: 273.15,
            },
            DisplayUnit {
                name: "°F",
                factor: 1.8,
                offset: 32.0,
            },
        ],
    },
];

/// The unit spelt `name`.
pub fn find(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|unit| unit.name == name)
}

/// The display unit a variable in `unit` is shown in, if engineers read it in another.
pub fn display_unit(unit: &str) -> Option<&'static str> {
    let unit = find(unit)?;
    // A temperature in °C is read in °C: its display units are for conversion only.
    if unit.offset != 0.0 {
        return None;
    }
    unit.display.first().map(|display| display.name)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn every_unit_is_the_workspace_s_unit_of_its_spelling() {
        for unit in UNITS {
            let shared = ema_solver::params::unit::find(unit.name).unwrap();
            assert_eq!(unit.dimension, shared.dimension, "{}", unit.name);
            assert_eq!(
                Some(unit.dimension),
                ema_solver::params::unit::parse(unit.name),
                "{}",
                unit.name
            );
        }
        let exponents = |name: &str| find(name).unwrap().dimension.exponents();
        assert_eq!(exponents("Ω"), [("kg", 1), ("m", 2), ("s", -3), ("A", -2)]);
    }

    #[test]
    fn each_unit_once_and_display_conversions_are_right() {
        // The spellings are the workspace table's (checked there); each is listed here once.
        for (i, unit) in UNITS.iter().enumerate() {
            let twice = UNITS[i + 1..].iter().any(|other| other.name == unit.name);
            assert!(!twice, "{} twice", unit.name);
        }
        let display = |unit: &str, name: &str| {
            *find(unit)
                .unwrap()
                .display
                .iter()
                .find(|d| d.name == name)
                .unwrap()
        };
        let value = |d: DisplayUnit, x: f64| d.factor * x + d.offset;
        // 1 mm, 1 revolution per minute, a right angle, the freezing and boiling points.
        assert!((value(display("m", "mm"), 1e-3) - 1.0).abs() < 1e-12);
        let one_rpm = 2.0 * std::f64::consts::PI / 60.0;
        assert!((value(display("rad/s", "rpm"), one_rpm) - 1.0).abs() < 1e-12);
        let right_angle = std::f64::consts::FRAC_PI_2;
        assert!((value(display("rad", "deg"), right_angle) - 90.0).abs() < 1e-12);
        assert!((value(display("°C", "°F"), 100.0) - 212.0).abs() < 1e-12);
        assert!((value(display("°C", "K"), 0.0) - 273.15).abs() < 1e-12);
        let celsius = find("°C").unwrap();
        assert_eq!(celsius.factor * 0.0 + celsius.offset, 273.15);
    }
}
