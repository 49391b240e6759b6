//! The `[motor]` table of the parameter file: round trip, defaults for missing keys, unknown keys.

use ema_motor::MotorParameters;
use ema_solver::params::Section;

#[test]
fn toml_round_trip_preserves_every_field_exactly() {
    let original = MotorParameters {
        resistance: 0.8,
        inductance: 0.0123,
        back_emf_constant: 0.31,
        torque_constant: 0.29,
        rotor_inertia: 2.5e-4,
        viscous_friction: ema_motor::viscous_friction_from_nm_per_rpm(0.002),
    };
    let text = toml::to_string(&original).unwrap();
    let back: MotorParameters = toml::from_str(&text).unwrap();
    assert_eq!(back, original);

    let default_text = toml::to_string(&MotorParameters::default()).unwrap();
    let default_back: MotorParameters = toml::from_str(&default_text).unwrap();
    assert_eq!(default_back, MotorParameters::default());
}

#[test]
fn missing_keys_take_their_defaults() {
    let parsed: MotorParameters = toml::from_str("resistance = 2.0\n").unwrap();
    assert_eq!(
        parsed,
        MotorParameters {
            resistance: 2.0,
            ..MotorParameters::default()
        }
    );
    let empty: MotorParameters = toml::from_str("").unwrap();
    assert_eq!(empty, MotorParameters::default());
}

#[test]
fn unknown_keys_are_rejected() {
    let err = toml::from_str::<MotorParameters>("resistence = 2.0\n").unwrap_err();
    assert!(err.to_string().contains("resistence"), "{err}");
}

#[test]
fn serialised_keys_are_exactly_the_declared_keys() {
    let value: toml::Table =
        toml::from_str(&toml::to_string(&MotorParameters::default()).unwrap()).unwrap();
    let mut serialised: Vec<&str> = value.keys().map(String::as_str).collect();
    let mut declared: Vec<&str> = MotorParameters::declarations().map(|d| d.key).collect();
    serialised.sort_unstable();
    declared.sort_unstable();
    assert_eq!(serialised, declared);
}

#[test]
fn table_inside_a_full_file_deserialises_and_validates() {
    #[derive(serde::Deserialize)]
    struct File {
        motor: MotorParameters,
    }
    let file: File =
        toml::from_str("[motor]\ninductance = 0.02\nviscous_friction = 0.0\n").unwrap();
    assert_eq!(file.motor.inductance, 0.02);
    assert_eq!(file.motor.viscous_friction, 0.0);
    assert!(file.motor.validate().is_ok());

    let bad: File = toml::from_str("[motor]\nrotor_inertia = -1.0\n").unwrap();
    assert_eq!(bad.motor.validate().unwrap_err().key, "motor.rotor_inertia");
}
