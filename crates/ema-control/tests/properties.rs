//! Properties of the cascade that hold for any finite state and measurement.

use ema_control::{
    CascadeController, ControllerMeasurements, ControllerParameters, PlantScaling, PositionSensor,
};
use ema_solver::ports::{Current, Force};
use proptest::prelude::*;

fn parameters() -> impl Strategy<Value = ControllerParameters> {
    (
        (1.0..1e6f64, 0.0..10.0f64, 0.0..100.0f64, 0.0..100.0f64),
        (0.0..1e4f64, 1.0..500.0f64, 0.5..200.0f64, 0.1..100.0f64),
        (any::<bool>(), any::<bool>(), any::<bool>()),
    )
        .prop_map(
            |(
                (position_gain, speed_kp, speed_ki, current_kp),
                (current_ki, voltage_limit, current_limit, force_filter_hz),
                (lvdt, velocity_feedforward, force_feedback),
            )| ControllerParameters {
                position_gain,
                speed_kp,
                speed_ki,
                current_kp,
                current_ki,
                voltage_limit,
                current_limit,
                position_sensor: if lvdt {
                    PositionSensor::Lvdt
                } else {
                    PositionSensor::Motor
                },
                velocity_feedforward,
                force_feedback,
                force_filter_hz,
            },
        )
}

fn measurements() -> impl Strategy<Value = ControllerMeasurements> {
    (
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1e4..1e4f64,
        -1e3..1e3f64,
        -1e6..1e6f64,
    )
        .prop_map(
            |(x_cmd, rate, xm, lvdt, speed, current, force)| ControllerMeasurements {
                position_command: x_cmd,
                command_rate: rate,
                motor_position: xm,
                lvdt_position: lvdt,
                motor_speed: speed,
                current: Current(current),
                transmission_force: Force(force),
            },
        )
}

proptest! {
    #[test]
    fn commands_never_exceed_the_limits(
        p in parameters(),
        m in measurements(),
        state in proptest::array::uniform3(-1e6..1e6f64),
        travel_per_radian in 1e-6..1e-2f64,
        force_to_current in 1e-6..1e-1f64,
    ) {
        let c = CascadeController::new(p, PlantScaling { travel_per_radian, force_to_current })
            .unwrap();
        let mut d = [f64::NAN; 3];
        let command = c.evaluate(&state, &m, &mut d);
        prop_assert!(command.voltage.value().abs() <= p.voltage_limit);
        prop_assert!(command.current_demand.value().abs() <= p.current_limit);
        prop_assert!(d.iter().all(|x| x.is_finite()));
        if !p.force_feedback {
            prop_assert_eq!(d[CascadeController::FILTERED_FORCE], 0.0);
        }
    }

    /// Anti-windup never lets an integrator move further into saturation.
    #[test]
    fn integrators_never_wind_further_into_saturation(
        p in parameters(),
        m in measurements(),
        state in proptest::array::uniform3(-1e3..1e3f64),
    ) {
        let scaling = PlantScaling { travel_per_radian: 9.558e-5, force_to_current: 5.4e-4 };
        let c = CascadeController::new(p, scaling).unwrap();
        let mut d = [f64::NAN; 3];
        let command = c.evaluate(&state, &m, &mut d);
        let current_at_limit = command.current_demand.value().abs() == p.current_limit;
        if current_at_limit {
            // Saturated: the rate is zero or points back inside.
            prop_assert!(d[0] * command.current_demand.value() <= 0.0);
        }
        let voltage_at_limit = command.voltage.value().abs() == p.voltage_limit;
        if voltage_at_limit {
            prop_assert!(d[1] * command.voltage.value() <= 0.0);
        }
    }
}
