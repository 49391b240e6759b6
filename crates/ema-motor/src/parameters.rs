//! The motor's parameters (the `[motor]` table of the parameter file), their defaults, units and
//! validation, and the article's rpm-based viscous-friction unit.

use core::f64::consts::PI;

use ema_solver::ParameterError;
use ema_solver::number_parameter;
use ema_solver::params::{Field, Range, Section};
use serde::{Deserialize, Serialize};

/// The article's viscous friction of the rotor, 0.002 N·m/rpm (the default of
/// [`MotorParameters::viscous_friction`] before conversion to SI).
pub const ARTICLE_VISCOUS_FRICTION_NM_PER_RPM: f64 = 0.002;

/// Converts a viscous friction coefficient from N·m/rpm to N·m·s/rad.
///
/// One rpm is 2π/60 rad/s, so a torque of `value` N·m per rpm is `value · 60/(2π)` N·m per
/// rad/s. The article's 0.002 N·m/rpm becomes 0.0190986 N·m·s/rad.
///
/// ```
/// use ema_motor::viscous_friction_from_nm_per_rpm;
/// let si = viscous_friction_from_nm_per_rpm(0.002);
/// assert!((si - 0.0190986).abs() < 1e-7);
/// ```
pub const fn viscous_friction_from_nm_per_rpm(value: f64) -> f64 {
    value * 60.0 / (2.0 * PI)
}

/// Converts a viscous friction coefficient from N·m·s/rad back to N·m/rpm (the inverse of
/// [`viscous_friction_from_nm_per_rpm`]).
pub const fn viscous_friction_to_nm_per_rpm(value: f64) -> f64 {
    value * (2.0 * PI) / 60.0
}

/// Parameters of the permanent-magnet DC motor, all SI.
///
/// Deserialised from the `[motor]` table of the parameter file: every key is optional (a missing
/// key keeps its default) and an unknown key is an error, so a misspelt key cannot be silently
/// ignored. Each field's unit, range and meaning are declared once, in [`Section::FIELDS`];
/// [`MotorParameters::validate`] checks them; [`crate::Motor::new`] calls it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorParameters {
    /// Winding resistance R.
    pub resistance: f64,
    /// Winding inductance L.
    pub inductance: f64,
    /// Back-EMF constant Ke.
    pub back_emf_constant: f64,
    /// Torque constant Kt.
    pub torque_constant: f64,
    /// Rotor inertia Jm.
    pub rotor_inertia: f64,
    /// Viscous friction of the rotor Bm.
    pub viscous_friction: f64,
}

impl Default for MotorParameters {
    /// The reference configuration (model spec, section 4).
    fn default() -> Self {
        Self {
            resistance: 1.0,
            inductance: 0.01,
            back_emf_constant: 0.25,
            torque_constant: 0.179,
            rotor_inertia: 0.001,
            // The article states this in N·m/rpm; the conversion is part of the contract, so it
            // is computed rather than copied as a rounded number.
            viscous_friction: viscous_friction_from_nm_per_rpm(ARTICLE_VISCOUS_FRICTION_NM_PER_RPM),
        }
    }
}

impl Section for MotorParameters {
    const NAME: &'static str = "motor";
    // The plausible ranges: magnitudes beyond any actuator motor's, by decades.
    const FIELDS: &'static [Field<Self>] = &[
        number_parameter!(
            resistance,
            "Ω",
            Range::POSITIVE.plausible(1e-6, 1e4),
            "winding resistance R"
        ),
        number_parameter!(
            inductance,
            "H",
            Range::POSITIVE.plausible(1e-9, 10.0),
            "winding inductance L"
        ),
        Field::noted(
            "article: 0.25 V/(rad/s)",
            number_parameter!(
                back_emf_constant,
                "V·s/rad",
                Range::POSITIVE,
                "back-EMF constant Ke"
            ),
        ),
        number_parameter!(
            torque_constant,
            "N·m/A",
            Range::POSITIVE,
            "torque constant Kt"
        ),
        number_parameter!(
            rotor_inertia,
            "kg·m²",
            Range::POSITIVE.plausible(1e-10, 10.0),
            "rotor inertia Jm"
        ),
        Field::noted(
            "article: 0.002 N·m/rpm = 0.0190986 N·m·s/rad",
            number_parameter!(
                viscous_friction,
                "N·m·s/rad",
                Range::NON_NEGATIVE,
                "rotor viscous friction Bm"
            ),
        ),
    ];
}

impl MotorParameters {
    /// Checks every field against its declaration ([`Section::FIELDS`]). The error names the
    /// dotted key (e.g. `motor.inductance`).
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_fields()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rpm_conversion_has_the_article_value_and_round_trips() {
        let si = viscous_friction_from_nm_per_rpm(0.002);
        assert_relative_eq!(si, 0.002 * 60.0 / (2.0 * PI), max_relative = 1e-15);
        assert!((si - 0.019_098_6).abs() < 1e-7);
        assert_relative_eq!(
            viscous_friction_to_nm_per_rpm(si),
            0.002,
            max_relative = 1e-15
        );
        for value in [0.0, 1e-6, 0.37, 12.5] {
            assert_relative_eq!(
                viscous_friction_from_nm_per_rpm(viscous_friction_to_nm_per_rpm(value)),
                value,
                max_relative = 1e-15
            );
        }
    }

    #[test]
    fn defaults_are_the_spec_values_and_valid() {
        let p = MotorParameters::default();
        assert_eq!(p.resistance, 1.0);
        assert_eq!(p.inductance, 0.01);
        assert_eq!(p.back_emf_constant, 0.25);
        assert_eq!(p.torque_constant, 0.179);
        assert_eq!(p.rotor_inertia, 0.001);
        assert!((p.viscous_friction - 0.019_098_6).abs() < 1e-7);
        assert!(p.validate().is_ok());
    }

    type Setter = fn(&mut MotorParameters, f64);

    const FIELDS: [(&str, Setter); 6] = [
        ("motor.resistance", |p, v| p.resistance = v),
        ("motor.inductance", |p, v| p.inductance = v),
        ("motor.back_emf_constant", |p, v| p.back_emf_constant = v),
        ("motor.torque_constant", |p, v| p.torque_constant = v),
        ("motor.rotor_inertia", |p, v| p.rotor_inertia = v),
        ("motor.viscous_friction", |p, v| p.viscous_friction = v),
    ];

    #[test]
    fn validation_rejects_bad_values_and_names_the_key() {
        for (key, set) in FIELDS {
            let bad_values: &[f64] = if key == "motor.viscous_friction" {
                &[-1e-9, -1.0, f64::NAN, f64::INFINITY]
            } else {
                &[0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
            };
            for &bad in bad_values {
                let mut p = MotorParameters::default();
                set(&mut p, bad);
                let err = p.validate().unwrap_err();
                assert_eq!(err.key, key, "value {bad}");
                assert!(err.to_string().contains(key), "{err}");
            }
        }
    }

    #[test]
    fn zero_viscous_friction_is_allowed() {
        let p = MotorParameters {
            viscous_friction: 0.0,
            ..MotorParameters::default()
        };
        assert!(p.validate().is_ok());
    }

    #[test]
    fn declarations_list_every_field_once_in_order() {
        let keys: Vec<&str> = MotorParameters::declarations().map(|d| d.key).collect();
        let expected: Vec<&str> = FIELDS
            .iter()
            .map(|(k, _)| k.trim_start_matches("motor."))
            .collect();
        assert_eq!(keys, expected);
    }

    #[test]
    fn every_declared_range_is_enforced() {
        let failures = ema_solver::params::declaration::unenforced(MotorParameters::validate);
        assert!(failures.is_empty(), "{failures:#?}");
    }

    #[test]
    fn comments_state_unit_meaning_and_range() {
        let comments: Vec<String> = MotorParameters::declarations()
            .map(|d| d.comment())
            .collect();
        assert_eq!(comments[0], "Ω; winding resistance R; from 1e-6 to 1e4");
        assert_eq!(
            comments[5],
            "N·m·s/rad; rotor viscous friction Bm (article: 0.002 N·m/rpm = 0.0190986 N·m·s/rad); >= 0"
        );
    }
}
