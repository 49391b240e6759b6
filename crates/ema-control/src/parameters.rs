//! The controller's tuning (the `[controller]` table of the parameter file) and the plant
//! scaling the controller needs from the drivetrain.

use core::f64::consts::PI;

use ema_solver::ParameterError;
use ema_solver::params::{Field, Range, Section, check_in_left_open, check_positive};
use ema_solver::{number_parameter, switch_parameter};
use serde::{Deserialize, Serialize};

use crate::sensor::PositionSensor;

/// Gains, limits and options of the cascade controller, all SI.
///
/// Deserialised from the `[controller]` table of the parameter file: every key is optional (a
/// missing key keeps its default) and an unknown key is an error. Each field's unit, range and
/// meaning are declared once, in [`Section::FIELDS`]; [`ControllerParameters::validate`] checks
/// them; [`crate::CascadeController::new`]
/// calls it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParameters {
    /// Position-loop gain Kp: motor-speed demand per position error.
    pub position_gain: f64,
    /// Speed-loop proportional gain Kv: current demand per speed error.
    pub speed_kp: f64,
    /// Speed-loop integral gain Kvi: current demand rate per speed error.
    pub speed_ki: f64,
    /// Current-loop proportional gain Kip.
    pub current_kp: f64,
    /// Current-loop integral gain Kii.
    pub current_ki: f64,
    /// Drive voltage limit Vmax: the voltage is clamped to ±Vmax.
    pub voltage_limit: f64,
    /// Current-demand limit Imax: the demand is clamped to ±Imax.
    pub current_limit: f64,
    /// The position feedback: motor resolver or LVDT.
    pub position_sensor: PositionSensor,
    /// Adds the command's slope divided by r to the speed demand.
    pub velocity_feedforward: bool,
    /// Adds the low-pass-filtered transmission force, converted to current, to the current
    /// demand (the article's friction compensation).
    pub force_feedback: bool,
    /// Cut-off frequency f_F of the force-feedback low-pass filter.
    pub force_filter_hz: f64,
}

impl Default for ControllerParameters {
    /// The reference configuration (model spec, section 4).
    fn default() -> Self {
        Self {
            // The article's "proportional gain 143" is per mm of error: 143 rad/s / 1e-3 m.
            position_gain: 1.43e5,
            speed_kp: 0.5,
            // The article's loops are proportional; the integrators exist for tuning studies.
            speed_ki: 0.0,
            // L·2000 rad/s and R·2000 rad/s: the PI zero cancels the winding's pole R/L and the
            // current loop crosses over at 2000 rad/s.
            current_kp: 20.0,
            current_ki: 2000.0,
            voltage_limit: 250.0,
            current_limit: 70.0,
            position_sensor: PositionSensor::Motor,
            velocity_feedforward: false,
            force_feedback: false,
            force_filter_hz: 5.0,
        }
    }
}

impl Section for ControllerParameters {
    const NAME: &'static str = "controller";
    // A zero position gain would leave the position uncontrolled, so it must be positive,
    // whereas any single inner gain may be zero (a P-only or I-only loop).
    const FIELDS: &'static [Field<Self>] = &[
        Field::noted(
            "article: 143 per mm",
            number_parameter!(
                position_gain,
                "rad/(s·m)",
                Range::POSITIVE,
                "position-loop gain Kp: motor-speed demand per m of error"
            ),
        ),
        number_parameter!(
            speed_kp,
            "A·s/rad",
            Range::NON_NEGATIVE,
            "speed-loop proportional gain Kv: current demand per rad/s of speed error"
        ),
        number_parameter!(
            speed_ki,
            "A/rad",
            Range::NON_NEGATIVE,
            "speed-loop integral gain Kvi (0 = proportional loop, as in the article)"
        ),
        number_parameter!(
            current_kp,
            "V/A",
            Range::NON_NEGATIVE,
            "current-loop proportional gain Kip"
        ),
        number_parameter!(
            current_ki,
            "V/(A·s)",
            Range::NON_NEGATIVE,
            "current-loop integral gain Kii"
        ),
        number_parameter!(
            voltage_limit,
            "V",
            Range::POSITIVE,
            "drive voltage limit: V is clamped to ±limit"
        ),
        number_parameter!(
            current_limit,
            "A",
            Range::POSITIVE,
            "current-demand limit: the demand is clamped to ±limit"
        ),
        Field::choice(
            "position_sensor",
            &[
                ("motor", "resolver, x = r·θm"),
                ("lvdt", "rod relative to housing, x = xr − xh"),
            ],
            "position feedback",
            |p| p.position_sensor.as_str(),
        ),
        switch_parameter!(
            velocity_feedforward,
            "add the command's slope / r to the speed demand"
        ),
        switch_parameter!(
            force_feedback,
            "add the filtered transmission force · r/(η·Kt) to the current demand"
        ),
        number_parameter!(
            force_filter_hz,
            "Hz",
            Range::POSITIVE,
            "cut-off of the force-feedback first-order low-pass"
        ),
    ];
}

impl ControllerParameters {
    /// The force filter's cut-off as an angular frequency 2π·f_F, rad/s.
    pub fn force_filter_angular_frequency(&self) -> f64 {
        2.0 * PI * self.force_filter_hz
    }

    /// Checks every field against its declaration ([`Section::FIELDS`]). The error names the
    /// dotted key (e.g. `controller.current_limit`).
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_fields()
    }
}

/// The drivetrain numbers the controller needs, supplied by whoever wires the system (so that
/// this crate does not depend on the gear, screw or motor crates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantScaling {
    /// Nut travel per radian of motor angle, `r = lead / (2π·gear ratio)`, m/rad (> 0).
    pub travel_per_radian: f64,
    /// Motor current that balances a unit transmission force, `r / (η·Kt)`, A/N (> 0).
    pub force_to_current: f64,
}

impl PlantScaling {
    /// The scaling of a drivetrain with screw `lead` (m), `gear_ratio` N (motor turns per screw
    /// turn), gear `efficiency` η in (0, 1] and motor `torque_constant` Kt (N·m/A):
    /// `r = lead/(2π N)`, `force_to_current = r/(η Kt)`.
    ///
    /// ```
    /// use ema_control::PlantScaling;
    /// let scaling = PlantScaling::from_drivetrain(0.002, 3.33, 0.98, 0.179)?;
    /// assert!((scaling.travel_per_radian - 9.558e-5).abs() < 1e-8);
    /// # Ok::<(), ema_solver::ParameterError>(())
    /// ```
    pub fn from_drivetrain(
        lead: f64,
        gear_ratio: f64,
        efficiency: f64,
        torque_constant: f64,
    ) -> Result<Self, ParameterError> {
        check_positive("prsm.lead", lead, "m")?;
        check_positive("gear.ratio", gear_ratio, "")?;
        check_in_left_open("gear.efficiency", efficiency, 0.0, 1.0, "")?;
        check_positive("motor.torque_constant", torque_constant, "N·m/A")?;
        let travel_per_radian = lead / (2.0 * PI * gear_ratio);
        let scaling = Self {
            travel_per_radian,
            force_to_current: travel_per_radian / (efficiency * torque_constant),
        };
        scaling.validate()?;
        Ok(scaling)
    }

    /// Checks that both numbers are finite and strictly positive; the error's key is
    /// `plant_scaling.travel_per_radian` or `plant_scaling.force_to_current`.
    pub fn validate(&self) -> Result<(), ParameterError> {
        check_positive(
            "plant_scaling.travel_per_radian",
            self.travel_per_radian,
            "m/rad",
        )?;
        check_positive(
            "plant_scaling.force_to_current",
            self.force_to_current,
            "A/N",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_spec_values_and_valid() {
        let p = ControllerParameters::default();
        assert_eq!(p.position_gain, 1.43e5);
        assert_eq!(p.speed_kp, 0.5);
        assert_eq!(p.speed_ki, 0.0);
        assert_eq!(p.current_kp, 20.0);
        assert_eq!(p.current_ki, 2000.0);
        assert_eq!(p.voltage_limit, 250.0);
        assert_eq!(p.current_limit, 70.0);
        assert_eq!(p.position_sensor, PositionSensor::Motor);
        assert!(!p.velocity_feedforward);
        assert!(!p.force_feedback);
        assert_eq!(p.force_filter_hz, 5.0);
        assert!(p.validate().is_ok());
        assert!((p.force_filter_angular_frequency() - 10.0 * PI).abs() < 1e-12);
    }

    type Setter = fn(&mut ControllerParameters, f64);

    /// Every numeric field, its key, and whether zero is allowed.
    const FIELDS: [(&str, bool, Setter); 8] = [
        ("controller.position_gain", false, |p, v| {
            p.position_gain = v
        }),
        ("controller.speed_kp", true, |p, v| p.speed_kp = v),
        ("controller.speed_ki", true, |p, v| p.speed_ki = v),
        ("controller.current_kp", true, |p, v| p.current_kp = v),
        ("controller.current_ki", true, |p, v| p.current_ki = v),
        ("controller.voltage_limit", false, |p, v| {
            p.voltage_limit = v
        }),
        ("controller.current_limit", false, |p, v| {
            p.current_limit = v
        }),
        ("controller.force_filter_hz", false, |p, v| {
            p.force_filter_hz = v
        }),
    ];

    #[test]
    fn validation_rejects_bad_values_and_names_the_key() {
        for (key, zero_allowed, set) in FIELDS {
            let mut bad_values = vec![-1.0, -1e-12, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
            if !zero_allowed {
                bad_values.push(0.0);
            }
            for bad in bad_values {
                let mut p = ControllerParameters::default();
                set(&mut p, bad);
                let err = p.validate().unwrap_err();
                assert_eq!(err.key, key, "value {bad}");
                assert!(err.to_string().contains(key), "{err}");
            }
            if zero_allowed {
                let mut p = ControllerParameters::default();
                set(&mut p, 0.0);
                assert!(p.validate().is_ok(), "{key} = 0 must be allowed");
            }
        }
    }

    #[test]
    fn declarations_list_every_field_once_in_order() {
        let keys: Vec<&str> = ControllerParameters::declarations()
            .map(|d| d.key)
            .collect();
        assert_eq!(
            keys,
            [
                "position_gain",
                "speed_kp",
                "speed_ki",
                "current_kp",
                "current_ki",
                "voltage_limit",
                "current_limit",
                "position_sensor",
                "velocity_feedforward",
                "force_feedback",
                "force_filter_hz",
            ]
        );
    }

    #[test]
    fn every_declared_range_is_enforced() {
        let failures = ema_solver::params::declaration::unenforced(ControllerParameters::validate);
        assert!(failures.is_empty(), "{failures:#?}");
    }

    #[test]
    fn the_declared_choices_are_the_sensors_and_read_back() {
        let field = ControllerParameters::FIELDS
            .iter()
            .find(|f| f.declaration().key == "position_sensor")
            .unwrap();
        let ema_solver::params::Kind::Choice { choices } = field.declaration().kind else {
            panic!("position_sensor is a choice");
        };
        let ema_solver::params::Access::Choice { get } = field.access() else {
            panic!("position_sensor is read as a choice");
        };
        let spellings: Vec<&str> = choices.iter().map(|(value, _)| *value).collect();
        assert_eq!(
            spellings,
            [
                PositionSensor::Motor.as_str(),
                PositionSensor::Lvdt.as_str()
            ]
        );
        for sensor in [PositionSensor::Motor, PositionSensor::Lvdt] {
            let p = ControllerParameters {
                position_sensor: sensor,
                ..ControllerParameters::default()
            };
            assert_eq!(get(&p), sensor.as_str());
        }
    }

    #[test]
    fn scaling_from_the_reference_drivetrain() {
        let s = PlantScaling::from_drivetrain(0.002, 3.33, 0.98, 0.179).unwrap();
        let r = 0.002 / (2.0 * PI * 3.33);
        assert!((s.travel_per_radian - r).abs() < 1e-18);
        assert!((s.travel_per_radian - 9.558e-5).abs() < 1e-8);
        assert!((s.force_to_current - r / (0.98 * 0.179)).abs() < 1e-15);
    }

    #[test]
    fn scaling_validation_names_the_key() {
        let good = PlantScaling {
            travel_per_radian: 1e-4,
            force_to_current: 5e-4,
        };
        assert!(good.validate().is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = PlantScaling {
                travel_per_radian: bad,
                ..good
            }
            .validate()
            .unwrap_err();
            assert_eq!(err.key, "plant_scaling.travel_per_radian");
            let err = PlantScaling {
                force_to_current: bad,
                ..good
            }
            .validate()
            .unwrap_err();
            assert_eq!(err.key, "plant_scaling.force_to_current");
        }
        assert_eq!(
            PlantScaling::from_drivetrain(0.002, 3.33, 1.2, 0.179)
                .unwrap_err()
                .key,
            "gear.efficiency"
        );
        assert_eq!(
            PlantScaling::from_drivetrain(0.0, 3.33, 0.98, 0.179)
                .unwrap_err()
                .key,
            "prsm.lead"
        );
    }
}
