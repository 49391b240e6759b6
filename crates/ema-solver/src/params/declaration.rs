//! The declaration of a parameter: its key within its section, its unit, its allowed range,
//! its meaning and how to read and write it, stated once. A block's validation iterates its
//! declarations; its parameter-file comments, the FMU's units, bounds and descriptions and the
//! Python docstrings are all made from them.
//!
//! A rule between parameters (a limit above another, `|d| ≤ c`) is not a range of one value:
//! it stays as code beside the declarations, and the declaration's [`Rule::Relative`] says so.

use super::check::{
    ParameterError, check_finite, check_in_left_open, check_non_negative, check_plausible,
    check_positive, exact,
};
use super::unit::Unit;

/// The sign or interval rule a number must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Any finite value.
    Finite,
    /// Finite and ≥ 0.
    NonNegative,
    /// Finite and > 0.
    Positive,
    /// In the left-open interval `(low, high]`.
    LeftOpen {
        /// Excluded lower end.
        low: f64,
        /// Included upper end.
        high: f64,
    },
    /// Checked against other parameters by the block's own rule, which this text states
    /// (`finite and above thermal.ambient_temperature`).
    Relative(&'static str),
}

impl Rule {
    fn admits(self, value: f64) -> bool {
        match self {
            Rule::Finite => value.is_finite(),
            Rule::NonNegative => value.is_finite() && value >= 0.0,
            Rule::Positive => value.is_finite() && value > 0.0,
            Rule::LeftOpen { low, high } => value.is_finite() && value > low && value <= high,
            Rule::Relative(_) => true,
        }
    }

    fn text(self) -> String {
        match self {
            Rule::Finite => "finite".into(),
            Rule::NonNegative => ">= 0".into(),
            Rule::Positive => "> 0".into(),
            Rule::LeftOpen { low, high } => format!("in ({low}, {high}]"),
            Rule::Relative(text) => text.into(),
        }
    }
}

/// The values a number may take: a [`Rule`], and where the block has one, the plausible
/// `[low, high]` in which the value is a physical quantity of its kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The sign or interval rule.
    pub rule: Rule,
    /// The physically meaningful bounds, inclusive.
    pub plausible: Option<(f64, f64)>,
}

impl Range {
    /// Any finite value.
    pub const FINITE: Range = Range::of(Rule::Finite);
    /// Finite and ≥ 0.
    pub const NON_NEGATIVE: Range = Range::of(Rule::NonNegative);
    /// Finite and > 0.
    pub const POSITIVE: Range = Range::of(Rule::Positive);

    /// A range of `rule` alone.
    pub const fn of(rule: Rule) -> Range {
        Range {
            rule,
            plausible: None,
        }
    }

    /// The left-open interval `(low, high]`.
    pub const fn left_open(low: f64, high: f64) -> Range {
        Range::of(Rule::LeftOpen { low, high })
    }

    /// This range, also bounded to the plausible `[low, high]`.
    pub const fn plausible(self, low: f64, high: f64) -> Range {
        Range {
            rule: self.rule,
            plausible: Some((low, high)),
        }
    }

    /// Whether `value` meets the rule and the plausible bounds.
    pub fn admits(&self, value: f64) -> bool {
        self.rule.admits(value)
            && self
                .plausible
                .is_none_or(|(low, high)| value.is_finite() && (low..=high).contains(&value))
    }

    /// The smallest value allowed, inclusive, where there is one.
    pub fn min(&self) -> Option<f64> {
        let rule: Option<f64> = match self.rule {
            Rule::NonNegative => Some(0.0),
            _ => None,
        };
        match (rule, self.plausible) {
            (Some(rule), Some((low, _))) => Some(rule.max(low)),
            (None, Some((low, _))) => Some(low),
            (rule, None) => rule,
        }
    }

    /// The largest value allowed, inclusive, where there is one.
    pub fn max(&self) -> Option<f64> {
        let rule: Option<f64> = match self.rule {
            Rule::LeftOpen { high, .. } => Some(high),
            _ => None,
        };
        match (rule, self.plausible) {
            (Some(rule), Some((_, high))) => Some(rule.min(high)),
            (None, Some((_, high))) => Some(high),
            (rule, None) => rule,
        }
    }

    /// The range as a reader reads it (`> 0`, `in (0, 1]`, `from 1e-6 to 1e4`): the plausible
    /// bounds alone where they imply the rule.
    pub fn text(&self) -> String {
        let Some((low, high)) = self.plausible else {
            return self.rule.text();
        };
        let bounds = format!("from {} to {}", exact(low), exact(high));
        let implied = match self.rule {
            Rule::Finite => true,
            Rule::NonNegative => low >= 0.0,
            Rule::Positive => low > 0.0,
            Rule::LeftOpen { .. } | Rule::Relative(_) => false,
        };
        if implied {
            bounds
        } else {
            format!("{}, {bounds}", self.rule.text())
        }
    }

    /// Values outside the range, one past each of its edges and the non-finite ones it
    /// refuses: what a test gives validation to see it refused.
    pub fn outside(&self) -> Vec<f64> {
        let mut values = Vec::new();
        match self.rule {
            Rule::Finite => {}
            Rule::NonNegative => values.extend([-1e-9, -1.0]),
            Rule::Positive => values.extend([0.0, -1.0]),
            Rule::LeftOpen { low, high } => {
                values.extend([low, low - 1.0, high + (high.abs() + 1.0) * 1e-3]);
            }
            Rule::Relative(_) => return values,
        }
        values.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        if let Some((low, high)) = self.plausible {
            values.extend([below(low), above(high)]);
        }
        values
    }

    /// The rule's check, with the message of [`super::check`]'s function for it.
    fn check_rule(&self, key: &str, value: f64, unit: Unit) -> Result<(), ParameterError> {
        match self.rule {
            Rule::Finite => check_finite(key, value, unit.name),
            Rule::NonNegative => check_non_negative(key, value, unit.name),
            Rule::Positive => check_positive(key, value, unit.name),
            Rule::LeftOpen { low, high } => check_in_left_open(key, value, low, high, unit.name),
            Rule::Relative(_) => Ok(()),
        }
    }
}

/// A value a decade (or one unit, near zero) below `low`.
fn below(low: f64) -> f64 {
    if low > 0.0 {
        low / 10.0
    } else {
        low - (low.abs() + 1.0) * 0.1
    }
}

/// A value a decade (or one unit, near zero) above `high`.
fn above(high: f64) -> f64 {
    if high > 0.0 {
        high * 10.0
    } else {
        high + (high.abs() + 1.0) * 0.1
    }
}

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
    fn bounds_and_texts_come_from_the_range() {
        let stiffness = Range::POSITIVE.plausible(1e2, 1e14);
        assert_eq!((stiffness.min(), stiffness.max()), (Some(1e2), Some(1e14)));
        assert_eq!(stiffness.text(), "from 100 to 1e14");
        assert_eq!(
            (Range::NON_NEGATIVE.min(), Range::NON_NEGATIVE.max()),
            (Some(0.0), None)
        );
        assert_eq!((Range::POSITIVE.min(), Range::POSITIVE.max()), (None, None));
        let efficiency = Range::left_open(0.0, 1.0);
        assert_eq!((efficiency.min(), efficiency.max()), (None, Some(1.0)));
        assert_eq!(efficiency.text(), "in (0, 1]");
        let coefficient = Range::FINITE.plausible(-1e-3, 1e-2);
        assert_eq!(coefficient.text(), "from -1e-3 to 0.01");
        assert_eq!(
            Range::NON_NEGATIVE.plausible(-1.0, 1.0).text(),
            ">= 0, from -1 to 1"
        );
        for range in [stiffness, efficiency, coefficient, Range::NON_NEGATIVE] {
            let outside = range.outside();
            assert!(!outside.is_empty());
            assert!(outside.iter().all(|&v| !range.admits(v)), "{range:?}");
        }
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
