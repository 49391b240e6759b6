//! The declaration of a parameter: its key within its section, its unit, its allowed range,
//! its meaning and how to read and write it, stated once. A block's validation iterates its
//! declarations; its parameter-file comments, the FMU's units, bounds and descriptions and the
//! Python docstrings are all made from them.
//!
//! A rule between parameters (a limit above another, `|d| ≤ c`) is not a range of one value:
//! it stays as code beside the declarations, and the declaration's [`Rule::Relative`] says so.

use super::check::{ParameterError, check_plausible, exact};
use super::range::{Range, Rule};
use super::unit::Unit;

/// What kind of value a parameter is, and what it may be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A number in `unit`, within `range`.
    Number {
        /// Its unit.
        unit: Unit,
        /// Its allowed values.
        range: Range,
    },
    /// `true` or `false`.
    Switch,
    /// One of `choices`: each its spelling in the file, with what it means.
    Choice {
        /// `(spelling, meaning)` of each allowed value.
        choices: &'static [(&'static str, &'static str)],
    },
}

/// A parameter as its front ends describe it: key, kind (with unit and range), meaning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Declaration {
    /// Its key within its section (`resistance`; the dotted key is `motor.resistance`).
    pub key: &'static str,
    /// What it is, in one phrase with its symbol (`winding resistance R`).
    pub meaning: &'static str,
    /// The article's statement of it, where that differs in form from the SI value
    /// (`article: 0.002 N·m/rpm = 0.0190986 N·m·s/rad`).
    pub note: Option<&'static str>,
    /// Its kind, unit and allowed values.
    pub kind: Kind,
}

impl Declaration {
    /// Its unit, if it is a number.
    pub fn unit(&self) -> Option<Unit> {
        match self.kind {
            Kind::Number { unit, .. } => Some(unit),
            Kind::Switch | Kind::Choice { .. } => None,
        }
    }

    /// Its allowed range, if it is a number.
    pub fn range(&self) -> Option<Range> {
        match self.kind {
            Kind::Number { range, .. } => Some(range),
            Kind::Switch | Kind::Choice { .. } => None,
        }
    }

    /// The meaning, the article's note and the allowed values, without the unit (for a
    /// front end that states the unit apart, as the FMU does).
    pub fn description(&self) -> String {
        let mut text = String::from(self.meaning);
        if let Some(note) = self.note {
            text.push_str(&format!(" ({note})"));
        }
        match self.kind {
            Kind::Number { range, .. } => text.push_str(&format!("; {}", range.text())),
            Kind::Switch => text.push_str("; true or false"),
            Kind::Choice { choices } => {
                let choices: Vec<String> = choices
                    .iter()
                    .map(|(value, meaning)| format!("\"{value}\" ({meaning})"))
                    .collect();
                text.push_str(&format!("; {}", choices.join(" or ")));
            }
        }
        text
    }

    /// The unit (`-` for a dimensionless number) followed by the [`Declaration::description`]:
    /// the comment of its line in a parameter file.
    pub fn comment(&self) -> String {
        match self.kind {
            Kind::Number { unit, .. } => {
                let unit = if unit.is_dimensionless() {
                    "-"
                } else {
                    unit.name
                };
                format!("{unit}; {}", self.description())
            }
            Kind::Switch | Kind::Choice { .. } => self.description(),
        }
    }
}

/// How a parameter is read from and written to its section's struct `P`.
#[derive(Debug)]
pub enum Access<P> {
    /// A number field.
    Number {
        /// Reads it.
        get: fn(&P) -> f64,
        /// Writes it.
        set: fn(&mut P, f64),
    },
    /// A boolean field.
    Switch {
        /// Reads it.
        get: fn(&P) -> bool,
        /// Writes it.
        set: fn(&mut P, bool),
    },
    /// A choice field, by the spelling of its value.
    Choice {
        /// The spelling of its value.
        get: fn(&P) -> &'static str,
    },
}

// By hand: derived, they would ask `P: Copy`, which fn pointers do not need.
impl<P> Clone for Access<P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P> Copy for Access<P> {}

/// A parameter of section struct `P`: its declaration and how to reach it. Made only by
/// [`Field::number`], [`Field::switch`] and [`Field::choice`], so that the kind and the
/// access always agree.
#[derive(Debug)]
pub struct Field<P> {
    declaration: Declaration,
    access: Access<P>,
}

impl<P> Clone for Field<P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P> Copy for Field<P> {}

impl<P> Field<P> {
    // Private: the public constructors pair each kind with its access.
    const fn of(key: &'static str, meaning: &'static str, kind: Kind, access: Access<P>) -> Self {
        Field {
            declaration: Declaration {
                key,
                meaning,
                note: None,
                kind,
            },
            access,
        }
    }

    /// A number in `unit` within `range`.
    pub const fn number(
        key: &'static str,
        unit: Unit,
        range: Range,
        meaning: &'static str,
        get: fn(&P) -> f64,
        set: fn(&mut P, f64),
    ) -> Self {
        Self::of(
            key,
            meaning,
            Kind::Number { unit, range },
            Access::Number { get, set },
        )
    }

    /// A boolean.
    pub const fn switch(
        key: &'static str,
        meaning: &'static str,
        get: fn(&P) -> bool,
        set: fn(&mut P, bool),
    ) -> Self {
        Self::of(key, meaning, Kind::Switch, Access::Switch { get, set })
    }

    /// One of `choices` (`(spelling, meaning)` each).
    pub const fn choice(
        key: &'static str,
        choices: &'static [(&'static str, &'static str)],
        meaning: &'static str,
        get: fn(&P) -> &'static str,
    ) -> Self {
        Self::of(
            key,
            meaning,
            Kind::Choice { choices },
            Access::Choice { get },
        )
    }

    /// `field` with the article's statement of it, `note` (an associated function rather
    /// than a method, so that `P` is inferred from where the field goes).
    pub const fn noted(note: &'static str, mut field: Self) -> Self {
        field.declaration.note = Some(note);
        field
    }

    /// Its declaration.
    pub const fn declaration(&self) -> &Declaration {
        &self.declaration
    }

    /// How it is read and written.
    pub const fn access(&self) -> Access<P> {
        self.access
    }
}

/// A number field declared by its field name, which is also its key, so that the two cannot
/// differ: `number_parameter!(resistance, "Ω", Range::POSITIVE, "winding resistance R")` is
/// [`Field::number`] with the key `"resistance"`, the unit spelt `"Ω"` ([`crate::unit!`]: a
/// spelling the table lacks does not compile) and the accessors of the field `resistance`.
#[macro_export]
macro_rules! number_parameter {
    ($field:ident, $unit:literal, $range:expr, $meaning:literal $(,)?) => {
        $crate::params::Field::number(
            stringify!($field),
            $crate::unit!($unit),
            $range,
            $meaning,
            |p| p.$field,
            |p, v| p.$field = v,
        )
    };
}

/// A boolean field declared by its field name, which is also its key:
/// `switch_parameter!(enabled, "meaning")` is [`Field::switch`] for the field `enabled`.
#[macro_export]
macro_rules! switch_parameter {
    ($field:ident, $meaning:literal $(,)?) => {
        $crate::params::Field::switch(
            stringify!($field),
            $meaning,
            |p| p.$field,
            |p, v| p.$field = v,
        )
    };
}

/// A section of the parameter file (`[motor]`): its name and its fields' declarations.
pub trait Section: Sized + 'static {
    /// The section's name; a field's dotted key is `NAME.key`.
    const NAME: &'static str;
    /// Every field, in the order of the struct and the file.
    const FIELDS: &'static [Field<Self>];

    /// Every field's declaration, in order.
    fn declarations() -> impl Iterator<Item = &'static Declaration> {
        Self::FIELDS.iter().map(Field::declaration)
    }

    /// Checks every number against its declared range: first every rule, in field order,
    /// then every plausible range, so that a value of the wrong sign is named as such (a
    /// finite rule beside a plausible range is the range's to state). The error names the
    /// dotted key, the value and the range.
    fn check_fields(&self) -> Result<(), ParameterError> {
        let numbers = || {
            Self::FIELDS
                .iter()
                .filter_map(|field| match (field.declaration.kind, field.access) {
                    (Kind::Number { unit, range }, Access::Number { get, .. }) => {
                        Some((field.declaration.key, unit, range, get(self)))
                    }
                    _ => None,
                })
        };
        for (key, unit, range, value) in numbers() {
            // A plausible range is finite: the finite rule adds nothing beside it.
            let implied = range.rule == Rule::Finite && range.plausible.is_some();
            if !implied && !range.rule.admits(value) {
                range.check_rule(&format!("{}.{key}", Self::NAME), value, unit)?;
            }
        }
        for (key, unit, range, value) in numbers() {
            if let Some((low, high)) = range.plausible {
                check_plausible(
                    &format!("{}.{key}", Self::NAME),
                    value,
                    low,
                    high,
                    unit.name,
                )?;
            }
        }
        Ok(())
    }
}

/// Every value outside a declared range of `P` that `validate` fails to refuse as it should:
/// with the value set on the default, the error must name the dotted key, carry the value and
/// state the range with its unit. Empty when every declaration is enforced.
pub fn unenforced<P: Section + Default>(
    validate: impl Fn(&P) -> Result<(), ParameterError>,
) -> Vec<String> {
    let mut failures = Vec::new();
    for field in P::FIELDS {
        let (Kind::Number { unit, range }, Access::Number { set, .. }) =
            (field.declaration.kind, field.access)
        else {
            continue;
        };
        let key = format!("{}.{}", P::NAME, field.declaration.key);
        for value in range.outside() {
            let mut parameters = P::default();
            set(&mut parameters, value);
            match validate(&parameters) {
                Ok(()) => failures.push(format!("{key} = {value} accepted")),
                Err(error) => {
                    // The message states the rule (`> 0`, `(0, 1]`) or the plausible bounds.
                    let rule = range.rule.text();
                    let states_rule = error.allowed.contains(rule.trim_start_matches("in "));
                    let states_bounds = range.plausible.is_some_and(|(low, high)| {
                        error.allowed.contains(&exact(low)) && error.allowed.contains(&exact(high))
                    });
                    let names_range = states_rule || states_bounds;
                    let same_value = error.value.to_bits() == value.to_bits();
                    if error.key != key
                        || !same_value
                        || !names_range
                        || !error.allowed.contains(unit.name)
                    {
                        failures.push(format!("{key} = {value}: refused as `{error}`"));
                    }
                }
            }
        }
    }
    failures
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::check::{check_non_negative, check_positive};

    #[derive(Debug, Clone, Copy)]
    struct Spring {
        stiffness: f64,
        preload: f64,
        enabled: bool,
    }

    impl Default for Spring {
        fn default() -> Self {
            Spring {
                stiffness: 1e6,
                preload: 0.0,
                enabled: false,
            }
        }
    }

    impl Section for Spring {
        const NAME: &'static str = "spring";
        const FIELDS: &'static [Field<Self>] = &[
            Field::number(
                "stiffness",
                crate::unit!("N/m"),
                Range::POSITIVE.plausible(1e2, 1e14),
                "spring stiffness k",
                |p| p.stiffness,
                |p, v| p.stiffness = v,
            ),
            Field::noted(
                "article: 1 kN",
                Field::number(
                    "preload",
                    crate::unit!("N"),
                    Range::NON_NEGATIVE,
                    "preload F0",
                    |p| p.preload,
                    |p, v| p.preload = v,
                ),
            ),
            Field::switch(
                "enabled",
                "spring in the model",
                |p| p.enabled,
                |p, v| p.enabled = v,
            ),
        ];
    }

    #[test]
    fn the_rule_is_checked_before_the_plausible_range_with_the_check_functions_messages() {
        let mut p = Spring::default();
        assert!(p.check_fields().is_ok());
        p.stiffness = -1.0;
        p.preload = -2.0;
        assert_eq!(
            p.check_fields().unwrap_err(),
            check_positive("spring.stiffness", -1.0, "N/m").unwrap_err()
        );
        p.stiffness = 1e15;
        assert_eq!(
            p.check_fields().unwrap_err(),
            check_non_negative("spring.preload", -2.0, "N").unwrap_err()
        );
        p.preload = 0.0;
        assert_eq!(
            p.check_fields().unwrap_err().to_string(),
            "parameter `spring.stiffness` = 1000000000000000 is out of range: allowed from 100 \
             to 1e14 N/m (the physically meaningful range)"
        );
    }

    #[test]
    fn comments_give_unit_meaning_note_and_range() {
        let comments: Vec<String> = Spring::declarations().map(Declaration::comment).collect();
        assert_eq!(
            comments,
            [
                "N/m; spring stiffness k; from 100 to 1e14",
                "N; preload F0 (article: 1 kN); >= 0",
                "spring in the model; true or false",
            ]
        );
        let ratio = Declaration {
            key: "ratio",
            meaning: "gear ratio N",
            note: None,
            kind: Kind::Number {
                unit: Unit::DIMENSIONLESS,
                range: Range::POSITIVE,
            },
        };
        assert_eq!(ratio.comment(), "-; gear ratio N; > 0");
        let choice = Declaration {
            key: "sensor",
            meaning: "position feedback",
            note: None,
            kind: Kind::Choice {
                choices: &[("motor", "resolver"), ("lvdt", "rod")],
            },
        };
        assert_eq!(
            choice.comment(),
            "position feedback; \"motor\" (resolver) or \"lvdt\" (rod)"
        );
    }

    #[test]
    fn every_declared_range_is_enforced_and_a_missing_check_is_caught() {
        assert_eq!(unenforced(Spring::check_fields), Vec::<String>::new());
        let failures = unenforced::<Spring>(|_| Ok(()));
        assert!(
            failures
                .iter()
                .any(|f| f == "spring.stiffness = 0 accepted")
        );
        assert!(failures.iter().any(|f| f == "spring.preload = -1 accepted"));
    }
}
