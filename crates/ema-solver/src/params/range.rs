//! The values a number parameter may take: a sign or interval [`Rule`], and the plausible
//! bounds in which it is a physical quantity of its kind; their text, their inclusive ends
//! and their checks with the messages of [`super::check`].

use super::check::{
    ParameterError, check_finite, check_in_left_open, check_non_negative, check_positive, exact,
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
    pub(super) fn admits(self, value: f64) -> bool {
        match self {
            Rule::Finite => value.is_finite(),
            Rule::NonNegative => value.is_finite() && value >= 0.0,
            Rule::Positive => value.is_finite() && value > 0.0,
            Rule::LeftOpen { low, high } => value.is_finite() && value > low && value <= high,
            Rule::Relative(_) => true,
        }
    }

    pub(super) fn text(self) -> String {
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
    pub(super) fn check_rule(
        &self,
        key: &str,
        value: f64,
        unit: Unit,
    ) -> Result<(), ParameterError> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
