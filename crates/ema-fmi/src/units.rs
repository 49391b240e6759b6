//! The units of the FMU's variables: one table, from which both model descriptions (FMI 2.0
//! and 3.0) write their `UnitDefinitions`, and against which every variable's `unit` and
//! `displayUnit` are checked when the catalogue is made.
//!
//! Each unit has one spelling (exponents as superscripts: `m/s²`, `kg·m²`), its SI base-unit
//! exponents (`N` is kg·m·s⁻²; `rad` counts as a base unit, as FMI allows, so that angles and
//! lengths stay apart), the factor and offset that take a value in it to the base units
//! (only `°C` has an offset), and the display units engineers read it in. FMI's conversion
//! is the same in both versions: base = factor · value + offset, and a display unit's value is
//! factor · value + offset of the unit's value.

/// SI base-unit exponents, as FMI's `BaseUnit` element has them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Dimension {
    /// Kilogram.
    pub kg: i8,
    /// Metre.
    pub m: i8,
    /// Second.
    pub s: i8,
    /// Ampere.
    pub a: i8,
    /// Kelvin.
    pub k: i8,
    /// Radian.
    pub rad: i8,
}

impl Dimension {
    /// The exponents by attribute name (`kg`, `m`, `s`, `A`, `K`, `rad`), zeros left out.
    pub fn exponents(&self) -> Vec<(&'static str, i8)> {
        [
            ("kg", self.kg),
            ("m", self.m),
            ("s", self.s),
            ("A", self.a),
            ("K", self.k),
            ("rad", self.rad),
        ]
        .into_iter()
        .filter(|(_, exponent)| *exponent != 0)
        .collect()
    }
}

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

const fn dim(kg: i8, m: i8, s: i8, a: i8, k: i8, rad: i8) -> Dimension {
    Dimension {
        kg,
        m,
        s,
        a,
        k,
        rad,
    }
}

const fn si(name: &'static str, dimension: Dimension, display: &'static [DisplayUnit]) -> Unit {
    Unit {
        name,
        dimension,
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
    si("s", dim(0, 0, 1, 0, 0, 0), &[scaled("ms", 1e3)]),
    si("Hz", dim(0, 0, -1, 0, 0, 0), &[]),
    si(
        "m",
        dim(0, 1, 0, 0, 0, 0),
        &[scaled("mm", 1e3), scaled("µm", 1e6)],
    ),
    si("m/s", dim(0, 1, -1, 0, 0, 0), &[scaled("mm/s", 1e3)]),
    si("m/s²", dim(0, 1, -2, 0, 0, 0), &[scaled("mm/s²", 1e3)]),
    si(
        "rad",
        dim(0, 0, 0, 0, 0, 1),
        &[scaled("deg", DEGREES_PER_RADIAN)],
    ),
    si(
        "rad/s",
        dim(0, 0, -1, 0, 0, 1),
        &[
            scaled("rpm", RPM_PER_RADIAN_PER_SECOND),
            scaled("deg/s", DEGREES_PER_RADIAN),
        ],
    ),
    si(
        "rad/s²",
        dim(0, 0, -2, 0, 0, 1),
        &[scaled("deg/s²", DEGREES_PER_RADIAN)],
    ),
    si("rad/(s·m)", dim(0, -1, -1, 0, 0, 1), &[]),
    si("kg", dim(1, 0, 0, 0, 0, 0), &[]),
    si("kg·m²", dim(1, 2, 0, 0, 0, 0), &[scaled("kg·cm²", 1e4)]),
    si("N", dim(1, 1, -2, 0, 0, 0), &[scaled("kN", 1e-3)]),
    si("N/s", dim(1, 1, -3, 0, 0, 0), &[scaled("kN/s", 1e-3)]),
    si(
        "N/m",
        dim(1, 0, -2, 0, 0, 0),
        &[scaled("N/mm", 1e-3), scaled("kN/mm", 1e-6)],
    ),
    si("N·s/m", dim(1, 0, -1, 0, 0, 0), &[scaled("N·s/mm", 1e-3)]),
    si("N·m", dim(1, 2, -2, 0, 0, 0), &[scaled("kN·m", 1e-3)]),
    si("N·m/A", dim(1, 2, -2, -1, 0, 0), &[]),
    si("N·m·s/rad", dim(1, 2, -1, 0, 0, -1), &[]),
    si("A", dim(0, 0, 0, 1, 0, 0), &[]),
    si("A/s", dim(0, 0, -1, 1, 0, 0), &[]),
    si("A·s", dim(0, 0, 1, 1, 0, 0), &[]),
    si("A/rad", dim(0, 0, 0, 1, 0, -1), &[]),
    si("A·s/rad", dim(0, 0, 1, 1, 0, -1), &[]),
    si("V", dim(1, 2, -3, -1, 0, 0), &[]),
    si("V/s", dim(1, 2, -4, -1, 0, 0), &[]),
    si("V/A", dim(1, 2, -3, -2, 0, 0), &[]),
    si("V/(A·s)", dim(1, 2, -4, -2, 0, 0), &[]),
    si("V·s/rad", dim(1, 2, -2, -1, 0, -1), &[]),
    si("Ω", dim(1, 2, -3, -2, 0, 0), &[]),
    si("H", dim(1, 2, -2, -2, 0, 0), &[]),
    si("1/K", dim(0, 0, 0, 0, -1, 0), &[]),
    si("J/K", dim(1, 2, -2, 0, -1, 0), &[]),
    si("K/W", dim(-1, -2, 3, 0, 1, 0), &[]),
    Unit {
        name: "°C",
        dimension: dim(0, 0, 0, 0, 1, 0),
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

    /// The exponents of an SI unit symbol, from its definition.
    fn atom(symbol: &str) -> Dimension {
        match symbol {
            "1" => dim(0, 0, 0, 0, 0, 0),
            "s" => dim(0, 0, 1, 0, 0, 0),
            "m" => dim(0, 1, 0, 0, 0, 0),
            "kg" => dim(1, 0, 0, 0, 0, 0),
            "A" => dim(0, 0, 0, 1, 0, 0),
            "K" | "°C" => dim(0, 0, 0, 0, 1, 0),
            "rad" => dim(0, 0, 0, 0, 0, 1),
            // The derived units, from the base units: N = kg·m/s², J = N·m, W = J/s,
            // V = W/A, Ω = V/A, H = V·s/A, Hz = 1/s.
            "N" => dim(1, 1, -2, 0, 0, 0),
            "J" => dim(1, 2, -2, 0, 0, 0),
            "W" => dim(1, 2, -3, 0, 0, 0),
            "V" => dim(1, 2, -3, -1, 0, 0),
            "Ω" => dim(1, 2, -3, -2, 0, 0),
            "H" => dim(1, 2, -2, -2, 0, 0),
            "Hz" => dim(0, 0, -1, 0, 0, 0),
            other => panic!("unknown symbol `{other}`"),
        }
    }

    fn times(a: Dimension, b: Dimension, sign: i8) -> Dimension {
        dim(
            a.kg + sign * b.kg,
            a.m + sign * b.m,
            a.s + sign * b.s,
            a.a + sign * b.a,
            a.k + sign * b.k,
            a.rad + sign * b.rad,
        )
    }

    /// A product of symbols (`N·m·s`, `kg·m²`, `(A·s)`).
    fn product(text: &str) -> Dimension {
        let text = text.trim_start_matches('(').trim_end_matches(')');
        text.split('·').fold(Dimension::default(), |acc, factor| {
            let (symbol, power) = match factor.strip_suffix('²') {
                Some(symbol) => (symbol, 2),
                None => match factor.strip_suffix('³') {
                    Some(symbol) => (symbol, 3),
                    None => (factor, 1),
                },
            };
            (0..power).fold(acc, |acc, _| times(acc, atom(symbol), 1))
        })
    }

    /// The exponents a unit's spelling says: `numerator/denominator`, each a product.
    fn parsed(name: &str) -> Dimension {
        match name.split_once('/') {
            Some((numerator, denominator)) => times(product(numerator), product(denominator), -1),
            None => product(name),
        }
    }

    #[test]
    fn every_unit_s_exponents_are_those_its_spelling_says() {
        for unit in UNITS {
            assert_eq!(unit.dimension, parsed(unit.name), "{}", unit.name);
        }
    }

    #[test]
    fn known_quantities_have_their_si_exponents() {
        let exponents = |name: &str| find(name).unwrap().dimension.exponents();
        assert_eq!(exponents("N"), [("kg", 1), ("m", 1), ("s", -2)]);
        assert_eq!(
            exponents("N·m/A"),
            [("kg", 1), ("m", 2), ("s", -2), ("A", -1)]
        );
        assert_eq!(exponents("V"), [("kg", 1), ("m", 2), ("s", -3), ("A", -1)]);
        assert_eq!(exponents("Ω"), [("kg", 1), ("m", 2), ("s", -3), ("A", -2)]);
        assert_eq!(exponents("N/m"), [("kg", 1), ("s", -2)]);
        assert_eq!(exponents("m/s²"), [("m", 1), ("s", -2)]);
        assert_eq!(exponents("kg·m²"), [("kg", 1), ("m", 2)]);
        // The motor's torque constant and its back-EMF constant are the same quantity in SI
        // (N·m/A = V·s, the radian apart).
        let torque_constant = find("N·m/A").unwrap().dimension;
        let back_emf = find("V·s/rad").unwrap().dimension;
        assert_eq!(times(back_emf, atom("rad"), 1), torque_constant);
    }

    #[test]
    fn one_spelling_per_unit_and_display_conversions_are_right() {
        for (i, unit) in UNITS.iter().enumerate() {
            assert!(
                !unit.name.chars().any(|c| c.is_ascii_digit() && c != '1'),
                "{}: exponents are written as superscripts",
                unit.name
            );
            assert!(
                UNITS[i + 1..].iter().all(|other| other.name != unit.name),
                "{} twice",
                unit.name
            );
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
