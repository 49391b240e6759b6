//! The reference actuator's parameter set: every key of the spec with its default, read from
//! TOML over the defaults, overridden by dotted `KEY=VALUE` settings, validated as a whole.
//!
//! One file per concept: `set` ([`EmaParameters`], its checks, keys, table and commented
//! file), `file` (a TOML document or file read over a set, its errors located) and `settings`
//! (dotted `KEY=VALUE` settings and numbers by key).

mod file;
mod set;
mod settings;

pub use file::MAX_PARAMETER_FILE_BYTES;
pub(crate) use file::{in_file, read_parameter_file};
pub use set::EmaParameters;

#[cfg(test)]
mod tests {
    use super::settings::unknown_key;
    use super::*;
    use crate::error::EmaError;

    #[test]
    fn defaults_are_the_spec_and_valid() {
        let p = EmaParameters::default();
        p.validate().unwrap();
        assert_eq!(p.structure.anchorage_stiffness, 1.4e7);
        assert_eq!(p.controller.position_gain, 1.43e5);
        assert!((p.travel_per_motor_radian() - 9.558e-5).abs() < 1e-8);
        assert!(
            (p.motor.viscous_friction - 0.002 * 60.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-12
        );
    }

    #[test]
    fn commented_toml_round_trips_and_lists_every_key() {
        let p = EmaParameters::default();
        let text = p.to_commented_toml().unwrap();
        for key in EmaParameters::keys() {
            let field = key.rsplit('.').next().unwrap();
            assert!(text.contains(&format!("{field} = ")), "{key} missing");
        }
        assert_eq!(EmaParameters::from_toml_str(&text).unwrap(), p);
    }

    #[test]
    fn partial_toml_overrides_only_its_keys() {
        let p =
            EmaParameters::from_toml_str("[prsm]\nclearance = 5e-5\n[structure]\nnut_mass = 4\n")
                .unwrap();
        assert_eq!(p.prsm.clearance, 5e-5);
        assert_eq!(p.structure.nut_mass, 4.0);
        assert_eq!(
            p.structure.rod_mass,
            EmaParameters::default().structure.rod_mass
        );
    }

    #[test]
    fn unknown_key_suggests_nearest() {
        let err = EmaParameters::from_toml_str("[prsm]\nclearence = 1e-5\n").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("prsm.clearence"), "{text}");
        assert!(text.contains("prsm.clearance"), "{text}");
        let err = EmaParameters::default()
            .apply_setting("structure.anchorage_stifness=1e8")
            .unwrap_err();
        assert!(err.to_string().contains("structure.anchorage_stiffness"));
    }

    #[test]
    fn settings_parse_numbers_strings_and_booleans() {
        let mut p = EmaParameters::default();
        p.apply_setting("prsm.clearance=5e-5").unwrap();
        p.apply_setting("controller.position_sensor=lvdt").unwrap();
        p.apply_setting("controller.force_feedback=true").unwrap();
        p.apply_setting("structure.nut_mass = 4").unwrap();
        assert_eq!(p.prsm.clearance, 5e-5);
        assert_eq!(
            p.controller.position_sensor,
            ema_control::PositionSensor::Lvdt
        );
        assert!(p.controller.force_feedback);
        assert_eq!(p.structure.nut_mass, 4.0);
    }

    #[test]
    fn settings_refuse_wrong_types_and_bad_ranges() {
        let mut p = EmaParameters::default();
        let err = p.apply_setting("prsm.clearance=wide").unwrap_err();
        assert!(err.to_string().contains("prsm.clearance"), "{err}");
        let err = p.apply_setting("structure.nut_mass=-1").unwrap_err();
        assert!(err.to_string().contains("structure.nut_mass"), "{err}");
        assert!(p.apply_setting("no_equals_sign").is_err());
        let err = p
            .apply_setting("controller.position_sensor=hall")
            .unwrap_err();
        assert!(
            err.to_string().contains("hall") || err.to_string().contains("position_sensor"),
            "{err}"
        );
    }

    #[test]
    fn malformed_toml_reports_line_and_column() {
        let err = EmaParameters::from_toml_str("[prsm]\nclearance = = 3\n").unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }

    #[test]
    fn numbers_read_back_by_key() {
        let mut p = EmaParameters::default();
        p.set_number("structure.transmission_stiffness", 5e8)
            .unwrap();
        assert_eq!(p.number("structure.transmission_stiffness").unwrap(), 5e8);
        assert!(p.number("controller.position_sensor").is_err());
        assert!(p.set_number("gear.efficiency", 1.5).is_err());
    }

    #[test]
    fn file_errors_give_the_line_and_column_of_the_key_and_the_kind() {
        let text = "[structure]\nnut_mass = 1\n\n[prsm]\nlead = 0.002\nclearence = 1e-5\n";
        let err = EmaParameters::from_toml_str(text).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("parameter file, line 6, column 1: "),
            "{err}"
        );
        assert!(matches!(err.root(), EmaError::UnknownKey { .. }));

        // The first bad key in the file is reported, not the first in alphabetical order.
        let text = "[structure]\nnut_mass = \"heavy\"\n[controller]\nspeed_kp = true\n";
        let err = EmaParameters::from_toml_str(text).unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
        assert!(err.to_string().contains("structure.nut_mass"), "{err}");

        let err = EmaParameters::from_toml_str("prsm.clearance = -3\n").unwrap_err();
        assert!(err.to_string().contains("line 1"), "{err}");
        assert!(matches!(err.root(), EmaError::Parameter(p) if p.key == "prsm.clearance"));

        let err =
            EmaParameters::from_toml_str("[controller]\nposition_sensor = \"hall\"\n").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("line 2") && text.contains("hall"), "{text}");
        assert!(text.contains("controller.position_sensor"), "{text}");

        let err = EmaParameters::from_toml_str("prsm = [1, 2]\n").unwrap_err();
        assert!(err.to_string().contains("`prsm` is a section"), "{err}");
    }

    #[test]
    fn syntax_errors_count_columns_in_characters() {
        let err = EmaParameters::from_toml_str("# é\n[prsm]\nlead = ééé\n").unwrap_err();
        assert!(err.to_string().contains("line 3, column 8"), "{err}");
        assert!(matches!(err.root(), EmaError::Toml { .. }));
    }

    #[test]
    fn failed_changes_leave_the_parameters_unchanged() {
        let mut p = EmaParameters::default();
        assert!(p.apply_setting("prsm.load_friction_c=0.001").is_err());
        assert!(
            p.merge_toml_str("[prsm]\nclearance = 1e-5\nlead = -1\n")
                .is_err()
        );
        assert!(p.set_number("structure.nut_mass", f64::NAN).is_err());
        assert_eq!(p, EmaParameters::default());
    }

    #[test]
    fn suggestions_only_for_likely_typos() {
        let suggestion = |key: &str| match unknown_key(key) {
            EmaError::UnknownKey { suggestion, .. } => suggestion,
            other => panic!("{other}"),
        };
        assert_eq!(
            suggestion("nut_mass").as_deref(),
            Some("structure.nut_mass")
        );
        assert_eq!(
            suggestion("structure.clearance").as_deref(),
            Some("prsm.clearance")
        );
        assert_eq!(suggestion("foo"), None);
        assert_eq!(suggestion(""), None);
        assert_eq!(suggestion(&"x".repeat(10_000)), None);
    }

    #[test]
    fn set_values_in_rust_number_syntax_and_refuse_empty_parts() {
        let mut p = EmaParameters::default();
        p.apply_setting("gear.ratio=.5").unwrap();
        assert_eq!(p.gear.ratio, 0.5);
        let err = p.apply_setting("gear.ratio=1e400").unwrap_err();
        assert!(err.to_string().contains("inf"), "{err}");
        assert!(p.apply_setting("=3").is_err());
        assert!(p.apply_setting("gear.ratio=").is_err());
        // A value that would smuggle in a second key is a plain (wrong-type) string.
        let err = p
            .apply_setting("gear.ratio=1\nefficiency = 0.5")
            .unwrap_err();
        assert!(err.to_string().contains("takes a number"), "{err}");
    }

    #[test]
    fn derived_quantities_must_be_finite() {
        let mut p = EmaParameters::default();
        p.prsm.lead = 1e-300;
        p.gear.ratio = 1e300;
        let err = p.validate().unwrap_err();
        assert!(err.to_string().contains("prsm.lead"), "{err}");
        let mut p = EmaParameters::default();
        p.structure.surface_arm = 1e-200;
        let err = p.validate().unwrap_err();
        assert!(err.to_string().contains("structure.surface_arm"), "{err}");
    }
}
