//! Parameters of the planetary roller screw: geometry, contact and friction (`[prsm]` in the
//! parameter file).

use ema_solver::ParameterError;
use ema_solver::number_parameter;
use ema_solver::params::{Field, Range, Section};
use serde::{Deserialize, Serialize};

/// Parameters of the roller screw, its axial contact and its friction; TOML section `[prsm]`,
/// keys `prsm.<field>`. All SI; each field's unit, range and meaning are declared once, in
/// [`Section::FIELDS`].
///
/// Missing keys take their default (the spec's reference values); unknown keys are an error,
/// so a misspelt key cannot silently leave a default in place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrsmParameters {
    /// Screw nominal diameter. Documentary: the lumped model does not use it (the lead alone
    /// sets the kinematics), but it is the article's data and is validated.
    pub nominal_diameter: f64,
    /// Screw lead l: nut travel per screw revolution.
    pub lead: f64,
    /// Axial contact stiffness kc between screw and nut (through the rollers).
    pub contact_stiffness: f64,
    /// Axial contact damping cc.
    pub contact_damping: f64,
    /// Total axial clearance b (the swept "clearance"); the dead zone's half gap is b/2.
    pub clearance: f64,
    /// Coulomb friction torque Tc on the screw.
    pub coulomb_torque: f64,
    /// Stribeck friction torque Ts (the extra breakaway torque at rest).
    pub stribeck_torque: f64,
    /// Stribeck speed ωs (motor speed at which the breakaway torque has decayed by 1/e).
    pub stribeck_speed: f64,
    /// Load-dependent friction coefficient c (friction torque per unit of |TL|).
    pub load_friction_c: f64,
    /// Load-dependent friction asymmetry d (driving vs back-driving); |d| ≤ c.
    pub load_friction_d: f64,
    /// Width ε of the regularised sign of the motor speed.
    pub sign_regularization_speed: f64,
}

impl Default for PrsmParameters {
    fn default() -> Self {
        Self {
            nominal_diameter: 0.020,
            lead: 0.002,
            contact_stiffness: 1e8,
            contact_damping: 8944.0,
            clearance: 2e-6,
            coulomb_torque: 0.05,
            stribeck_torque: 0.03,
            stribeck_speed: 10.0,
            load_friction_c: 0.08,
            load_friction_d: 0.02,
            sign_regularization_speed: 0.01,
        }
    }
}

impl Section for PrsmParameters {
    const NAME: &'static str = "prsm";
    // The plausible ranges: magnitudes beyond any roller screw's, by decades.
    const FIELDS: &'static [Field<Self>] = &[
        number_parameter!(
            nominal_diameter,
            "m",
            Range::POSITIVE,
            "screw nominal diameter (documentary, not used by the model)"
        ),
        number_parameter!(
            lead,
            "m",
            Range::POSITIVE.plausible(1e-6, 1.0),
            "nut travel per screw revolution l"
        ),
        number_parameter!(
            contact_stiffness,
            "N/m",
            Range::POSITIVE.plausible(1e2, 1e14),
            "axial screw-nut contact stiffness kc"
        ),
        number_parameter!(
            contact_damping,
            "N·s/m",
            Range::NON_NEGATIVE.plausible(0.0, 1e12),
            "axial screw-nut contact damping cc"
        ),
        number_parameter!(
            clearance,
            "m",
            Range::NON_NEGATIVE.plausible(0.0, 1e-2),
            "total axial clearance b (dead-zone half gap = b/2)"
        ),
        number_parameter!(
            coulomb_torque,
            "N·m",
            Range::NON_NEGATIVE,
            "Coulomb friction torque Tc on the screw"
        ),
        number_parameter!(
            stribeck_torque,
            "N·m",
            Range::NON_NEGATIVE,
            "Stribeck (breakaway) friction torque Ts"
        ),
        number_parameter!(
            stribeck_speed,
            "rad/s",
            Range::POSITIVE,
            "Stribeck motor speed ωs"
        ),
        number_parameter!(
            load_friction_c,
            "",
            Range::NON_NEGATIVE,
            "load-dependent friction coefficient c (>= |d|)"
        ),
        number_parameter!(
            load_friction_d,
            "",
            Range::FINITE,
            "load-dependent friction asymmetry d (|d| <= c)"
        ),
        number_parameter!(
            sign_regularization_speed,
            "rad/s",
            Range::POSITIVE,
            "width ε of the regularised sign tanh(ωm/ε)"
        ),
    ];
}

impl PrsmParameters {
    /// Checks every field against its declaration ([`Section::FIELDS`]), then `|d| ≤ c`, so
    /// that the load-dependent friction coefficient `c + d·sgn` never goes negative (which
    /// would let friction drive the motion). The error names the first bad key
    /// (`prsm.<field>`), its value and the allowed range.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_fields()?;
        if self.load_friction_d.abs() > self.load_friction_c {
            return Err(ParameterError::new(
                "prsm.load_friction_d",
                self.load_friction_d,
                format!("|d| <= c = {}", self.load_friction_c),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_spec_values_and_valid() {
        let p = PrsmParameters::default();
        assert_eq!(p.nominal_diameter, 0.020);
        assert_eq!(p.lead, 0.002);
        assert_eq!(p.contact_stiffness, 1e8);
        assert_eq!(p.contact_damping, 8944.0);
        assert_eq!(p.clearance, 2e-6);
        assert_eq!(p.coulomb_torque, 0.05);
        assert_eq!(p.stribeck_torque, 0.03);
        assert_eq!(p.stribeck_speed, 10.0);
        assert_eq!(p.load_friction_c, 0.08);
        assert_eq!(p.load_friction_d, 0.02);
        assert_eq!(p.sign_regularization_speed, 0.01);
        assert_eq!(p.validate(), Ok(()));
    }

    /// Each bad value must be rejected with its own key.
    #[test]
    fn each_bad_field_names_its_key() {
        type Setter = fn(&mut PrsmParameters, f64);
        let cases: [(&str, Setter, &[f64]); 11] = [
            (
                "prsm.nominal_diameter",
                |p, v| p.nominal_diameter = v,
                &[0.0, -1.0, f64::NAN],
            ),
            (
                "prsm.lead",
                |p, v| p.lead = v,
                &[0.0, -0.002, f64::INFINITY],
            ),
            (
                "prsm.contact_stiffness",
                |p, v| p.contact_stiffness = v,
                &[0.0, -1.0],
            ),
            (
                "prsm.contact_damping",
                |p, v| p.contact_damping = v,
                &[-1.0, f64::NAN],
            ),
            (
                "prsm.clearance",
                |p, v| p.clearance = v,
                &[-1e-9, f64::INFINITY],
            ),
            (
                "prsm.coulomb_torque",
                |p, v| p.coulomb_torque = v,
                &[-0.01, f64::NAN],
            ),
            (
                "prsm.stribeck_torque",
                |p, v| p.stribeck_torque = v,
                &[-0.01],
            ),
            (
                "prsm.stribeck_speed",
                |p, v| p.stribeck_speed = v,
                &[0.0, -10.0],
            ),
            (
                "prsm.load_friction_c",
                |p, v| p.load_friction_c = v,
                &[-0.08, f64::NAN],
            ),
            (
                "prsm.load_friction_d",
                |p, v| p.load_friction_d = v,
                &[0.09, -0.081, f64::NAN],
            ),
            (
                "prsm.sign_regularization_speed",
                |p, v| p.sign_regularization_speed = v,
                &[0.0, -0.01, f64::NAN],
            ),
        ];
        for (key, set, bad_values) in cases {
            for &bad in bad_values {
                let mut p = PrsmParameters::default();
                set(&mut p, bad);
                let err = p.validate().expect_err(key);
                assert_eq!(err.key, key, "value {bad}");
                assert!(err.to_string().contains(key));
            }
        }
    }

    #[test]
    fn zero_damping_clearance_and_friction_are_allowed() {
        let p = PrsmParameters {
            contact_damping: 0.0,
            clearance: 0.0,
            coulomb_torque: 0.0,
            stribeck_torque: 0.0,
            load_friction_c: 0.0,
            load_friction_d: 0.0,
            ..PrsmParameters::default()
        };
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn d_beyond_c_says_the_allowed_bound() {
        let p = PrsmParameters {
            load_friction_c: 0.05,
            load_friction_d: -0.06,
            ..PrsmParameters::default()
        };
        let err = p.validate().unwrap_err();
        assert_eq!(err.key, "prsm.load_friction_d");
        assert_eq!(err.value, -0.06);
        assert_eq!(err.allowed, "|d| <= c = 0.05");
        // |d| = c is the limit and allowed.
        let p = PrsmParameters {
            load_friction_d: -0.08,
            ..PrsmParameters::default()
        };
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn every_declared_range_is_enforced() {
        let failures = ema_solver::params::declaration::unenforced(PrsmParameters::validate);
        assert!(failures.is_empty(), "{failures:#?}");
    }

    #[test]
    fn declarations_list_every_serialized_field_once() {
        let text = toml::to_string(&PrsmParameters::default()).unwrap();
        let table: toml::Table = toml::from_str(&text).unwrap();
        let declared: Vec<&str> = PrsmParameters::declarations().map(|d| d.key).collect();
        let mut serialized: Vec<&str> = table.keys().map(String::as_str).collect();
        let mut sorted = declared.clone();
        sorted.sort_unstable();
        serialized.sort_unstable();
        assert_eq!(sorted, serialized);
    }

    #[test]
    fn toml_round_trip_partial_file_and_unknown_key() {
        let p = PrsmParameters {
            clearance: 5e-5,
            load_friction_d: -0.01,
            ..PrsmParameters::default()
        };
        let text = toml::to_string(&p).unwrap();
        let back: PrsmParameters = toml::from_str(&text).unwrap();
        assert_eq!(back, p);

        let partial: PrsmParameters = toml::from_str("lead = 0.005\n").unwrap();
        assert_eq!(partial.lead, 0.005);
        assert_eq!(partial.contact_stiffness, 1e8);

        let err = toml::from_str::<PrsmParameters>("lead = 0.002\nleed = 0.003\n").unwrap_err();
        assert!(err.to_string().contains("leed"), "{err}");
    }
}
