//! Units with their SI dimensions: one table, the one spelling of each unit a parameter, an
//! input, a state or a signal of the workspace may have, and its SI base-unit exponents.
//!
//! Exponents are written as superscripts (`m/s²`, `kg·m²`); `rad` counts as a base unit (as
//! FMI allows) so that angles and lengths stay apart; a dimensionless number has the empty
//! spelling. [`crate::unit!`] takes a spelling to its unit when the program is compiled, so a
//! declaration cannot name a unit the table lacks.

/// SI base-unit exponents (kg, m, s, A, K, and rad counted as a base unit).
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
    /// The exponents by base-unit symbol (`kg`, `m`, `s`, `A`, `K`, `rad`), zeros left out.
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

    /// Whether every exponent is zero.
    pub fn is_dimensionless(&self) -> bool {
        self.exponents().is_empty()
    }
}

/// A unit: its one spelling and its SI base-unit exponents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// Its one spelling (`N·m/A`; empty for a dimensionless number).
    pub name: &'static str,
    /// Its base-unit exponents.
    pub dimension: Dimension,
}

impl Unit {
    /// A dimensionless number (a ratio, an efficiency, a friction coefficient).
    pub const DIMENSIONLESS: Unit = Unit {
        name: "",
        dimension: dim(0, 0, 0, 0, 0, 0),
    };

    /// Whether this is [`Unit::DIMENSIONLESS`].
    pub fn is_dimensionless(&self) -> bool {
        self.name.is_empty()
    }
}

/// The unit spelt `name` in [`UNITS`] (the empty spelling: [`Unit::DIMENSIONLESS`]), in a
/// form a constant can call; [`crate::unit!`] makes an unknown spelling a compile error.
pub const fn named(name: &str) -> Option<Unit> {
    if name.is_empty() {
        return Some(Unit::DIMENSIONLESS);
    }
    let mut i = 0;
    while i < UNITS.len() {
        if same(UNITS[i].name.as_bytes(), name.as_bytes()) {
            return Some(UNITS[i]);
        }
        i += 1;
    }
    None
}

/// The unit of a spelling, looked up when the program is compiled: `unit!("N·m/A")`. A
/// spelling [`UNITS`] lacks does not compile.
#[macro_export]
macro_rules! unit {
    ($name:literal) => {
        const {
            #[allow(
                clippy::panic,
                reason = "evaluated at compile time: an unknown spelling is a compile error"
            )]
            let unit = match $crate::params::unit::named($name) {
                Some(unit) => unit,
                None => panic!(concat!(
                    "no unit `",
                    $name,
                    "` in ema_solver::params::unit::UNITS"
                )),
            };
            unit
        }
    };
}

const fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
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

const fn unit(name: &'static str, dimension: Dimension) -> Unit {
    Unit { name, dimension }
}

/// Every unit of the workspace (exponents: kg, m, s, A, K, rad).
pub const UNITS: &[Unit] = &[
    unit("s", dim(0, 0, 1, 0, 0, 0)),
    unit("Hz", dim(0, 0, -1, 0, 0, 0)),
    unit("m", dim(0, 1, 0, 0, 0, 0)),
    unit("m/s", dim(0, 1, -1, 0, 0, 0)),
    unit("m/s²", dim(0, 1, -2, 0, 0, 0)),
    unit("rad", dim(0, 0, 0, 0, 0, 1)),
    unit("rad/s", dim(0, 0, -1, 0, 0, 1)),
    unit("rad/s²", dim(0, 0, -2, 0, 0, 1)),
    unit("rad/(s·m)", dim(0, -1, -1, 0, 0, 1)),
    unit("kg", dim(1, 0, 0, 0, 0, 0)),
    unit("kg·m²", dim(1, 2, 0, 0, 0, 0)),
    unit("N", dim(1, 1, -2, 0, 0, 0)),
    unit("N/s", dim(1, 1, -3, 0, 0, 0)),
    unit("N/m", dim(1, 0, -2, 0, 0, 0)),
    unit("N·s/m", dim(1, 0, -1, 0, 0, 0)),
    unit("N·m", dim(1, 2, -2, 0, 0, 0)),
    unit("N·m/A", dim(1, 2, -2, -1, 0, 0)),
    unit("N·m·s/rad", dim(1, 2, -1, 0, 0, -1)),
    unit("A", dim(0, 0, 0, 1, 0, 0)),
    unit("A/s", dim(0, 0, -1, 1, 0, 0)),
    unit("A·s", dim(0, 0, 1, 1, 0, 0)),
    unit("A/rad", dim(0, 0, 0, 1, 0, -1)),
    unit("A·s/rad", dim(0, 0, 1, 1, 0, -1)),
    unit("V", dim(1, 2, -3, -1, 0, 0)),
    unit("V/s", dim(1, 2, -4, -1, 0, 0)),
    unit("V/A", dim(1, 2, -3, -2, 0, 0)),
    unit("V/(A·s)", dim(1, 2, -4, -2, 0, 0)),
    unit("V·s/rad", dim(1, 2, -2, -1, 0, -1)),
    unit("Ω", dim(1, 2, -3, -2, 0, 0)),
    unit("H", dim(1, 2, -2, -2, 0, 0)),
    unit("W", dim(1, 2, -3, 0, 0, 0)),
    unit("J", dim(1, 2, -2, 0, 0, 0)),
    unit("A²·s", dim(0, 0, 1, 2, 0, 0)),
    unit("K", dim(0, 0, 0, 0, 1, 0)),
    unit("1/K", dim(0, 0, 0, 0, -1, 0)),
    unit("J/K", dim(1, 2, -2, 0, -1, 0)),
    unit("K/W", dim(-1, -2, 3, 0, 1, 0)),
    // A temperature difference has the kelvin's dimension; the offset of °C to K is a matter
    // of conversion, which the front ends that convert hold.
    unit("°C", dim(0, 0, 0, 0, 1, 0)),
];

/// The unit spelt `name`, if [`UNITS`] has it (the empty spelling: dimensionless).
pub fn find(name: &str) -> Option<Unit> {
    if name.is_empty() {
        return Some(Unit::DIMENSIONLESS);
    }
    UNITS.iter().find(|unit| unit.name == name).copied()
}

/// The exponents a unit's spelling says, read from the definitions of the SI symbols:
/// `numerator/denominator`, each a product of symbols with superscript powers (`N·m·s`,
/// `kg·m²`, `(A·s)`), `1` for none. `None` for a symbol it does not know.
pub fn parse(spelling: &str) -> Option<Dimension> {
    match spelling.split_once('/') {
        Some((numerator, denominator)) => {
            Some(times(product(numerator)?, product(denominator)?, -1))
        }
        None if spelling.is_empty() => Some(Dimension::default()),
        None => product(spelling),
    }
}

/// The exponents of an SI symbol, from its definition.
fn atom(symbol: &str) -> Option<Dimension> {
    Some(match symbol {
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
        _ => return None,
    })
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

fn product(text: &str) -> Option<Dimension> {
    let text = text.trim_start_matches('(').trim_end_matches(')');
    text.split('·')
        .try_fold(Dimension::default(), |acc, factor| {
            let (symbol, power) = if let Some(symbol) = factor.strip_suffix('²') {
                (symbol, 2)
            } else if let Some(symbol) = factor.strip_suffix('³') {
                (symbol, 3)
            } else {
                (factor, 1)
            };
            let atom = atom(symbol)?;
            Some((0..power).fold(acc, |acc, _| times(acc, atom, 1)))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unit_s_exponents_are_those_its_spelling_says() {
        for unit in UNITS {
            assert_eq!(Some(unit.dimension), parse(unit.name), "{}", unit.name);
        }
        assert_eq!(parse(""), Some(Unit::DIMENSIONLESS.dimension));
        assert_eq!(parse("furlong"), None);
    }

    #[test]
    fn one_spelling_per_unit_with_superscript_exponents() {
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
            assert!(!unit.name.is_empty());
        }
    }

    #[test]
    fn known_quantities_have_their_si_exponents() {
        let exponents = |name: &str| named(name).unwrap().dimension.exponents();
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
        assert!(crate::unit!("").is_dimensionless());
        assert_eq!(named("furlong"), None);
        assert_eq!(find("furlong"), None);
        // The motor's torque constant and its back-EMF constant are the same quantity in SI
        // (N·m/A = V·s, the radian apart).
        let torque_constant = crate::unit!("N·m/A").dimension;
        let back_emf = crate::unit!("V·s/rad").dimension;
        assert_eq!(times(back_emf, dim(0, 0, 0, 0, 0, 1), 1), torque_constant);
    }
}
