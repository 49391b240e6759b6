//! The `[controller]` table of the parameter file: round trip, defaults, unknown keys.

use ema_control::{ControllerParameters, PositionSensor};
use ema_solver::params::Section;

#[test]
fn toml_round_trip_preserves_every_field_including_the_sensor() {
    let original = ControllerParameters {
        position_gain: 9.9e4,
        speed_kp: 0.75,
        speed_ki: 12.5,
        current_kp: 18.0,
        current_ki: 1500.0,
        voltage_limit: 270.0,
        current_limit: 55.0,
        position_sensor: PositionSensor::Lvdt,
        velocity_feedforward: true,
        force_feedback: true,
        force_filter_hz: 2.5,
    };
    let text = toml::to_string(&original).unwrap();
    assert!(text.contains("position_sensor = \"lvdt\""), "{text}");
    let back: ControllerParameters = toml::from_str(&text).unwrap();
    assert_eq!(back, original);

    let default_text = toml::to_string(&ControllerParameters::default()).unwrap();
    assert!(
        default_text.contains("position_sensor = \"motor\""),
        "{default_text}"
    );
    let default_back: ControllerParameters = toml::from_str(&default_text).unwrap();
    assert_eq!(default_back, ControllerParameters::default());
}

#[test]
fn missing_keys_take_their_defaults() {
    let parsed: ControllerParameters =
        toml::from_str("position_sensor = \"lvdt\"\nforce_feedback = true\n").unwrap();
    assert_eq!(
        parsed,
        ControllerParameters {
            position_sensor: PositionSensor::Lvdt,
            force_feedback: true,
            ..ControllerParameters::default()
        }
    );
}

#[test]
fn unknown_keys_and_sensor_names_are_rejected() {
    let err = toml::from_str::<ControllerParameters>("position_gian = 1.0\n").unwrap_err();
    assert!(err.to_string().contains("position_gian"), "{err}");
    assert!(toml::from_str::<ControllerParameters>("position_sensor = \"LVDT\"\n").is_err());
    assert!(toml::from_str::<ControllerParameters>("position_sensor = \"encoder\"\n").is_err());
}

#[test]
fn serialised_keys_are_exactly_the_declared_keys() {
    let table: toml::Table =
        toml::from_str(&toml::to_string(&ControllerParameters::default()).unwrap()).unwrap();
    let mut serialised: Vec<&str> = table.keys().map(String::as_str).collect();
    let mut declared: Vec<&str> = ControllerParameters::declarations()
        .map(|d| d.key)
        .collect();
    serialised.sort_unstable();
    declared.sort_unstable();
    assert_eq!(serialised, declared);
}

#[test]
fn table_inside_a_full_file_validates_with_dotted_keys() {
    #[derive(serde::Deserialize)]
    struct File {
        controller: ControllerParameters,
    }
    let file: File = toml::from_str("[controller]\nforce_filter_hz = -1.0\n").unwrap();
    assert_eq!(
        file.controller.validate().unwrap_err().key,
        "controller.force_filter_hz"
    );
}
